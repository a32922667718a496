"""The swarm kernel: per-vehicle loops (codegen/soa.py) and the generic driver.

One C file for a method, for any N and any graphs: the per-vehicle functions of
``model.kernels.vehicle_functions`` emitted as vectorizable loops over the followers
(structure of arrays, run-time N), the edge term of the neighbour sums, each RK4 stage's
combination fused with the rate at the stage state (``_stage_loops``), and
``swarm_driver.c`` with ``swarm_pool.c`` (hand-written, generic: it orders the loops,
sums over A in CSR form, solves the coupling H_σ dη̂/dt = g with H_σ's sparse LU factors
and shares the loops over tiles with helper threads). The graphs and N are run-time
data, so one compiled library serves every scenario of the method and nothing is
generated per N (set-up is O(N)).

The library exports ``auvswarm_run``, ``auvswarm_outputs``, ``auvswarm_work``,
``auvswarm_meta`` (a JSON description of the rows, read by codegen/swarm_binding.py:
the binding needs no CasADi function), ``auvswarm_pool_new`` and ``auvswarm_pool_free``.
"""
from __future__ import annotations

import functools
import json
import platform
from importlib import resources

import casadi as ca

from auvswarm.model import kernels, swarm
from auvswarm.model.spec import Method, Vehicle
from auvswarm.codegen import soa
from auvswarm.codegen.generate import Kernel

#: Flags of the swarm kernel, chosen on measurement (``auvswarm bench``): -O3 and the
#: CPU's instruction set vectorize the loops; no reassociation and no contraction, so a
#: vehicle's arithmetic is the interpreter's (the SIMD libm differs by a few ulp). On
#: x86-64 the vectors are as wide as the CPU has (AVX-512: 8 doubles, where gcc stops at
#: 256 bits by default), measured faster on an AVX-512 Xeon; a CPU without AVX-512
#: keeps its widest, and the cache key holds the CPU's instruction set.
CFLAGS = ("-O3", "-march=native", "-ffp-contract=off", *soa.SIMD_FLAGS,
          *(("-mprefer-vector-width=512",) if platform.machine() in ("x86_64", "AMD64")
            else ()))
LIBS = ("-lmvec", "-lm", "-pthread")
#: Version of the driver's interface (in the metadata; the binding checks it); 3: a
#: block's disturbance is its draws and each step's row of them.
ABI = 3
#: Threads a run's kernel may use (sim/loop/backends.py; the driver chooses, step by step,
#: serial or these, codegen/swarm_pool.c, and runs serial below 16 tiles a thread;
#: ``auvswarm bench --threads`` measures the gain, idle and with the other core busy):
#: the results are the same bit for bit either way.
THREADS = 2
#: Followers per tile: a loop's call, the unit the driver's threads share
#: (codegen/swarm_driver.c, codegen/swarm_pool.c).
TILE = 64
#: Followers per block of the driver's layout (a block's rows one after the other:
#: ``soa.vector_loop(..., blocked=True)``), and a loop runs a whole number of them
#: (AVX-512: 8 doubles a vector; on a narrower CPU two or four vectors). A loop body
#: reads a row's cache line for its 8 followers, then the next row's, in order: with the
#: rows of a tile of 64 apart instead (512 bytes), the 40 to 170 rows of an iteration
#: fell into 8 of the L1 cache's 64 sets, more lines than those hold.
LANES = 8


def _edge_rows(edge: ca.Function) -> list[int]:
    """The rows of a follower's state that the edge term reads (of x_i or x_j)."""
    xi, xj = (ca.SX.sym(k, edge.size1_in(0)) for k in ("x_i", "x_j"))
    term = edge(xi, xj, ca.SX.sym("a"))
    return [r for r in range(edge.size1_in(0))
            if ca.depends_on(term, xi[r]) or ca.depends_on(term, xj[r])]


def _rk4_rows(F: dict[str, ca.Function], e0: int, e1: int) -> tuple[list[int], list[int]]:
    """(the rows rk4 finishes after the last rate's coupling solve, the others): the rows
    of the new state that depend on the last rate's η̂ rows e0..e1 (which the driver's
    solve overwrites), and the rest, which the last rate's loop computes at once."""
    rk4 = F["rk4"]
    nx = rk4.size1_in(0)
    ins = [ca.SX.sym(rk4.name_in(i), rk4.size1_in(i)) for i in range(rk4.n_in())]
    k4 = ins[rk4.n_in() - 2]
    out = rk4(*ins)
    eta = [r for r in range(nx) if any(ca.depends_on(out[r], k4[c]) for c in range(e0, e1))]
    return eta, [r for r in range(nx) if r not in eta]


