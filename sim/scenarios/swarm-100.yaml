# 100 followers in the paper's wedge (Table II continued: row k at lateral 0.5 + k m),
# starting within +-1 m of their places. Prescribed graphs for now (range-based links
# come with the communication model): each follower linked to its nearest in the wedge,
# the leader heard by the first row and a few followers along the arms.
base: paper-dy2
name: swarm-100
description: >-
  100 followers in a wedge (Table II's V continued), initial states drawn around it,
  switching nearest-neighbour and chain graphs with the leader on a few followers.

followers:
  formation: {shape: wedge, n: 100, spacing: 1.0, start: 1.5}
  initial: {spread: 1.0, seed: 7, theta: [-0.2, 0.2], psi: [-0.3, 0.3]}

topology:
  graphs:               # edges: null drops the paper's six-follower edges of the base
    G1: {generator: nearest, k: 2, leader: [1, 2], edges: null}
    G2: {generator: nearest, k: 3, leader: [1, 2, 49, 50], edges: null}
    G3: {generator: chain, leader: [1, 50, 99, 100], edges: null}
