"""The Python driver of the symbolic model: scenarios, stepping loops, outputs, studies.

The packages, bottom layer first; a package imports only from the layers below it
(``tests/test_imports.py`` holds the table and enforces it):

- ``errors``, ``limits``: the one error hierarchy with its exit statuses, and the limits
  on the size of the work and of the input;
- ``comms/``: who hears whom: topologies and the switching signal, link models, the
  acoustic and optical channels, the message network;
- ``scenario/``: the typed schema of a scenario file, the built-in scenarios as its data;
- ``loop/``: a scenario in, a logged trajectory out: the prescribed and the deployed
  stepping loops, their backends and engines, draws, the recorder, the metrics;
- ``output/``: run folders, the labelled dataset, figures, the viewer, the animation;
- ``studies/``: what is built from many runs: comparison, ablation, verification,
  campaigns (``sweep/``), reports;
- ``tools/``: benchmarks and the C examples' inputs;
- ``api``: the Python API, ``import auvswarm as aw`` (``toplevel/`` is that ``auvswarm``
  package, which loads the API's names on first use);
- ``cli/``: the ``auvswarm`` command, every subcommand, and nothing else parses arguments.
"""
