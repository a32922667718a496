"""The ``auvswarm`` command line: every subcommand, and the only code that parses arguments.

- ``main.py``: the entry point, the error contract and the subcommand table;
- ``args.py``: what every subcommand's parser shares: argument types, the one-line form;
- ``run.py``: ``run`` and ``scenarios``;
- ``compare.py``: ``compare``; ``sweep.py``: ``sweep``;
- ``verify.py``: ``verify`` and ``lyapunov``;
- ``view.py``: ``view`` and ``animate``;
- ``report.py``: ``report robustness|sixdof|channels|campaigns``;
- ``codegen.py``: ``codegen``, the benchmarks (``bench``, ``bench-deployed``,
  ``bench-format``) and ``c-inputs``, the kernels' subcommands.
"""