def _macros(F: dict[str, ca.Function], method: Method, veh: Vehicle) -> str:
    e0, e1 = swarm.eta_rows(method, veh)
    stages = sorted(k for k in F if k.startswith("stage"))
    meta = {"abi": ABI, "law": method.law.__name__, "nx": swarm.nxf(method, veh),
            "ndist": veh.n_dist, "states": swarm.state_names(method, veh),
            "outputs": [[F["outputs"].name_out(i), F["outputs"].size1_out(i)]
                        for i in range(F["outputs"].n_out())],
            "leader": [[F["leader"].name_out(i), F["leader"].size1_out(i)]
                       for i in range(F["leader"].n_out())]}
    out_rows = [rows for _, rows in meta["outputs"]]
    lead_rows = [rows for _, rows in meta["leader"]]
    c_str = json.dumps(json.dumps(meta, sort_keys=True))
    defs = {"AUVSWARM_NX": meta["nx"], "AUVSWARM_NDIST": meta["ndist"],
            "AUVSWARM_NSTAGE": len(stages) + 1, "AUVSWARM_NSUM": sum(kernels.SUM_ROWS),
            "AUVSWARM_NSUMIN": len(kernels.SUM_ROWS), "AUVSWARM_ETA0": e0,
            "AUVSWARM_ETA1": e1, "AUVSWARM_NOUT": sum(out_rows),
            "AUVSWARM_NOUTIN": len(out_rows), "AUVSWARM_NLEAD": sum(lead_rows),
            "AUVSWARM_NLEADIN": len(lead_rows), "AUVSWARM_META": c_str,
            "AUVSWARM_MAXIN": max([f.n_in() for f in F.values()]   # k_rate{j}: two in one
                                  + [F["rhs"].n_in() + f.n_in() - 1 for k, f in F.items()
                                     if k.startswith("stage")]),
            "AUVSWARM_MAXOUT": max([f.n_out() for f in F.values()]   # k_rhs_out: both
                                   + [F["rhs"].n_out() + F["outputs"].n_out()])}
    lines = [f"#define {k} {v}" for k, v in defs.items()]
    if "sample" in F:   # the driver's sample-and-hold after each step (swarm_driver.c)
        lines.append("#define AUVSWARM_SAMPLED 1")
    arrays = {"AUVSWARM_SUMROWS": kernels.SUM_ROWS, "AUVSWARM_OUTROWS": out_rows,
              "AUVSWARM_LEADROWS": lead_rows}
    lines += [f"static const casadi_int {k}[] = {{{', '.join(map(str, v))}}};"
              for k, v in arrays.items()]
    lines += [f"#define AUVSWARM_TILE {TILE}", f"#define AUVSWARM_LANES {LANES}",
              # v >= 0: unsigned, so / and % are a shift and a mask (signed: a fix-up each)
              "#define AUVSWARM_AT(rows, r, v) ((size_t)(v) / AUVSWARM_LANES * (rows) * "
              "AUVSWARM_LANES + (r) * AUVSWARM_LANES + (size_t)(v) % AUVSWARM_LANES)"]
    return "\n".join(lines) + "\n"


def _with_outputs(rhs: ca.Function, outputs: ca.Function) -> ca.Function:
    """``rhs`` and ``outputs`` (the same inputs) as one function: its outputs rhs's,
    then outputs'; each one's expression as it is (no operation changed)."""
    if rhs.name_in() != outputs.name_in():
        raise ValueError(f"{rhs.name()} and {outputs.name()}: not the same inputs")
    ins = [ca.SX.sym(rhs.name_in(i), rhs.sparsity_in(i)) for i in range(rhs.n_in())]
    return ca.Function("rhs_outputs", ins, [*rhs.call(ins), *outputs.call(ins)],
                       rhs.name_in(), [*rhs.name_out(), *outputs.name_out()])


