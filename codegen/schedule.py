"""An order of a loop body's statements that keeps few values live across math calls.

A vectorized loop calls the vector math library (libmvec) for its transcendental
functions, and such a call clobbers every vector register: a value computed before a
call and read after it is stored to the stack and loaded again. The SX algorithm's order
(codegen/soa.py) interleaves the calls with the arithmetic, so many values cross many
calls. ``by_calls`` reorders the statements, each one unchanged (the same operation on
the same operands, so the results are the same bit for bit), into phases:

* a call's *level* is the largest number of calls on a chain of statements ending in
  it (a call of a value no call precedes: level 1); the calls of one level run together,
  as one group (the level's calls depend only on lower levels);
* every other statement runs in the last phase before the earliest of its readers
  (as late as it can: a value is computed just before the group or phase that reads
  it, so it crosses as few groups as its readers force), one that only an output reads
  as early as its operands allow (its store then frees it);
* a store right after its value; within a phase the statements keep their order.

Measured in the swarm kernel's rate loops (``auvswarm bench``, docs/generated-c.md):
a sixth fewer stack loads and stores, and a rate loop some 16 % faster.
"""
from __future__ import annotations

import re

#: The functions a loop body calls in a library (sqrt, fabs, floor and the selections
#: are instructions).
CALLS = ("sin", "cos", "tan", "asin", "acos", "atan", "tanh", "sinh", "cosh", "exp", "log",
         "atan2", "pow", "erf", "log1p", "expm1", "asinh", "acosh", "atanh", "fmod", "hypot")
_CALL = re.compile(r"\b(?:" + "|".join(CALLS) + r")\(")
_NAME = re.compile(r"\b[a-z]+\d+\b")


def _parse(body: list[str]) -> tuple[list[str | None], list[list[int]], list[bool]]:
    """(the name each statement defines, None for a store; the statements whose values
    it reads; whether it calls the math library)."""
    names: list[str | None] = []
    reads: list[list[int]] = []
    calls: list[bool] = []
    at: dict[str, int] = {}
    for k, st in enumerate(body):
        lhs, expr = st.split(" = ", 1)
        name = lhs[len("const double "):] if lhs.startswith("const double ") else None
        reads.append(sorted({at[u] for u in _NAME.findall(expr) if u in at}))
        calls.append(bool(_CALL.search(expr)))
        names.append(name)
        if name is not None:
            at[name] = k
    return names, reads, calls


def _phases(names: list[str | None], reads: list[list[int]], calls: list[bool]
            ) -> list[int]:
    """Each definition's slot: 2 l - 1 for a call of level l, an even slot for the
    others (2 l: after the calls of level l, before those of level l + 1)."""
    level = [0] * len(names)
    readers: list[list[int]] = [[] for _ in names]
    for k, ins in enumerate(reads):
        level[k] = max((level[j] for j in ins), default=0) + calls[k]
        for j in ins:
            if names[k] is not None:
                readers[j].append(k)
    slot = [0] * len(names)
    for k in reversed(range(len(names))):
        if calls[k]:
            slot[k] = 2 * level[k] - 1
        elif readers[k]:   # the readers' slots are set: they come later in the body
            slot[k] = min(slot[u] - calls[u] for u in readers[k])
        else:
            slot[k] = 2 * level[k]
    return slot


def by_calls(body: list[str], alias: tuple[str, str] | None = None) -> list[str]:
    """The statements of ``body`` (``const double NAME = EXPR;`` definitions in an order
    that defines each name before it is read, and ``ARRAY[INDEX] = NAME;`` stores) in
    the order of the module: the calls of each level together, every other definition
    just before the phase that first reads it, each store right after its value.
    ``alias = (out, in)``: the array ``out`` may be ``in`` (an update in place), so a store
    ``out[INDEX]`` comes after every read ``in[INDEX]`` too."""
    names, reads, calls = _parse(body)
    slot = _phases(names, reads, calls)
    stores: dict[int, list[int]] = {}
    loose = []   # stores of values defined outside the body (hoisted): first
    for k, name in enumerate(names):
        if name is None and reads[k]:
            stores.setdefault(reads[k][-1], []).append(k)
        elif name is None:
            loose.append(k)
    order = sorted((k for k, name in enumerate(names) if name is not None),
                   key=lambda k: (slot[k], k))
    out = [body[k] for k in loose]
    for k in order:
        out += [body[k], *(body[s] for s in stores.get(k, []))]
    return out if alias is None else after_reads(out, *alias)


def after_reads(body: list[str], out: str, src: str) -> list[str]:
    """``body`` with each store ``out[INDEX] = ...;`` moved after the last read
    ``src[INDEX]`` that followed it (nothing reads a store: moving one later changes no
    value)."""
    last = {m.group(1): k for k, st in enumerate(body)
            if (m := re.search(rf"= {src}\[([^\]]+)\];$", st))}
    moved: dict[int, list[str]] = {}
    kept = []
    for k, st in enumerate(body):
        m = re.match(rf"{out}\[([^\]]+)\] = ", st)
        if m and last.get(m.group(1), -1) > k:
            moved.setdefault(last[m.group(1)], []).append(st)
        else:
            kept.append((k, st))
    res = []
    for k, st in kept:
        res += [st, *moved.get(k, [])]
    return res
