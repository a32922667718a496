"""The translation of pydantic's errors into the scenario's one error type.

Every problem with a scenario is a ``ScenarioError(field, problem)`` (sim/errors.py)
whose text is ``<dotted field path>: <what is allowed>``. The schema (schema.py) raises
its problems as pydantic custom errors of type ``"scenario"`` (context: ``problem``,
optionally ``key``, a sub-field to name, ``echo``, whether to append the offending value,
and ``got``, that value where it is not the error's input); ``from_validation`` turns the
first error of a ``ValidationError`` into a ``ScenarioError``, never echoing more than
``ECHO_MAX`` characters of a value.
"""

from __future__ import annotations

import math
import reprlib
from typing import Any

from pydantic import ValidationError
from pydantic_core import PydanticCustomError

from auvswarm.sim.errors import ScenarioError

#: Longest echo of an offending value in a message.
ECHO_MAX = 80

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = ECHO_MAX
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = 8
_REPR.maxlevel = 3


def echo(value: Any) -> str:
    """``repr(value)``, shortened to at most ``ECHO_MAX`` characters."""
    text = _REPR.repr(value)
    return text if len(text) <= ECHO_MAX else text[:ECHO_MAX - 3] + "..."


def got(value: Any) -> str:
    """``", got <value>"``, with a hint when a number was read as text."""
    hint = ""
    if isinstance(value, str):
        try:
            if math.isfinite(float(value)):
                # PyYAML reads 1e-3 (no dot, unsigned exponent) and quoted numbers as text.
                hint = " (read as text: write numbers unquoted, with a dot and a signed exponent, e.g. 1.0e-3)"
        except ValueError:
            pass
    return f", got {echo(value)}{hint}"


def invalid(path: str, allowed: str, value: Any) -> ScenarioError:
    """``<path>: must be <allowed>, got <value>``."""
    return ScenarioError(path, f"must be {allowed}{got(value)}")


def problem(text: str, key: str | None = None, show_value: bool = False, **extra: Any) -> PydanticCustomError:
    """A schema problem, for pydantic to locate; ``key`` names a sub-field of the value,
    ``show_value`` appends the value to the message."""
    return PydanticCustomError("scenario", "{problem}",
                               {"problem": text, "key": key, "echo": show_value, **extra})


def must_be(allowed: str, key: str | None = None, **extra: Any) -> PydanticCustomError:
    """``must be <allowed>, got <the value>`` (``got=`` gives the value if not the input)."""
    return problem(f"must be {allowed}", key=key, show_value=True, **extra)


def join(path: str, key: Any) -> str:
    return f"{path}.{key}" if path else str(key)


def dotted(loc: tuple, tags: frozenset[str] = frozenset()) -> str:
    """pydantic's location as a dotted path: ``("a", 2, "b")`` -> ``"a[2].b"``; union tags
    (``tags``) are dropped."""
    path = ""
    for part in loc:
        if isinstance(part, int):
            path = f"{path}[{part}]"
        elif part not in tags:
            path = join(path, part)
    return path


def from_validation(err: ValidationError, tags: frozenset[str] = frozenset()) -> ScenarioError:
    """The first error of ``err`` as a ScenarioError."""
    first = err.errors(include_url=False)[0]
    loc = tuple(first["loc"])
    ctx = first.get("ctx") or {}
    if loc and loc[-1] == "[key]":                    # a mapping key of the wrong type
        return invalid(dotted(loc[:-1], tags), "named by a string", loc[-2])
    path = dotted(loc, tags)
    if first["type"] == "scenario":
        if ctx.get("key") is not None:
            path = join(path, ctx["key"])
        text = ctx["problem"]
        if ctx.get("echo"):
            text += got(ctx["got"] if "got" in ctx else first["input"])
    elif first["type"] == "missing":
        text = "required key is missing"
    else:                                             # the library's own wording
        msg = first["msg"]
        text = msg[:1].lower() + msg[1:] + got(first["input"])
    return ScenarioError(path or "scenario", text)
