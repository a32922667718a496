"""Kernels of the swarm as deployed (model/deployed_swarm.py, model/onboard.py).

* ``program_kernel(method)``: one follower's onboard program, the deployable artefact
  (``generated/follower_program_<law>``, committed; independent of N).
* ``plant_kernel(vehicle, m)``: one vehicle over a tick and the leader's message, for
  the standalone swarm of c_example/ (committed).
* ``receive_kernel()``: a receiver's check of one message and its record of the sender
  (model/receive.py), per link and over a batch of links (``generated/receive_check``,
  committed; what sim/comms/faults.py's ``Guard`` runs).
* ``deployed_kernel(n, m, lengths, method, vehicle)``: the blocks of L control ticks for each
  L of ``lengths`` (the stretches between the scenario's network events; a block runs
  any fewer ticks, those of its times before the first NaN), the single tick and the
  followers' messages, built on demand into the cache: one follower's tick
  as a vectorized loop over the followers (codegen/deployed_soa.py); with ``threads`` >
  1 over that many groups of n followers, one group a thread, the same numbers bit for
  bit. ``deployed_functions`` are the symbolic functions it computes (the interpreter's
  and the tests' reference).

A run finds its deployed kernel without building it: ``deployed_library`` keys it by
its structure (n, m, the block lengths, the method, the vehicle, its flags, its
threads) and the
content of the model (``recipe.recipe_key``: every file of model/ and codegen/, the
compiler, CasADi, the machine), so that a changed model gives another key and a stale
library is never reached; ``deployed_names`` names its functions and the library
describes their inputs and outputs itself (``binding.Signature``). The receivers' checks
are found the same way (``receive_library``, ``receive_names``).

The committed kernels are CasADi's standard code generation of the model's functions;
``casadi_kernel`` is the one place that turns functions into such a ``generate.Kernel``.
"""
from __future__ import annotations

import hashlib

import casadi as ca

from pathlib import Path

from auvswarm.model import deployed_swarm, onboard, protocol, receive, swarm
from auvswarm.model.spec import Method, Vehicle
from auvswarm.codegen import build, deployed_soa, recipe
from auvswarm.codegen.generate import Kernel

#: Largest number of ticks in one block call (10 s at 100 Hz).
MAX_BLOCK_TICKS = 1000


def casadi_kernel(name: str, functions: tuple[ca.Function, ...], params: dict) -> Kernel:
    """The kernel folder ``name`` holding ``functions``, as CasADi's code generator
    writes them."""
    return Kernel(name, functions, params)


def program_kernel(method: Method = protocol.M1, predict: bool = True) -> Kernel:
    """The onboard program of one follower under ``method`` (model/onboard.py)."""
    law = method.law.__name__
    if method.centralized:
        return casadi_kernel(f"follower_program_{law}", (onboard.central_program(method),),
                    {"law": law})
    return casadi_kernel(f"follower_program_{law}", (onboard.program(method, predict),),
                {"law": law, "predict": predict})


def plant_kernel(veh: Vehicle = swarm.PLANT, m: int = 2) -> Kernel:
    """``plant_step_<vehicle>_m{m}``: one vehicle over one control tick and the leader's
    message (model/deployed_swarm.py, model/onboard.py): with the onboard programs, the parts of
    the standalone swarm (c_example/swarm.c)."""
    return casadi_kernel(f"plant_step_{deployed_swarm.c_name(veh)}_m{m}",
                (deployed_swarm.plant_step_function(veh, m), onboard.leader_message()),
                {"vehicle": veh.name, "m": m})


def receive_kernel() -> Kernel:
    """``receive_check``: ``receive_check`` and ``receive_check_leader`` (one message, what
    a vehicle's receive handler calls: c_example/receive.c) and their ``_batch`` maps
    over ``receive.BATCH`` links (what the simulator's receivers call, sim/comms/faults.py)."""
    f, f0 = receive.receive_check(), receive.receive_check_leader()
    return casadi_kernel("receive_check", (f, f0, receive.batch(f), receive.batch(f0)),
                         {"batch": receive.BATCH})


def receive_names() -> tuple[str, str]:
    """The names of ``receive_kernel``'s batch checks (a follower's message, the
    leader's), in that order: what the simulator's receivers bind."""
    return "receive_check_batch", "receive_check_leader_batch"


def receive_library(cc: str) -> Path:
    """``receive_kernel``'s library: found by its recipe (``recipe.content_key``)
    without building the checks' symbolic graphs when the cache has it, else built and
    recorded."""
    key = recipe.content_key(("receive", str(receive.BATCH)), cc)
    found = recipe.library(key)
    if found is not None:
        return found
    built = build.build(receive_kernel(), cc=cc)
    recipe.record(key, built.library)
    return built.library


