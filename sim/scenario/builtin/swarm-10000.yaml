# 10,000 followers in the paper's wedge on the generated C kernel: set-up linear in N
# (sparse graphs, sparse LU of H_sigma), memory bounded by a coarse log. Real time at
# this size needs 0.5 us per vehicle-step (dt = 5 ms); `auvswarm bench` reports it.
base: swarm-1000
name: swarm-10000
description: >-
  10,000 followers in a wedge (Table II's V continued), initial states drawn around it,
  switching nearest-neighbour and chain graphs; a speed and set-up benchmark.
time:
  t_final: 20.0
  log_dt: 1.0           # 1 Hz logging: 10,000 followers at 100 Hz would log 48 GB
  steady_window: [10.0, 20.0]
followers:
  formation: {shape: wedge, n: 10000, spacing: 1.0, start: 1.5}
topology:
  graphs:
    G1: {generator: nearest, k: 2, leader: [1, 2], edges: null}
    G2: {generator: nearest, k: 3, leader: [1, 2, 4999, 5000], edges: null}
    G3: {generator: chain, leader: [1, 5000, 9999, 10000], edges: null}
