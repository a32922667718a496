"""Straight-line C from a per-vehicle CasADi function, as a loop over the vehicles.

``vector_loop(f, name, shared)`` walks the expanded SX algorithm of ``f`` (one vehicle:
inputs and outputs are column vectors) and emits a C function that evaluates it for
``count`` vehicles at once in a structure-of-arrays layout: element ``r`` of vehicle
``v`` of a per-vehicle argument or result is at ``[r * s + v]`` (s, the row stride, is
a run-time argument: s = count = N for plain SoA, or a tile's width), a ``shared`` input (the same for every vehicle: time, parameters) is read at
``[r]``. Every instruction becomes one ``const double`` assignment, in the order of the
SX algorithm and with the operation CasADi's interpreter applies, so without
reassociating flags the result is the interpreter's bit for bit. Instructions that
depend on shared inputs and constants only are hoisted out of the loop (computed once
a call, not once a vehicle). The loop carries ``#pragma omp simd``: with
``-fopenmp-simd`` and the flags of ``SIMD_FLAGS`` gcc vectorizes it across vehicles and
calls glibc's vector math library (libmvec) for the transcendental functions, declared
``omp declare simd`` in ``PREAMBLE`` under ``AUVSWARM_SIMD_LIBM``.

Usage (any per-vehicle function, e.g. an onboard controller or a plant block)::

    text = PREAMBLE + vector_loop(f.expand(), "my_loop", shared=("prm", "t"))
    # C: void my_loop(casadi_int s, casadi_int count, const double* const* arg,
    #                 double* const* res)
    #    arg[i]: input i (f's order); res[k]: output k, both SoA with row stride s;
    #    my_loop(n, n, arg, res) evaluates n vehicles stored [r * n + v]

With ``blocked=True`` the vehicles are stored in blocks of ``lanes``: element ``r`` of
vehicle ``v`` of argument k at ``[(v / lanes) * rows_k * lanes + r * lanes + v % lanes]``,
``rows_k`` the rows of a block of that array (run-time, ``in_rows[k]`` / ``out_rows[k]``),
and the function is ``name(count, arg, in_rows, res, out_rows, ahead)``: a loop over the
blocks around the vector loop over a block's lanes, and with ``ahead`` > 0 a prefetch of
the lines of the block ``ahead`` vehicles on that it reads or writes, a block at a time.
A block's rows are contiguous, so a loop reads each array in order, a few streams
whatever the rows.

``scalar_function(f, name)`` emits a function of shared inputs only (no loop).
"""
from __future__ import annotations

import math
import re
from collections.abc import Iterable

import casadi as ca

from auvswarm.codegen import schedule

#: Flags under which the loops vectorize, values unchanged: no errno, no traps, and sin
#: and cos not fused into one complex sincos (gcc does not vectorize complex values).
SIMD_FLAGS = ("-fopenmp-simd", "-fno-math-errno", "-fno-trapping-math",
              "-fno-builtin-sin", "-fno-builtin-cos", "-DAUVSWARM_SIMD_LIBM")

_SIMD_MATH = ("sin", "cos", "tan", "asin", "acos", "atan", "tanh", "sinh", "cosh", "exp",
              "log", "sqrt")

#: Declarations every emitted file starts with: ``casadi_int`` and, for vectorized
#: builds, glibc's vector variants of the math functions (libmvec, ``-lmvec``).
PREAMBLE = ("#include <math.h>\n#include <string.h>\n\n"
            "#ifndef casadi_int\n#define casadi_int long long int\n#endif\n\n"
            "#ifdef AUVSWARM_SIMD_LIBM\n"
            + "".join(f"#pragma omp declare simd notinbranch\nextern double {fn}(double) "
                      "__attribute__((const));\n" for fn in _SIMD_MATH if fn != "sqrt")
            + "".join(f"#pragma omp declare simd notinbranch\nextern double {fn}(double, "
                      "double) __attribute__((const));\n" for fn in ("atan2", "pow"))
            + "#endif\n\n")

_UNARY = {"OP_NEG": "(-{0})", "OP_SQ": "({0}*{0})", "OP_TWICE": "(2.*{0})",
          "OP_INV": "(1./{0})", "OP_FABS": "fabs({0})", "OP_NOT": "({0}==0 ? 1. : 0.)",
          "OP_SIGN": "({0}<0 ? -1. : ({0}>0 ? 1. : {0}))", "OP_FLOOR": "floor({0})",
          "OP_CEIL": "ceil({0})", "OP_ERF": "erf({0})", "OP_LOG1P": "log1p({0})",
          "OP_EXPM1": "expm1({0})", "OP_ASINH": "asinh({0})", "OP_ACOSH": "acosh({0})",
          "OP_ATANH": "atanh({0})"}
