"""A run's figures.

- ``plots.py``: the paper's figures (Figs. 4-6);
- ``communication.py``: who hears whom over time;
- ``drawing.py``: the drawing primitives the figures and the animation share;
- ``worker.py``: the figures drawn in a second process while the run writes the rest.
"""
