"""The deployed swarm's kernel as vectorized loops over the followers.

The same functions as CasADi's code generation of model/deployed_swarm.py writes (the
blocks of L ticks, the tick, the message function; over k groups for k threads), with
the same names, arguments and results (CasADi's calling convention and metadata:
``<f>_n_in``, ``<f>_name_in``, ``<f>_sparsity_in``, ``<f>_work``, ...), so that
codegen/binding.py binds either alike. Inside, one follower's tick
(``deployed_swarm.follower_tick_function``, expanded) is one loop over the followers in
a structure-of-arrays layout (``soa.vector_loop``: gcc vectorizes it across followers
and calls libmvec for the transcendental functions; its statements ordered by their
math calls, ``group_calls``, so that fewer values are live across a call), driven tick
by tick by the generic ``sil_driver.c``; the leader's logged outputs are
``soa.scalar_function``'s.

The arithmetic of a follower is its expanded tick's, operation for operation (no
reassociation, no contraction: ``swarm_kernel.CFLAGS``); the vector math library
differs from the scalar one by a few ulp, so a run agrees with CasADi's code and the
interpreter to round-off, not bit for bit. A run's results do not depend on the number
of groups (each follower's arithmetic is the same in any lane).
"""
from __future__ import annotations

from importlib import resources

import casadi as ca

from auvswarm.model import deployed_swarm, leader, protocol, swarm
from auvswarm.model.spec import Method, Vehicle
from auvswarm.codegen import soa, swarm_kernel
from auvswarm.codegen.generate import Kernel

#: What a kernel is compiled and linked with: the prescribed swarm kernel's flags and
#: libraries, and four of gcc's passes off. Sinking and partial redundancy elimination
#: move values into the branches of the selections they feed, and the dominator passes
#: thread a condition that several selections test into jumps: control flow that the
#: vectorizer cannot convert back, so that the loop of a truth plant with sensors (a
#: few hundred selections on the sample instants) would stay scalar.
CFLAGS = (*swarm_kernel.CFLAGS, "-fno-tree-sink", "-fno-tree-pre", "-fno-tree-dominator-opts",
          "-fno-thread-jumps")
LIBS = swarm_kernel.LIBS
#: What a kernel of several groups adds (one group a thread).
OPENMP = ("-fopenmp",)
#: Followers a loop runs in whole vectors of (the lanes past a group's last follower
#: are copies of it).
LANES = swarm_kernel.LANES


def _grouped(fname: str, k: int) -> str:
    return deployed_swarm.grouped_name(fname, k) if k > 1 else fname