_UNARY.update({f"OP_{fn.upper()}": fn + "({0})" for fn in _SIMD_MATH})
_BINARY = {"OP_ADD": "({0}+{1})", "OP_SUB": "({0}-{1})", "OP_MUL": "({0}*{1})",
           "OP_DIV": "({0}/{1})", "OP_POW": "pow({0},{1})", "OP_CONSTPOW": "pow({0},{1})",
           "OP_ATAN2": "atan2({0},{1})",
           # comparisons and logic as selections of 1 and 0, the values of C's int
           # results: gcc vectorizes a long loop of selections where a mix of int-to-double
           # conversions can leave it without a vector type
           "OP_LT": "(({0}<{1}) ? 1. : 0.)",
           "OP_LE": "(({0}<={1}) ? 1. : 0.)", "OP_EQ": "(({0}=={1}) ? 1. : 0.)",
           "OP_NE": "(({0}!={1}) ? 1. : 0.)", "OP_AND": "(({0}&&{1}) ? 1. : 0.)",
           "OP_OR": "(({0}||{1}) ? 1. : 0.)", "OP_IF_ELSE_ZERO": "({0}==0 ? 0. : {1})",
           "OP_COPYSIGN": "copysign({0},{1})", "OP_FMOD": "fmod({0},{1})",
           "OP_HYPOT": "hypot({0},{1})",
           # fmin/fmax as selections (NaN operand: the other one, as fmin/fmax), which
           # gcc vectorizes without -ffinite-math-only
           "OP_FMIN": "(({0}<={1} || {1}!={1}) ? {0} : {1})",
           "OP_FMAX": "(({0}>={1} || {1}!={1}) ? {0} : {1})"}
_OPS = {getattr(ca, k): k for k in dir(ca) if k.startswith("OP_")}


class UnsupportedOperation(ValueError):
    """An SX operation this emitter has no C for (the message names it)."""


def _constant(x: float) -> str:
    if math.isnan(x):
        return "NAN"
    if math.isinf(x):
        return "INFINITY" if x > 0 else "(-INFINITY)"
    return repr(float(x))


def _statements(f: ca.Function, access: list[str], store: str, prefix: str = "w",
                arrays: list[str] | None = None) -> tuple[list[str], list[str]]:
    """(hoisted, per-vehicle) C statements of ``f``'s algorithm, in its order.

    ``access[i]``: the index of element ``{r}`` of input i, e.g. ``"{r}*s+v"``; an
    input whose index names no variable (``"{r}"``) is shared; one that starts with
    ``=`` is a per-vehicle C value instead of an array (``"=s{r}"``: the local ``s3``
    for element 3). ``store``: the statement writing element ``{r}`` of output ``{o}``
    from ``{w}``. ``prefix``: of the statements' SSA names; ``arrays``: the C name of each
    input's array (default ``i0``, ``i1``, ...).
    """
    arrays = arrays or [f"i{i}" for i in range(f.n_in())]
    last: dict[int, str] = {}          # work slot -> the SSA name that holds it now
    invariant: set[str] = set()
    hoisted: list[str] = []
    body: list[str] = []
    for k in range(f.n_instructions()):
        op = _OPS[f.instruction_id(k)]
        ins, outs = f.instruction_input(k), f.instruction_output(k)
        if op == "OP_OUTPUT":
            body.append(store.format(o=outs[0], r=outs[1], w=last[ins[0]]))
            continue
        w = f"{prefix}{k}"
        if op == "OP_INPUT" and access[ins[0]].startswith("="):
            expr, inv = access[ins[0]][1:].format(r=ins[1]), False
        elif op == "OP_INPUT":
            expr = f"{arrays[ins[0]]}[{access[ins[0]].format(r=ins[1])}]"
            inv = access[ins[0]] == "{r}"
        elif op == "OP_CONST":
            expr, inv = _constant(f.instruction_constant(k)), True
        else:
            args = [last[j] for j in ins]
            table = _UNARY if len(args) == 1 else _BINARY
            if op not in table:
                raise UnsupportedOperation(f"{f.name()}: no C for {op}")
            expr, inv = table[op].format(*args), all(a in invariant for a in args)
        (hoisted if inv else body).append(f"const double {w} = {expr};")
        if inv:
            invariant.add(w)
        last[outs[0]] = w
    return hoisted, body


