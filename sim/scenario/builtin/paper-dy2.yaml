# The paper scenario with the look-ahead distance Delta_y = 2 instead of the printed 20.
# setup.md: with Delta_y = 20 and U0 ~ 0.5 m/s the lateral error decays with a time
# constant near 40 s, far slower than the paper's Fig. 4d; Delta_y = 2 tests the
# hypothesis that 20 is a misprint.
base: paper
name: paper-dy2
description: >-
  Sec. VI of Zhang et al. as in the `paper` scenario, with look-ahead Delta_y = 2.
gains:
  guidance:
    Delta_y: 2.0
