"""Studies built from many runs.

- ``compare.py``, ``ablation.py``: the paper's comparison of methods (Sec. VI) and the
  ablation table;
- ``verify.py``: the symbolic checks on a recorded trajectory, the Lyapunov report;
- ``sweep/``: Monte Carlo campaigns and their reports;
- ``robustness.py``, ``sixdof.py``, ``channels.py``: reports on the truth plant and on
  the channels.
"""