def _pruned(hoisted: list[str], body: list[str]) -> tuple[list[str], list[str]]:
    """(hoisted, body) less the assignments whose value nothing after them reads (what
    an output left unwritten needed only), so that the C has no unused variable."""
    kept: set[str] = set()
    used: set[str] = set()
    for st in reversed(hoisted + body):
        name = st.split(" = ", 1)[0][len("const double "):] if st.startswith("const ") else None
        if name is not None and name not in used:
            continue
        used.update(re.findall(r"\b[a-z]+\d+\b", st.split(" = ", 1)[1] if name else st))
        kept.add(st)
    return [st for st in hoisted if st in kept], [st for st in body if st in kept]


def _check_columns(f: ca.Function) -> None:
    for i in range(f.n_in()):
        if f.size2_in(i) != 1 or not f.sparsity_in(i).is_dense():
            raise ValueError(f"{f.name()}: input {f.name_in(i)} must be a dense column")
    for i in range(f.n_out()):
        if f.size2_out(i) != 1 or not f.sparsity_out(i).is_dense():
            raise ValueError(f"{f.name()}: output {f.name_out(i)} must be a dense column")


def _pointers(n_in: int, n_out: int, statements: list[str], at: str = "",
              inputs: set[int] | None = None, results: bool = True,
              alias: tuple[int, int] | None = None) -> list[str]:
    """The argument and result pointers the statements use, ``restrict``: a loop's
    inputs and outputs never overlap (the driver's buffers are distinct) but for
    ``alias`` = (result, input), which may be one array. ``at``: the offset of a block
    (``" + b * in_rows[{i}]"``, ``out_rows`` for results); ``inputs``: these inputs only
    (default every one the statements read); ``results``: the results' pointers too."""
    text = "\n".join(statements)
    out, src = alias or (-1, -1)
    ins = [f"  const double* {'' if i == src else 'restrict '}i{i} = arg[{i}]{at.format(i=i)};"
           for i in range(n_in) if f"i{i}[" in text and (inputs is None or i in inputs)]
    if not results:
        return ins
    return ins + [f"  double* {'' if i == out else 'restrict '}o{i} = "
                  f"res[{i}]{at.format(i=i).replace('in_', 'out_')};" for i in range(n_out)]


def vector_loop(f: ca.Function, name: str, shared: Iterable[str] = (),
                rows: Iterable[int] | None = None, lanes: int = 1,
                group_calls: bool = False, blocked: bool = False,
                alias: tuple[int, int] | None = None) -> str:
    """C of ``name(s, count, arg, res)``: ``f`` for vehicles v = 0..count−1 (SoA with row
    stride s, see the module).

    Parameters
    ----------
    f : casadi.Function
        One vehicle's function, an SX function (``expand()`` an MX one); every input
        and output a dense column.
    name : str
        The C function's name (``static``: the caller's driver calls it).
    shared : iterable of str
        Names of inputs that are the same for every vehicle (read at ``[r]``).
    rows : iterable of int, optional
        Write only these elements of the first output, and compute only what they
        need; default all.
    lanes : int
        A promise of the caller: ``count`` is a positive multiple of ``lanes`` (the
        swarm driver's whole vectors). With ``lanes`` > 1 the loop tells the compiler so,
        and gcc emits no remainder loops (half the code of a loop); calling it with
        another ``count`` is then undefined behaviour.
    group_calls : bool
        Order the loop body's statements by ``schedule.by_calls`` (the math library's
        calls of a level together, the other statements just before their readers):
        fewer values live across the calls, the same values bit for bit; default the
        SX algorithm's order.
    blocked : bool
        The vehicles in blocks of ``lanes`` (see the module): the function is
        ``name(count, arg, in_rows, res, out_rows, ahead)``; default plain SoA,
        ``name(s, count, arg, res)``.
    alias : (int, int), optional
        (result, input) that may be one array, an update in place: their pointers are not
        ``restrict`` and each store of the result comes after the loop body's reads of
        the same element of the input.

    Raises
    ------
    UnsupportedOperation
        If the algorithm holds an operation without a C form here.
    """
    _check_columns(f)
    shared = tuple(shared)
    at = _index(lanes, blocked)
    access = ["{r}" if f.name_in(i) in shared else at for i in range(f.n_in())]
    hoisted, body = _statements(f, access, f"o{{o}}[{at}] = {{w}};")
    if rows is not None:
        keep = {f"o0[{at.format(r=r)}]" for r in rows}
        hoisted, body = _pruned(hoisted, [st for st in body if not st.startswith("o0[")
                                          or st.split(" = ")[0] in keep])
    head = (f"/* {f.name()}: {', '.join(f.name_in())} -> {', '.join(f.name_out())}; shared: "
            f"{', '.join(shared) or 'none'} */")
    return _loop(head, name, (f.n_in(), f.n_out(), _shared_inputs(access)), hoisted, body,
                 lanes, group_calls, blocked, alias)


