"""The project's one error hierarchy: every refusal it explains, each with its exit status.

Every error is one line of text, and the command line (sim/cli/main.py) prints it as
``auvswarm: error: <text>`` and exits with the error's ``exit_status``; the Python API
(sim/api.py) raises the same classes. The families, each a subtree of ``AuvswarmError``:

- scenario (``InvalidScenario``, exit status 2): bad scenario input. ``FieldError`` is
  such input located at a field (``<field>: <problem>``): ``ScenarioError`` (a dotted
  path of the scenario, or its file) and ``TopologyError`` (a path relative to the
  graph set, which the scenario package prefixes); ``TooLarge`` is a YAML document
  past a limit of the loader;
- run (``RunError``, 2): a run that cannot start, or a run directory that cannot be read;
- usage (``UsageError``, 2): a bad command line or a bad argument of a command:
  ``SweepError`` (a varied setting, a campaign's options) and ``AnimateError`` (an
  animation's output name, a scenario that does not match the run);
- environment (``EnvironmentRefusal``, 2): an environment that refuses (a missing file,
  a full disk, no C compiler, a damaged kernel library, a sweep's missing
  dask.distributed or unreachable scheduler). sim/studies/sweep/pool.py raises it for
  the sweep's; the rest are raised by the layers below as their own classes (an
  ``OSError``; codegen/ sits below sim/ and cannot import this module), which the
  command line translates (``translate``).

This module imports only sim/limits.py, of its own layer, so that every layer of sim/ can
import it; codegen's classes are imported when an error is translated.
"""
from __future__ import annotations

from typing import ClassVar

from auvswarm.sim.limits import MAX_MESSAGE

class AuvswarmError(Exception):
    """An error the project explains in one line: the base of every family.

    Attributes
    ----------
    exit_status : int
        The command line's exit status for this error (a class attribute).
    """

    exit_status: ClassVar[int] = 2


class InvalidScenario(AuvswarmError, ValueError):
    """The scenario family: bad scenario input (exit status 2)."""

    exit_status = 2


class FieldError(InvalidScenario):
    """Bad input, located: the message is ``"<field>: <problem>"``.

    Parameters
    ----------
    field : str
        Where the problem is (a dotted path or a file).
    problem : str
        What is wrong and what is allowed.
    """

    def __init__(self, field: str, problem: str) -> None:
        super().__init__(f"{field}: {problem}")
        self.field = field
        self.problem = problem


def escaped(text: str) -> str:
    """``text`` with newlines and other unprintable characters escaped as ``repr`` does
    (``\\n``, ``\\x07``, ``\\udcff``): one line."""
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def bounded(text: str, limit: int) -> str:
    """``text`` on one line (control characters escaped), at most ``limit`` characters."""
    flat = escaped(text[:4 * limit])
    return flat if len(flat) <= limit else flat[:limit - 3] + "..."


class ScenarioError(FieldError):
    """An invalid scenario; ``field`` is the dotted path of the offending field, e.g.
    ``"gains.eso.kq[1]"`` (or a file path for file-level errors).

    The message is one line of at most ``MAX_MESSAGE`` characters: a path built from
    user-chosen keys (graph names, unknown keys) or a file name may be anything.
    """

    def __init__(self, field: str, problem: str) -> None:
        field = bounded(str(field), MAX_MESSAGE // 3)
        super().__init__(field, bounded(str(problem), MAX_MESSAGE - len(field) - 2))


class TopologyError(FieldError):
    """An invalid topology or schedule; ``field`` is relative to the graph set, e.g.
    ``"G2.edges[3]"``."""


class TooLarge(InvalidScenario):
    """A YAML document past a limit of the loader (its text says which, and where)."""


class RunError(AuvswarmError, RuntimeError):
    """The run family (exit status 2): a run that cannot start (an unknown method or
    backend, a method the scenario's setting does not allow, more memory than allowed),
    or a run directory that cannot be read."""

    exit_status = 2


class UsageError(AuvswarmError):
    """The usage family (exit status 2): a bad command line (argparse's own error path
    would exit from inside ``parse_args``) or a bad argument of a command."""

    exit_status = 2


class SweepError(UsageError, ValueError):
    """A bad sweep argument: a ``--vary`` or ``--grid`` setting, a campaign's option."""


class AnimateError(UsageError, ValueError):
    """A bad argument of an animation: its output name, or a scenario that does not
    match the run (a run directory that cannot be read is a ``RunError``)."""


class EnvironmentRefusal(AuvswarmError):
    """The environment family (exit status 2): the machine refuses (a missing file, a
    full disk, no C compiler, a damaged kernel library)."""

    exit_status = 2


def text_of(exc: BaseException) -> str:
    """``str(exc)``, or a note when even that fails (a broken ``__str__``)."""
    try:
        return str(exc)
    except Exception as err:  # noqa: BLE001 - a report must not fail in turn
        return f"<message unavailable: {type(err).__name__}>"


def _describe(exc: BaseException) -> str:
    """``<path>: <what happened>`` for an OSError that names its file (``[Errno 28]
    ...: '<path>'`` buries the path), else its text."""
    filename, strerror = getattr(exc, "filename", None), getattr(exc, "strerror", None)
    if filename is None or strerror is None:
        return text_of(exc)
    second = getattr(exc, "filename2", None)
    names = [str(filename)] + ([str(second)] if second else [])
    return f"{' -> '.join(names)}: {strerror}"


def translate(exc: BaseException) -> AuvswarmError | None:
    """``exc`` as an error of the hierarchy: itself if it is one, an
    ``EnvironmentRefusal`` for one of ``environment_classes()``, else None (unexpected)."""
    if isinstance(exc, AuvswarmError):
        return exc
    if isinstance(exc, environment_classes()):
        return EnvironmentRefusal(_describe(exc))
    return None


def environment_classes() -> tuple[type[BaseException], ...]:
    """The classes outside the hierarchy that mean a refusing environment: OSError (a
    missing file, a full disk; codegen's ``DamagedLibrary`` is one) and codegen's
    ``CompilerMissing``."""
    # imported here, not at the top: codegen/ loads CasADi, which a command that fails
    # early (or succeeds without a kernel) never needs
    try:
        from auvswarm.codegen.build import CompilerMissing
    except ImportError:   # a broken installation: its own error is reported as it is
        return (OSError,)
    return (OSError, CompilerMissing)
