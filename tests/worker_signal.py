"""The figure worker's SIGTERM test, shared by tests/test_fastrun.py and test_fastrun2.py:
a signal that ends a drawing process reaches the first process's handler."""
import signal

import pytest

from auvswarm.sim.output.figures.worker import FigureWorker


class Signalled(Exception):
    """What the test's SIGTERM handler raises."""


def finish_raises_sigterm(scenario, result, folder) -> None:
    """Send ``result`` to a worker whose drawing ends by SIGTERM: ``finish`` raises it
    through the handler (the caller's old handler restored after)."""
    def handler(signum, frame):
        raise Signalled(signal.Signals(signum).name)

    old = signal.signal(signal.SIGTERM, handler)
    try:
        with FigureWorker(scenario) as worker:
            assert worker.start(result, scenario, folder)
            with pytest.raises(Signalled, match="SIGTERM"):
                worker.finish()
    finally:
        signal.signal(signal.SIGTERM, old)