def fused_loop(first: ca.Function, then: ca.Function, name: str, shared: Iterable[str] = (),
               after: tuple[ca.Function, str, list[int], list[int]] | None = None,
               lanes: int = 1, group_calls: bool = False, blocked: bool = False,
               alias: tuple[int, int] | None = None) -> str:
    """C of ``name(s, count, arg, res)``: ``then(first(a)[0], b)`` in one loop over the
    vehicles, ``first``'s output held in locals (never stored): each statement is one of
    ``vector_loop(first)`` or ``vector_loop(then)``, so the values are theirs bit for bit.
    The arguments are ``first``'s inputs, then ``then``'s after its first; the results
    ``then``'s (SoA with row stride s; ``shared`` inputs, by name, read at ``[r]``).

    ``after = (g, feed, rows, g_rows)``: also ``g`` in the same loop, its input named
    ``feed`` being ``then``'s first output (held in locals), its other inputs the loop's
    inputs of the same names; then only ``rows`` of ``then``'s first output are stored
    (result 0) and ``g_rows`` of ``g``'s first output (result 1). ``lanes``,
    ``group_calls``, ``blocked``, ``alias``: as ``vector_loop``'s.
    """
    _check_columns(first)
    _check_columns(then)
    if first.n_out() != 1 or first.size1_out(0) != then.size1_in(0):
        raise ValueError(f"{first.name()}: one output, the size of {then.name()}'s first input")
    shared, nf = tuple(shared), first.n_in()
    names = [*first.name_in(), *then.name_in()[1:]]
    at = _index(lanes, blocked)
    access = ["{r}" if k in shared else at for k in names]
    h1, b1 = _statements(first, access[:nf], "const double s{r} = {w};", prefix="a")
    h2, b2 = _statements(then, ["=s{r}", *access[nf:]],
                         f"o{{o}}[{at}] = {{w}};" if after is None else "const double t{r} = {w};",
                         arrays=[""] + [f"i{nf + i}" for i in range(then.n_in() - 1)])
    h3: list[str] = []
    b3: list[str] = []
    n_out = then.n_out()
    if after is not None:
        g, feed, rows, g_rows = after
        idx = {k: i for i, k in enumerate(names)}
        h3, b3 = _statements(g, ["=t{r}" if k == feed else access[idx[k]] for k in g.name_in()],
                             f"o1[{at}] = {{w}};", prefix="g",
                             arrays=["" if k == feed else f"i{idx[k]}" for k in g.name_in()])
        keep = {f"o1[{at.format(r=r)}]" for r in g_rows}
        b3 = [st for st in b3 if not st.startswith("o1[") or st.split(" = ")[0] in keep]
        b3 += [f"o0[{at.format(r=r)}] = t{r};" for r in rows]
        n_out = 2
    hoisted, body = _pruned(h1 + h2 + h3, b1 + b2 + b3)
    head = (f"/* {then.name()}({first.name()}(...)): {', '.join(names)} -> "
            f"{', '.join(then.name_out())}; shared: {', '.join(shared) or 'none'} */")
    return _loop(head, name, (len(names), n_out, _shared_inputs(access)), hoisted, body,
                 lanes, group_calls, blocked, alias)


def _index(lanes: int, blocked: bool) -> str:
    """The index of element ``{r}`` of a vehicle's array: plain SoA of row stride s, or
    lane v of a block of ``lanes`` (the block's pointer set by the loop over blocks)."""
    return f"{{r}}*{lanes}+v" if blocked else "{r}*s+v"


def _shared_inputs(access: list[str]) -> set[int]:
    return {i for i, a in enumerate(access) if a == "{r}"}


