"""Measured cost of each class of operation in emitted loops, for the roofline.

``loop_operations(c_text)`` counts the operations one vehicle executes in an emitted loop
(codegen/soa.py): the statements inside the loop only (what depends on shared inputs
alone is hoisted out and done once a call), after merging the statements that compute
the same expression (as gcc's common-subexpression elimination at best would, operands
of + and * in either order), by class: arithmetic, division, square root, each
transcendental function; loads, stores and copies are not counted. ``costs(work)`` emits
one loop per class holding ``WIDTH`` independent operations of that class per vehicle
(arithmetic, division and square root: ``DEPTH`` of them in a chain each, so that it is
bound by the arithmetic units, not by loads and stores), compiles it twice (``BUILDS``:
scalar code with the scalar libm, and the swarm kernel's flags with libmvec) and times
it over ``N`` vehicles, the best of several: seconds per operation and element, less
the time of a move of the same inputs and output (a copy for one input, a sum for two:
at least the probe's own loads and stores). The rows are ``STRIDE`` doubles apart, not
a multiple of 4 KiB: ``WIDTH`` rows at such a distance share the L1 cache's sets, and a
copy ran 9x slower, which priced the memory above some probes and those at zero.
A probe's time is at most its operations' time plus its memory traffic, and the move's
at least that traffic, so the difference, over the operations, is at most an
operation's time at its best throughput: counts priced at those costs are a lower bound
on a loop's time (each counted operation is at least one instruction; no memory
traffic): the compute roofline of sim/tools/bench.py.

The memory term: ``loop_bytes(c_text)``, the bytes one vehicle's elements of the loop's
arrays occupy (each element read or written counted once, write-allocate reads and
spills left out), and ``bandwidth(work, sizes)``, the best rate at which a vectorized
read of a buffer of each size runs here (a buffer that fits a cache is read at that
cache's rate; reading only is faster than reading and writing). Bytes over that rate
are a second lower bound; the roofline is the larger of the two.
"""
from __future__ import annotations

import ctypes
import re
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import casadi as ca
import numpy as np

from auvswarm.codegen import build, soa, swarm_kernel

_TRANSCENDENTAL = ("sin", "cos", "tan", "asin", "atan", "tanh", "atan2", "exp", "log", "pow")
_CLASSES = {"OP_DIV": "div", "OP_INV": "div", "OP_SQRT": "sqrt", "OP_INPUT": "memory",
            "OP_OUTPUT": "memory", "OP_CONST": None, "OP_CONSTPOW": "pow",
            **{f"OP_{fn.upper()}": fn for fn in _TRANSCENDENTAL}}
_OPS = {getattr(ca, k): k for k in dir(ca) if k.startswith("OP_")}
#: Independent operations per vehicle in a calibration loop, vehicles per call, and the
#: operations in a chain of the arithmetic, division and square-root probes.
WIDTH, N, DEPTH = 16, 4096, 64
#: The distance of a probe's rows, in doubles: N and a few cache lines (see the module).
STRIDE = N + 40
#: The probes of a chain of DEPTH operations; the probes of two inputs (their move is a
#: sum, ``"move2"``).
_CHAINED = {"arith", "div", "sqrt"}
_TWO_INPUTS = {"arith", "div", "atan2", "pow"}
_CALLS = {"sin", "cos", "tan", "asin", "acos", "atan", "tanh", "sinh", "cosh", "exp", "log",
          "sqrt", "atan2", "pow"}
#: The two builds: (flags, libraries).
BUILDS = {"scalar": (("-O2", "-fno-tree-vectorize", "-ffp-contract=off"), ("-lm",)),
          "simd": (swarm_kernel.CFLAGS, swarm_kernel.LIBS)}


def op_class(op: str) -> str | None:
    """The class of an SX operation name (``"OP_ADD"``); None for constants."""
    return _CLASSES.get(op, "arith")


def op_counts(f: ca.Function) -> Counter:
    """Operations of ``f``'s SX algorithm by class."""
    c: Counter = Counter()
    for k in range(f.n_instructions()):
        cls = op_class(_OPS[f.instruction_id(k)])
        if cls is not None:
            c[cls] += 1
    return c


