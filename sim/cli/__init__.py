"""The ``auvswarm`` command line: every subcommand, and the only code that parses arguments.

- ``main.py``: the entry point, the error contract and the subcommand table;
- ``args.py``: what every subcommand's parser shares;
- one module per group of subcommands.
"""