def block_lengths(spans: list[int]) -> tuple[int, ...]:
    """Ticks per block call, largest first: the longest span between two network events
    (capped at ``MAX_BLOCK_TICKS``) and the single tick. A block runs the ticks of its
    times before the first NaN (codegen/sil_driver.c), so that any span up to the
    longest is one call: the spans of a run with propagation delays, each pair's
    arrival on its own tick, are not those of the nominal round."""
    return tuple(sorted({min(max(max(spans, default=1), 1), MAX_BLOCK_TICKS), 1},
                        reverse=True))


def deployed_functions(n: int, m: int, lengths: tuple[int, ...], method: Method,
                       veh: Vehicle, predict: bool, shield: bool = False, nav: bool = False
                       ) -> tuple[ca.Function, ...]:
    """What ``deployed_kernel`` computes, as symbolic functions: the blocks for each L of
    ``lengths``, the single tick and the message function, sharing one tick Function;
    ``nav``: the programs with the navigation filter (model/deployed_swarm.py)."""
    tick = deployed_swarm.tick_function(n, m, method, veh, predict, shield, nav)
    blocks = tuple(deployed_swarm.block_function(tick, n, m, L, method, veh)
                   for L in lengths if L > 1)
    return (*blocks, tick) + (() if method.centralized    # no messages
                              else (deployed_swarm.message_function(n, method, veh, predict,
                                                                    nav),))


def deployed_kernel(n: int, m: int, lengths: tuple[int, ...], method: Method = protocol.M1,
                    veh: Vehicle = swarm.PLANT, predict: bool = True, shield: bool = False,
                    nav: bool = False, threads: int = 1) -> Kernel:
    """``sil_<law>_n{n}_m{m}_b<hash>``: the deployed swarm's kernel for N = n (with
    ``threads`` > 1, n a group: ``threads`` groups of n, one a thread), m RK4 steps of
    the plant per tick, blocks of ``lengths`` ticks (hash of the lengths, the vehicle,
    ``predict``, ``shield``, the safety filter, ``nav``, the navigation filter, and
    ``threads`` > 1), emitted by codegen/deployed_soa.py."""
    law = method.law.__name__
    key = (f"{lengths}:{veh.name}:{predict}" + (":shield" if shield else "")
           + (":nav" if nav else "") + (f":threads{threads}" if threads > 1 else ""))
    tag = hashlib.sha256(key.encode()).hexdigest()[:8]
    params = {"law": law, "vehicle": veh.name, "N": n, "m": m, "L": list(lengths),
              "predict": predict, "shield": shield, **({"nav": True} if nav else {}),
              **({"threads": threads} if threads > 1 else {})}
    return deployed_soa.kernel(f"sil_{law}_n{n}_m{m}_b{tag}", n, m, lengths, params, method,
                               veh, predict, shield, nav, threads)


def deployed_names(n: int, m: int, lengths: tuple[int, ...], method: Method,
                   threads: int = 1) -> tuple[str, ...]:
    """The names of the functions of the deployed kernel, in the order of
    ``deployed_functions``."""
    tick = deployed_swarm.tick_name(n, m, method)
    blocks = tuple(f"{tick}_l{L}" for L in lengths if L > 1)
    names = (*blocks, tick) + (() if method.centralized
                               else (deployed_swarm.message_name(n, method),))
    if threads == 1:
        return names
    return tuple(deployed_swarm.grouped_name(name, threads) for name in names)


def deployed_key(n: int, m: int, lengths: tuple[int, ...], method: Method, veh: Vehicle,
                 predict: bool, shield: bool, cc: str, nav: bool = False, threads: int = 1
                 ) -> str | None:
    """The sha256 (hex) of the deployed kernel's structure and the model's content
    (``recipe.recipe_key``), or None for a method or vehicle of the caller's own (no
    hash of model/ covers its code: it is built, and found by its sources)."""
    model = recipe.recipe_key(method, veh, cc)
    if model is None:
        return None
    structure = (f"deployed:{n}:{m}:{tuple(lengths)}:{predict}:{shield}:{model}"
                 + (":nav" if nav else "") + (f":threads{threads}" if threads > 1 else ""))
    return hashlib.sha256(structure.encode()).hexdigest()


def deployed_library(n: int, m: int, lengths: tuple[int, ...], method: Method,
                     veh: Vehicle, predict: bool, shield: bool, cc: str, nav: bool = False,
                     threads: int = 1) -> Path:
    """The deployed kernel's library: found by ``deployed_key`` without building the
    symbolic blocks when the cache has it, else built and recorded."""
    key = deployed_key(n, m, lengths, method, veh, predict, shield, cc, nav, threads)
    found = recipe.library(key) if key else None
    if found is not None:
        return found
    built = build.build(deployed_kernel(n, m, lengths, method, veh, predict, shield, nav,
                                        threads), cc=cc)
    if key:
        recipe.record(key, built.library)
    return built.library