def _padded(n: int) -> int:
    return -(-n // LANES) * LANES


def _leader_log() -> ca.Function:
    """``leader_log(t, lp) -> (p0, s0)``: the leader's logged outputs at t."""
    t, lp = ca.SX.sym("t"), ca.SX.sym("lp", leader.NLP)
    p0, _, s0, _ = leader.leader_function()(t, lp)
    return ca.Function("leader_log", [t, lp], [p0, s0], ["t", "lp"], ["p0", "s0"])


def _columns(f: ca.Function) -> ca.Function:
    """``f`` expanded, each matrix input taken as its column-major column (the layout of
    CasADi's buffers: a follower's ``dist`` is its m steps' rows one after the other)."""
    ins = [ca.SX.sym(f.name_in(i), f.numel_in(i)) for i in range(f.n_in())]
    outs = f.expand().call([ca.reshape(x, f.size_in(i)) for i, x in enumerate(ins)])
    return ca.Function(f.name(), ins, outs, f.name_in(), f.name_out())


def _shared(f: ca.Function) -> tuple[str, ...]:
    return tuple(k for k in f.name_in() if k not in deployed_swarm.PER_FOLLOWER)


def _sparsity(rows: int, cols: int) -> str:
    return f"{{{rows}, {cols}, 1}}"   # CasADi's compact form of a dense pattern


def _entry(fname: str, call: str, ins: list[tuple[str, tuple[int, int]]],
           outs: list[tuple[str, tuple[int, int]]], work: int) -> str:
    """CasADi's entry point and metadata of ``fname`` (dense inputs and outputs),
    evaluated by the C expression ``call`` (of ``arg``, ``res``, ``w``)."""
    lines = [f"int {fname}(const double** arg, double** res, casadi_int* iw, double* w, "
             f"int mem) {{ (void)iw; (void)mem; return {call}; }}",
             f"casadi_int {fname}_n_in(void) {{ return {len(ins)}; }}",
             f"casadi_int {fname}_n_out(void) {{ return {len(outs)}; }}",
             f"int {fname}_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, "
             f"casadi_int* sz_w) {{ *sz_arg = {len(ins)}; *sz_res = {len(outs)}; "
             f"*sz_iw = 0; *sz_w = {max(work, 1)}; return 0; }}"]
    for side, items in (("in", ins), ("out", outs)):
        names = ", ".join(f'"{k}"' for k, _ in items)
        lines += [f"static const char* {fname}_names_{side}[] = {{{names}}};",
                  f"const char* {fname}_name_{side}(casadi_int i) {{ return i >= 0 && i < "
                  f"{len(items)} ? {fname}_names_{side}[i] : 0; }}"]
        pats = [f"static const casadi_int {fname}_sp_{side}{i}[3] = {_sparsity(*shape)};"
                for i, (_, shape) in enumerate(items)]
        table = ", ".join(f"{fname}_sp_{side}{i}" for i in range(len(items)))
        lines += pats + [f"static const casadi_int* {fname}_sps_{side}[] = {{{table}}};",
                         f"const casadi_int* {fname}_sparsity_{side}(casadi_int i) {{ return "
                         f"i >= 0 && i < {len(items)} ? {fname}_sps_{side}[i] : 0; }}"]
    return "\n".join(lines) + "\n"


def _macros(tick: ca.Function, msg: ca.Function | None, n: int, k: int) -> tuple[str, int]:
    """(the driver's definitions, a group's work in doubles)."""
    names, s = list(tick.name_in()), _padded(n)
    logs = [tick.size1_out(i) for i in range(1, tick.n_out())]
    nlog, nf = sum(logs), deployed_swarm.FAULT_INPUT in names
    out = ("X_ticks", *swarm.LOG_OUTPUTS)
    size = {key: tick.numel_in(i) for i, key in enumerate(names)}   # one follower's
    # sil_group's slices: two states, receive buffer, offsets, draws, logs (and faults)
    group = (2 * size["X"] + size["rx"] + size["D_off"] + size["dist"] + nlog) * s
    defs = {"SIL_N": n, "SIL_K": k, "SIL_S": s, "SIL_NIN": len(names),
            "SIL_NX": size["X"], "SIL_NRX": size["rx"], "SIL_NDM": size["dist"],
            "SIL_NLOG": nlog,
            "SIL_NLOGIN": len(logs), "SIL_OUT_P0": out.index("p0"), "SIL_OUT_S0": out.index("s0"),
            **{f"SIL_IN_{key.upper().replace('_', '')}": names.index(key)
               for key in ("X", "rx", "t", "lp", "dist", "D_off")}}
    if nf:
        defs["SIL_IN_FAULT"] = names.index(deployed_swarm.FAULT_INPUT)
        defs["SIL_NFAULT"] = size[deployed_swarm.FAULT_INPUT]
        group += defs["SIL_NFAULT"] * s
    else:
        defs["SIL_NFAULT"] = 0
    defs["SIL_GROUP_WORK"] = group
    if msg is not None:
        mnames = list(msg.name_in())
        defs.update({"SIL_MESSAGE": 1, "SIL_S_ALL": _padded(k * n), "SIL_MNIN": len(mnames),
                     "SIL_NMSG": msg.size1_out(0),
                     **{f"SIL_MIN_{key.upper().replace('_', '')}": mnames.index(key)
                        for key in ("X", "rx", "D_off")}})
    lines = [f"#define {key} {value}" for key, value in defs.items()]
    lines += [f"static const int SIL_LOGROWS[] = {{{', '.join(map(str, logs))}}};",
              "static const int SIL_LOGOUT[] = {"
              + ", ".join(str(out.index(name)) for name in deployed_swarm.FOLLOWER_LOGS) + "};"]
    return "\n".join(lines) + "\n", group


def sources(name: str, n: int, m: int, lengths: tuple[int, ...], method: Method,
            veh: Vehicle, predict: bool, shield: bool, nav: bool, threads: int
            ) -> dict[str, bytes]:
    """``{name}.c`` and ``{name}.h``: the functions of
    ``deployed_kernels.deployed_names(n, m, lengths, method, threads)``."""
    tick = deployed_swarm.follower_tick_function(m, method, veh, predict, shield, nav)
    msg = (None if method.centralized
           else deployed_swarm.follower_message_function(method, veh, predict, nav))
    k, N = threads, threads * n
    macros, group = _macros(tick, msg, n, k)
    parts = [soa.PREAMBLE, macros,
             soa.vector_loop(_columns(tick), "k_follower", _shared(tick), lanes=LANES,
                             group_calls=True),
             soa.scalar_function(_leader_log(), "k_leader")]
    if msg is not None:
        parts.append(soa.vector_loop(_columns(msg), "k_message", _shared(msg), lanes=LANES,
                                     group_calls=True))
    parts.append(resources.files(__package__).joinpath("sil_driver.c").read_text())
    names = list(tick.name_in())
    for L in sorted({*lengths, 1}, reverse=True):
        shapes = deployed_swarm.shapes(N, m, L, method, veh, nav)
        ins = [(key, shapes[key]) for key in names]
        outs = [("X_ticks", (tick.size1_out(0), N * L))] + [
            (key, (3, L)) if key in swarm.LEADER_OUTPUTS
            else (key, (tick.size1_out(1 + deployed_swarm.FOLLOWER_LOGS.index(key)), N * L))
            for key in swarm.LOG_OUTPUTS]
        tname = deployed_swarm.tick_name(n, m, method)
        fname = _grouped(tname if L == 1 else f"{tname}_l{L}", k)
        if L == 1:
            outs[0] = ("X_next", outs[0][1])
        parts.append(_entry(fname, f"sil_block(arg, res, w, {L})", ins, outs, k * group))
    if msg is not None:
        shapes = deployed_swarm.shapes(N, 1, 1, method, veh, nav)
        mnames = list(msg.name_in())
        s_all = _padded(N)
        # sil_message's slices: the state, receive buffer and offsets, then the messages
        work = (sum(msg.size1_in(mnames.index(key)) for key in ("X", "rx", "D_off"))
                + msg.size1_out(0)) * s_all
        parts.append(_entry(_grouped(deployed_swarm.message_name(n, method), k),
                            "sil_message(arg, res, w)", [(key, shapes[key]) for key in mnames],
                            [("msg", (msg.size1_out(0), N))], work))
    text = "\n".join(parts)
    header = (f"/* {name}: see {name}.c and codegen/sil_driver.c (CasADi's calling "
              "convention) */\n")
    return {f"{name}.c": text.encode(), f"{name}.h": header.encode()}


def kernel(name: str, n: int, m: int, lengths: tuple[int, ...], params: dict,
           method: Method = protocol.M1, veh: Vehicle = swarm.PLANT, predict: bool = True,
           shield: bool = False, nav: bool = False, threads: int = 1) -> Kernel:
    """The deployed kernel ``name`` as vectorized loops (``sources``)."""
    functions = (deployed_swarm.follower_tick_function(m, method, veh, predict, shield, nav),)
    return Kernel(name, functions, params, CFLAGS + (OPENMP if threads > 1 else ()), LIBS,
                  emit=lambda stem: sources(stem, n, m, lengths, method, veh, predict,
                                            shield, nav, threads))