def _chains(x: ca.SX, y: ca.SX, op: Callable[[ca.SX, ca.SX], ca.SX]) -> ca.SX:
    """WIDTH chains of DEPTH operations ``op``, interleaved (step d of every chain, then step
    d + 1): independent operations follow one another, so throughput, not latency, bounds."""
    for _ in range(DEPTH):
        x = op(x, y)
    return x


def loop_operations(c_text: str) -> Counter:
    """Operations by class that one vehicle runs in the emitted loop ``c_text`` (one C
    function of codegen/soa.py: its loop body, or all of it without a loop), equal
    expressions counted once (see the module)."""
    body = c_text.split("#pragma omp simd", 1)[-1]
    alias: dict[str, str] = {}
    seen: dict[str, str] = {}
    c: Counter = Counter()
    for name, expr in re.findall(r"const double (\w+) = (.*);", body):
        expr = re.sub(r"\b[a-z]+\d+\b", lambda m: alias.get(m.group(0), m.group(0)), expr)
        key = re.sub(r"^\((\w+)([+*])(\w+)\)$",
                     lambda m: "(" + m.group(2).join(sorted((m.group(1), m.group(3)))) + ")", expr)
        if key in seen:
            alias[name] = seen[key]
            continue
        seen[key] = name
        call = re.match(r"(\w+)\(", expr)
        if re.fullmatch(r"[a-z]+\d+(\[.*\])?", expr) or re.fullmatch(r"[-+.\deE()]+", expr):
            continue                        # a load or a copy: memory, not counted
        c["div" if "/" in expr else call.group(1) if call and call.group(1) in _CALLS
          else "arith"] += 1
    return c


def loop_bytes(c_text: str) -> int:
    """Bytes of one vehicle's distinct array elements that the emitted loop ``c_text``
    reads (``iK[...]``) or writes (``oK[...] =``): a lower bound on its memory traffic."""
    body = c_text.split("#pragma omp simd", 1)[-1]
    loads = set(re.findall(r"\bi\d+\[[^\]]*\bv\]", body))
    stores = set(re.findall(r"\bo\d+\[[^\]]*\bv\] =", body))
    return 8 * (len(loads) + len(stores))


#: The read probe (``bandwidth``): ``reads`` vectorized sums of a buffer, into
#: ``READ_SUMS`` independent partial sums (the elements i of a block of READ_SUMS into
#: sum i: 8 AVX2 or 4 AVX-512 accumulators), so that the additions' latency does not
#: bound the rate (one accumulator, 4 or 8 lanes, one addition each 3 or 4 cycles, read
#: at a third of the L2 cache's rate on an AVX2 CPU); the repeats in C, so that a small
#: buffer's time is not the call's.
READ_SUMS = 32
_READ_PROBE = f"""
double probe_read(long long n, const double* x, long long reads) {{
  double total = 0.0;
  for (long long k = 0; k < reads; ++k) {{
    double acc[{READ_SUMS}] = {{0.0}};
    long long i = 0;
    for (; i + {READ_SUMS} <= n; i += {READ_SUMS}) {{
      #pragma omp simd
      for (int j = 0; j < {READ_SUMS}; ++j) acc[j] += x[i + j];
    }}
    for (; i < n; ++i) acc[0] += x[i];
    for (int j = 0; j < {READ_SUMS}; ++j) total += acc[j];
  }}
  return total;
}}
"""


