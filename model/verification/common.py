"""The shared bottom layer of the verification: the :class:`Check` record, the sampled
residual, the chain-rule time derivative, the parameter vector by name and number format.

A check is recorded as a :class:`Check`; residuals are evaluated on seeded random
samples because CasADi's ``simplify`` cannot prove trigonometric identities.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field

import casadi as ca
import numpy as np

from auvswarm.model import params

KINDS = ("derivation", "hurwitz", "condition", "lyapunov", "structure")
STATUSES = ("pass", "fail", "differs_from_print")

#: Worst absolute residual below which an identity is taken as exact (double precision
#: round-off of expressions of size ~1e2).
TOL = 1e-9

#: Number of random samples of every sampled identity.
N_SAMPLES = 256


@dataclass(frozen=True)
class Check:
    """One verification record (the JSON report's row).

    ``value`` is the number behind the status (worst residual, margin, eigenvalue, ...)
    and ``numbers`` any further named numbers; both are also written into ``detail``.
    """

    id: str
    equation: str
    kind: str
    status: str
    detail: str
    value: float | None = None
    numbers: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind: unknown {self.kind!r}")
        if self.status not in STATUSES:
            raise ValueError(f"status: unknown {self.status!r}")

    def as_json(self) -> dict:
        """The report row: id, equation, kind, status, detail (+ value, numbers)."""
        return _jsonable(asdict(self))


def _jsonable(v: object) -> object:
    """Plain JSON values: arrays to lists, complex to [re, im], non-finite to strings."""
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, np.ndarray):
        return [_jsonable(x) for x in v.ravel().tolist()]
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        v = v.item()
    if isinstance(v, complex):
        return [_jsonable(v.real), _jsonable(v.imag)]
    if isinstance(v, float) and not np.isfinite(v):
        return str(v)
    return v


def worst_residual(expr: ca.SX, syms: Sequence[ca.SX], ranges: Mapping[int, tuple[float, float]]
                   | Sequence[tuple[float, float]], n: int = N_SAMPLES, seed: int = 0) -> float:
    """max |expr| over ``n`` seeded uniform samples of the symbols.

    Parameters
    ----------
    expr : SX expression (any shape) that should vanish identically.
    syms : the free symbols (each a column vector).
    ranges : one (low, high) per symbol, applied to every entry of it.
    """
    f = ca.Function("res", [ca.vec(s) for s in syms], [ca.vec(expr)])
    rng = np.random.default_rng(seed)
    args = []
    for s, (lo, hi) in zip(syms, ranges):
        # A range is a scalar pair or a pair of per-entry arrays.
        lo = np.broadcast_to(np.asarray(lo, dtype=float), (s.numel(),))[:, None]
        hi = np.broadcast_to(np.asarray(hi, dtype=float), (s.numel(),))[:, None]
        args.append(rng.uniform(lo, hi, size=(s.numel(), n)))
    out = np.array(f.map(n)(*args))
    if not np.all(np.isfinite(out)):
        return float("inf")
    return float(np.max(np.abs(out))) if out.size else 0.0


def time_derivative(expr: ca.SX, states: Sequence[ca.SX], rates: Sequence[ca.SX]) -> ca.SX:
    """d/dt expr along ṡ = rates for each (state, rate) pair (chain rule)."""
    out = ca.SX.zeros(expr.shape[0] * expr.shape[1], 1)
    for s, r in zip(states, rates):
        out += ca.jtimes(ca.vec(expr), s, r)
    return ca.reshape(out, expr.shape[0], expr.shape[1])


def numeric(prm: np.ndarray) -> dict[str, np.ndarray]:
    """The numeric parameter vector by name (model/params.py ``LAYOUT``), each an array."""
    out, k = {}, 0
    for name, n in params.LAYOUT:
        out[name] = np.asarray(prm[k:k + n], dtype=float)
        k += n
    return out


def symbolic_parameters(prm: np.ndarray) -> dict[str, ca.SX]:
    """The numeric parameter vector as constant SX by name (``params.unpack``)."""
    return params.unpack(ca.SX(ca.DM(prm)))


def derivation_status(res: float, printed: float | None = None) -> str:
    """``fail`` unless the derivation holds (residual < TOL); ``differs_from_print``
    when it holds but the printed form's residual exceeds 1e-6."""
    if res >= TOL:
        return "fail"
    if printed is not None and printed > 1e-6:
        return "differs_from_print"
    return "pass"


def derivation_check(id_: str, eq: str, res: float, what: str, printed: float | None = None,
                     printed_form: str = "") -> Check:
    """The ``derivation`` record of a residual (and of the printed form's, if given)."""
    status = derivation_status(res, printed)
    detail = f"{what}: worst residual {fmt(res)} over the samples"
    nums = {"residual": res}
    if printed is not None:
        nums["printed_residual"] = printed
        detail += f"; printed form {printed_form}: worst residual {fmt(printed)}"
    return Check(id_, eq, "derivation", status, detail + ".", res, nums)


def fmt(x: float) -> str:
    """Compact number for a detail sentence."""
    return f"{x:.3g}"
