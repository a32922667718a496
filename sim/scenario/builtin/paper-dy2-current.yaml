# paper-dy2 in a steady 0.2 m/s cross-current (beyond the paper: model/vehicle.py's
# current): the hydrodynamics act on the velocity through the water, so the followers
# fly with real sideslip, the case the improved LOS terms (delta, f-hat) exist for: the
# "paper-dy2-current" row of docs/results.md and the ablation's second table.
base: paper-dy2
name: paper-dy2-current
description: >-
  paper-dy2 with a steady 0.2 m/s ocean current across the leader's path (+y).
current:
  V0: [0.0, 0.2, 0.0]