def bandwidth(work: Path, sizes: list[int], repeats: int = 9) -> dict[int, float]:
    """Bytes per second of the fastest of ``repeats`` timings of reading a buffer of each
    of ``sizes`` bytes (warm: read once before timing; each timing reads 256 MiB in all,
    the buffer as often as that takes), compiled with the kernel's flags."""
    built = build.build_sources("calibrate_read", {"calibrate_read.c": _READ_PROBE.encode()},
                                work, build.find_compiler(), build.CFLAGS + swarm_kernel.CFLAGS,
                                swarm_kernel.LIBS)
    fn = ctypes.CDLL(str(built.library)).probe_read
    fn.argtypes = [ctypes.c_longlong, ctypes.c_void_p, ctypes.c_longlong]
    fn.restype = ctypes.c_double
    out = {}
    for size in sizes:
        buf = np.ones(max(size // 8, 1))
        reads = max(1, (1 << 28) // buf.nbytes)
        fn(buf.size, buf.ctypes.data, 1)
        best = float("inf")
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn(buf.size, buf.ctypes.data, reads)
            best = min(best, (time.perf_counter() - t0) / reads)
        out[size] = buf.nbytes / best
    return out


def _probe(cls: str) -> ca.Function:
    x, y = ca.SX.sym("x", WIDTH), ca.SX.sym("y", WIDTH)
    # y in (0.1, 0.9): a chain of products or quotients stays normal over DEPTH steps
    ops = {"memory": lambda a, b: a, "move2": lambda a, b: a + b, "arith": lambda a, b: a * b,
           "div": lambda a, b: a / b, "sqrt": lambda a, b: ca.sqrt(a), "atan2": ca.atan2,
           "pow": lambda a, b: a ** b}
    op = ops.get(cls, lambda a, b: getattr(ca, cls)(a))
    if cls in _CHAINED:
        return ca.Function(f"probe_{cls}", [x, y], [_chains(x, y, op)])
    return ca.Function(f"probe_{cls}", [x, y], [ca.vertcat(*(op(x[i], y[i]) for i in range(WIDTH)))])


def _library(work: Path, name: str, classes: list[str]) -> ctypes.CDLL:
    flags, libs = BUILDS[name]
    src = soa.PREAMBLE + "".join(
        soa.vector_loop(_probe(c), f"k_{c}") + f"void probe_{c}(casadi_int n, const double* "
        f"const* arg, double* const* res) {{ k_{c}({STRIDE}, n, arg, res); }}\n"
        for c in classes)
    built = build.build_sources(f"calibrate_{name}", {f"calibrate_{name}.c": src.encode()},
                                work, build.find_compiler(), build.CFLAGS + flags, libs)
    return ctypes.CDLL(str(built.library))


def _seconds(fns: dict[str, ctypes._CFuncPtr], arg, res, rounds: int = 3,
             repeats: int = 10) -> dict[str, float]:
    """Each probe's best of ``rounds`` × ``repeats`` short timings: ``repeats`` in a row a
    probe (in turn with the others, sin and cos ran 1.5x slower), the probes taking turns
    round by round, so that a spell of the shared machine's other work, which only adds,
    falls on some of each probe's timings rather than on all of one probe's."""
    best = dict.fromkeys(fns, float("inf"))
    for fn in fns.values():
        fn.argtypes = [ctypes.c_longlong, ctypes.c_void_p, ctypes.c_void_p]
    for _ in range(rounds):
        for c, fn in fns.items():
            for _ in range(repeats):
                t0 = time.perf_counter()
                for _ in range(4):
                    fn(N, arg, res)
                best[c] = min(best[c], (time.perf_counter() - t0) / 4)
    return best


def lowest(*measured: dict[str, dict[str, float]]) -> dict[str, dict[str, float]]:
    """Each build's and class's lowest price of several ``costs`` (each one a lower bound,
    so their minimum is too, and the nearest the machine came to its best)."""
    return {b: {c: min(m[b][c] for m in measured) for c in measured[0][b]}
            for b in measured[0]}


def costs(work: Path) -> dict[str, dict[str, float]]:
    """Seconds per operation per vehicle of each class, per build of ``BUILDS``."""
    classes = ["memory", "move2", "arith", "div", "sqrt", *_TRANSCENDENTAL]
    rng = np.random.default_rng(0)
    bufs = ([rng.uniform(0.1, 0.9, (WIDTH, STRIDE)) for _ in range(2)]
            + [np.zeros((WIDTH, STRIDE))])
    arg = (ctypes.c_void_p * 2)(bufs[0].ctypes.data, bufs[1].ctypes.data)
    res = (ctypes.c_void_p * 1)(bufs[2].ctypes.data)
    out = {}
    for name in BUILDS:
        lib = _library(work, name, classes)
        timed = _seconds({c: getattr(lib, f"probe_{c}") for c in classes}, arg, res)
        per = {c: v / (N * WIDTH) for c, v in timed.items()}
        out[name] = {c: per["memory"] / 2 if c == "memory" else
                     max(v - per["move2" if c in _TWO_INPUTS else "memory"], 0.0)
                     / (DEPTH if c in _CHAINED else 1)
                     for c, v in per.items() if c != "move2"}
    return out
