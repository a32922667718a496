"""The Python driver: scenarios, stepping loops, network, metrics, plots, the command line."""