def _stage_loops(F: dict[str, ca.Function], method: Method, veh: Vehicle) -> list[str]:
    """For RK4 stage j >= 1: ``k_rate{j}``, the rate at the stage state (the stage
    combination and ``rhs`` in one loop: no stage state is stored, so a stage is one pass
    over the followers' memory, not two; at N = 10,000 the work buffer is 10x the L2
    cache), and ``k_proj{j}``, the stage state's rows the edge term reads (for the
    neighbour sums); the tables ``AUVSWARM_RATE`` / ``AUVSWARM_PROJ`` (stage 0: ``k_rhs``
    on the state itself, no projection). The last stage's loop also runs ``rk4`` for the
    rows of the new state that need no solved rate (``_rk4_rows``), so the new state costs
    no pass of its own; ``k_rk4_eta`` finishes the η̂ rows after the coupling solve."""
    stages = sorted(k for k in F if k.startswith("stage"))
    rows = _edge_rows(F["edge"])
    eta, other = _rk4_rows(F, *swarm.eta_rows(method, veh))
    # every loop: whole vectors of LANES, the math library's calls grouped
    # (codegen/schedule.py: fewer values spilled around the calls)
    loops = [soa.vector_loop(F["rhs"], "k_rhs", kernels.SHARED_INPUTS, lanes=LANES,
                             group_calls=True, blocked=True),
             # a logged step's first rate with the log's outputs (swarm_driver.c)
             soa.vector_loop(_with_outputs(F["rhs"], F["outputs"]), "k_rhs_out",
                             kernels.SHARED_INPUTS, lanes=LANES, group_calls=True,
                             blocked=True)]
    for k in stages:
        j = k[len("stage"):]
        # the last stage also runs rk4's rows that need no solved rate (other)
        after = (F["rk4"], f"k{len(stages) + 1}", eta, other) if k == stages[-1] else None
        # the last stage writes the new state over the state (result 1, input x)
        loops.append(soa.fused_loop(F[k], F["rhs"], f"k_rate{j}",
                                    ("dt", *kernels.SHARED_INPUTS), after=after,
                                    lanes=LANES, group_calls=True, blocked=True,
                                    alias=(1, 0) if after else None))
        loops.append(soa.vector_loop(F[k], f"k_proj{j}", ("dt",), rows=rows, lanes=LANES,
                                     blocked=True))
    loops.append(soa.vector_loop(F["rk4"], "k_rk4_eta", ("dt",), rows=eta, lanes=LANES,
                                 blocked=True, alias=(0, 0)))
    loops.append("static const auvswarm_loop AUVSWARM_RATE[] = {k_rhs, "
                 + ", ".join(f"k_rate{k[len('stage'):]}" for k in stages) + "};\n"
                 "static const auvswarm_loop AUVSWARM_PROJ[] = {0, "
                 + ", ".join(f"k_proj{k[len('stage'):]}" for k in stages) + "};\n")
    return loops


def sources(name: str, F: dict[str, ca.Function], method: Method, veh: Vehicle
            ) -> dict[str, bytes]:
    """``{name}.c`` and ``{name}.h`` of the swarm kernel of ``method`` on ``veh``."""
    loops = [soa.vector_loop(F["outputs"], "k_outputs", kernels.SHARED_INPUTS, lanes=LANES,
                             group_calls=True, blocked=True),
             soa.scalar_function(F["leader"], "k_leader"),
             soa.scalar_function(F["times"], "k_times"),
             soa.edge_sum(F["edge"], "k_edge")]
    driver = "".join(resources.files(__package__).joinpath(f).read_text()
                     for f in ("swarm_pool.c", "swarm_driver.c"))
    if "sample" in F:
        loops.append(soa.vector_loop(F["sample"], "k_sample", ("t", "dt", "lp", "prm"),
                                     lanes=LANES, group_calls=True, blocked=True))
    typedef = ("typedef void (*auvswarm_loop)(casadi_int, const double* const*, const casadi_int*, "
               "double* const*,\n                              const casadi_int*, casadi_int);\n")
    body = driver.replace(typedef, "")
    text = (soa.PREAMBLE + typedef + _macros(F, method, veh) + "\n"
            + "\n".join(_stage_loops(F, method, veh) + loops) + "\n" + body)
    header = (f"/* {name}: see {name}.c and codegen/swarm_driver.c */\n"
              "#ifndef casadi_int\n#define casadi_int long long int\n#endif\n"
              + driver[driver.rindex("typedef struct", 0, driver.index("} auvswarm_swarm;")):
                       driver.index("} auvswarm_swarm;") + 17]
              + "\ncasadi_int auvswarm_work(casadi_int n);\nconst char* auvswarm_meta(void);\n"
              "void* auvswarm_pool_new(casadi_int helpers);\nvoid auvswarm_pool_free(void* pool);\n"
              "int auvswarm_outputs(const auvswarm_swarm* s, const double* X, double t, "
              "const double* dist, double* out, double* lead);\n"
              "int auvswarm_run(const auvswarm_swarm* s, double* X, const double* t, "
              "const double* dist, const casadi_int* row, casadi_int L, casadi_int m, double dt, "
              "double* X_log, double* out, double* lead);\n")
    return {f"{name}.c": text.encode(), f"{name}.h": header.encode()}


def swarm_kernel(method: Method, veh: Vehicle = swarm.PLANT) -> Kernel:
    """The swarm kernel of ``method`` on ``veh`` (folder ``swarm_<law>``, or
    ``swarm_<law>_<vehicle>`` for a plant other than the paper's), for every N and graph.
    A vehicle with sensors (``Vehicle.sample``) gets the sample-and-hold after each step
    (``AUVSWARM_SAMPLED`` in swarm_driver.c). The same library runs serial or shares its
    loops with helper threads (codegen/swarm_pool.c; the binding's ``threads``).
    """
    law = method.law.__name__
    F = kernels.vehicle_functions(method, veh)
    name = f"swarm_{law}" + ("" if veh is swarm.PLANT else f"_{veh.name}")
    return Kernel(name, tuple(F.values()), {"law": law, "layout": "soa"}, CFLAGS, LIBS,
                  functools.partial(sources, F=F, method=method, veh=veh))