def _loop(head: str, name: str, args: tuple[int, int, set[int]], hoisted: list[str],
          body: list[str], lanes: int = 1, group_calls: bool = False,
          blocked: bool = False, alias: tuple[int, int] | None = None) -> str:
    """The C function: ``args`` = (inputs, results, the shared inputs' indices)."""
    n_in, n_out, shared = args
    used = hoisted + body
    # the trip count's promise lets gcc drop the vector and scalar remainder loops (gcc 12
    # does with this order of the two tests, not with count <= 0 first)
    promise = ([f"  if (count % {lanes} != 0 || count <= 0) __builtin_unreachable();"]
               if lanes > 1 else [])
    pair = (f"o{alias[0]}", f"i{alias[1]}") if alias else None
    body = (schedule.by_calls(body, pair) if group_calls
            else schedule.after_reads(body, *pair) if pair else body)
    if not blocked:
        return "\n".join(
            [head,
             f"static void {name}(casadi_int s, casadi_int count, const double* const* arg, "
             "double* const* res) {",
             *_pointers(n_in, n_out, used, alias=alias), *("  " + s for s in hoisted), *promise,
             "  #pragma omp simd", "  for (casadi_int v = 0; v < count; ++v) {",
             *("    " + s for s in body), "  }", "}", ""])
    # a block's rows: its lanes' elements, row after row (see the module)
    per_vehicle = ["  " + p for p in _pointers(n_in, n_out, used, " + b * in_rows[{i}]",
                                                 set(range(n_in)) - shared, alias=alias)]
    return "\n".join(
        [head,
         f"static void {name}(casadi_int count, const double* const* arg, "
         "const casadi_int* in_rows, double* const* res, const casadi_int* out_rows, "
         "casadi_int ahead) {",
         *_pointers(n_in, n_out, used, inputs=shared, results=False),
         *("  " + s for s in hoisted), *promise,
         f"  for (casadi_int b = 0; b < count; b += {lanes}) {{", *per_vehicle,
         *_prefetches(body, lanes),
         "    #pragma omp simd", f"    for (casadi_int v = 0; v < {lanes}; ++v) {{",
         *("      " + s for s in body), "    }", "  }", "}", ""])


def _prefetches(body: list[str], lanes: int) -> list[str]:
    """With ``ahead`` > 0: a prefetch of each row the body reads or writes of the block
    ``ahead`` vehicles on (its first cache line: all of it at 8 lanes), before the
    block's vector loop (gcc vectorizes no loop that holds a prefetch)."""
    text = "\n".join(body)
    lines = [f"      __builtin_prefetch({a}{k} + ahead * {'in' if a == 'i' else 'out'}_rows[{k}]"
             f" + {int(r) * lanes}, {int(a == 'o')}, 3);"
             for a, k, r in sorted({(a, int(k), int(r)) for a, k, r in re.findall(
                 rf"\b([io])(\d+)\[(\d+)\*{lanes}\+v\]", text)})]
    return ["    if (ahead) {", *lines, "    }"] if lines else []


def scalar_function(f: ca.Function, name: str) -> str:
    """C of ``name(arg, res)``: ``f`` once, every input shared (dense columns)."""
    _check_columns(f)
    hoisted, body = _statements(f, ["{r}"] * f.n_in(), "o{o}[{r}] = {w};")
    return "\n".join([f"/* {f.name()}: {', '.join(f.name_in())} -> "
                      f"{', '.join(f.name_out())} */",
                      f"static void {name}(const double* const* arg, double* const* res) {{",
                      *_pointers(f.n_in(), f.n_out(), hoisted + body),
                      *("  " + s for s in hoisted + body), "}", ""])


def edge_sum(f: ca.Function, name: str) -> str:
    """C of ``name(n, i, j, x, a, acc)``: add ``f(x_i, x_j, a)`` to ``acc``.

    ``f`` is the term of one edge (i, j) of a sum over a vehicle's neighbours: inputs
    two vehicles' columns of the array ``x`` and the edge's weight, outputs one dense
    column, accumulated into ``acc[r]``. ``x`` is tiled: element r of vehicle i at
    ``AUVSWARM_AT(rows, r, i)``, a macro the including file defines.
    """
    _check_columns(f)
    if f.n_in() != 3 or f.n_out() != 1 or f.size1_in(2) != 1:
        raise ValueError(f"{f.name()}: an edge term is (x_i, x_j, a) -> one column")
    rows = f.size1_in(0)
    hoisted, body = _statements(f, [f"AUVSWARM_AT({rows}, {{r}}, i)",
                                    f"AUVSWARM_AT({rows}, {{r}}, j)", "{r}"],
                                "acc[{r}] += {w};")
    return "\n".join([f"/* {f.name()}: the term of edge (i, j) */",
                      f"static inline void {name}(casadi_int i, casadi_int j, "
                      "const double* restrict i0, double a, double* restrict acc) {",
                      "  const double* restrict i1 = i0;", "  const double i2[1] = {a};",
                      *("  " + s for s in hoisted + body), "}", ""])
