"""Scenario files: loading, ``base`` merging and validation.

A scenario is a YAML mapping; ``sim/scenarios/paper.yaml`` defines the schema. A file may
name a ``base`` scenario (a built-in name or a path relative to the file): the file is
deep-merged over it (mappings merge recursively, lists and scalars replace). After merging
every key of the schema is required except those in ``DEFAULTS``; unknown keys are errors.

``followers`` is either Table II's explicit list or a generator mapping
``{formation: {shape, n, spacing, ...}, initial: {spread, seed, theta, psi}}``
(sim/formations.py; see ``sim/scenarios/swarm-100.yaml``), and a graph of
``topology.graphs`` either ``{leader, edges}`` or ``{generator: chain|ring|nearest, k,
leader}``. ``Scenario.settings`` lists every setting by dotted path and
``Scenario.with_settings`` replaces some (what ``auvswarm sweep --vary`` uses).
"""

from __future__ import annotations

import copy
import difflib
import inspect
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

from . import formations
from .topology import FieldError, SwitchingSchedule, Topology, TopologyError

#: Optional keys (dotted paths) and their defaults.
DEFAULTS: dict[str, Any] = {
    "description": "",
    "seed": 0,
    "positioning": "global",
    "time.log_dt": 0.01,
    "gains.observer.sign_eps": 0.0,
    # ocean current (model/vehicle.py): none in the paper
    "current": {},
    "current.V0": [0.0, 0.0, 0.0],
    "current.amplitude": [0.0, 0.0, 0.0],
    "current.omega": 0.0,
    # minimum-distance metrics (sim/metrics.py)
    "safety": {},
    "safety.distance": 0.5,
    # generated followers (sim/formations.py)
    "followers.initial": {},
    "followers.initial.spread": 1.0,
    "followers.initial.seed": 0,
    "followers.initial.theta": [0.0, 0.0],
    "followers.initial.psi": [0.0, 0.0],
    # communication model (sim/network.py): absent = the prescribed topology schedule
    # with perfect messages, as in the paper
    "comms": None,
    "comms.seed": None,
    "comms.predict": True,
    "decentralization": [],
}

#: Relative tolerance for "dt divides a span": spans are decimal numbers that are rarely
#: exact binary multiples of dt.
REL_TOL = 1e-9


class ScenarioError(FieldError):
    """An invalid scenario; ``field`` is the dotted path of the offending field, e.g.
    ``"gains.eso.kq[1]"`` (or a file path for file-level errors)."""


# --- Field checkers: each takes (dotted path, value) and returns the converted value. ---

Checker = Callable[[str, Any], Any]


def _invalid(path: str, allowed: str, value: Any) -> ScenarioError:
    hint = ""
    if isinstance(value, str):
        try:
            if math.isfinite(float(value)):
                # PyYAML reads 1e-3 (no dot, unsigned exponent) and quoted numbers as text.
                hint = " (read as text: write numbers unquoted, with a dot and a signed exponent, e.g. 1.0e-3)"
        except ValueError:
            pass
    return ScenarioError(path, f"must be {allowed}, got {value!r}{hint}")


def _number(test: Callable[[float], bool] = lambda x: True, allowed: str = "a real number") -> Checker:
    def check(path: str, value: Any) -> float:
        # bool is an int subclass in Python, but `true` is never meant as 1 in a scenario.
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if not (ok and math.isfinite(value) and test(value)):
            raise _invalid(path, allowed, value)
        return float(value)

    return check


REAL = _number()
POSITIVE = _number(lambda x: x > 0, "a positive number")
NONNEGATIVE = _number(lambda x: x >= 0, "a number >= 0")
OPEN_UNIT = _number(lambda x: 0 < x < 1, "a number in (0, 1)")


def _integer(minimum: int | None = None) -> Checker:
    allowed = "an integer" if minimum is None else f"an integer >= {minimum}"

    def check(path: str, value: Any) -> int:
        if not isinstance(value, int) or isinstance(value, bool) or (minimum is not None and value < minimum):
            raise _invalid(path, allowed, value)
        return value

    return check


def _text(path: str, value: Any) -> str:
    if not isinstance(value, str):
        raise _invalid(path, "a string", value)
    return value


def _flag(path: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise _invalid(path, "true or false", value)
    return value


def _choice(*options: str) -> Checker:
    def check(path: str, value: Any) -> str:
        if value not in options:
            raise _invalid(path, "one of " + ", ".join(options), value)
        return value

    return check


def _optional(item: Checker) -> Checker:
    """``None`` (the YAML ``null`` or an absent key with a None default) or ``item``."""
    def check(path: str, value: Any) -> Any:
        return None if value is None else item(path, value)

    return check


def _sequence(item: Checker, length: int | None = None, min_len: int = 0, what: str = "numbers") -> Checker:
    def check(path: str, value: Any) -> tuple:
        count = f"{length} " if length is not None else ""
        if not isinstance(value, list):
            raise _invalid(path, f"a list of {count}{what}", value)
        if (length is not None and len(value) != length) or len(value) < min_len:
            need = f"exactly {length}" if length is not None else f"at least {min_len}"
            raise ScenarioError(path, f"must be a list of {need} {what}, got {len(value)} items")
        return tuple(item(f"{path}[{k}]", v) for k, v in enumerate(value))

    return check


def _join(path: str, key: Any) -> str:
    return f"{path}.{key}" if path else str(key)


def _mapping(spec: dict[str, Checker]) -> Checker:
    def check(path: str, value: Any) -> dict:
        if not isinstance(value, dict):
            raise _invalid(path or "scenario", "a mapping", value)
        for key in value:
            if key not in spec:
                raise ScenarioError(_join(path, key), f"unknown key; allowed here: {', '.join(spec)}")
        out = {}
        for key, item in spec.items():
            field = _join(path, key)
            if key in value:
                out[key] = item(field, value[key])
            elif field in DEFAULTS:
                out[key] = item(field, DEFAULTS[field])
            else:
                raise ScenarioError(field, "required key is missing")
        return out

    return check


def _named(item: Checker) -> Checker:
    """A mapping from user-chosen names (e.g. graph names) to items."""

    def check(path: str, value: Any) -> dict:
        if not isinstance(value, dict) or not value:
            raise _invalid(path, "a non-empty mapping of names", value)
        for key in value:
            if not isinstance(key, str):
                raise _invalid(f"{path}.{key}", "named by a string", key)
        return {key: item(f"{path}.{key}", v) for key, v in value.items()}

    return check


def _vector(n: int, item: Checker = REAL) -> Checker:
    return _sequence(item, length=n)


# Parameters of each formation shape; every one but n is optional, with the generator's
# own default (formations.py is the single source of those).
_SHAPE_PARAMS: dict[str, dict[str, Checker]] = {
    "wedge": {"spacing": POSITIVE, "start": _optional(NONNEGATIVE),
              "half_angle": _number(lambda x: 0 < x < math.pi / 2, "an angle in (0, pi/2) rad"),
              "plane": _choice(*formations.PLANES)},
    "line_abreast": {"spacing": POSITIVE, "behind": _optional(NONNEGATIVE),
                     "plane": _choice(*formations.PLANES)},
    "grid": {"spacing": POSITIVE, "rows": _optional(_integer(minimum=1)),
             "behind": _optional(NONNEGATIVE), "plane": _choice(*formations.PLANES)},
    "sphere_shell": {"spacing": POSITIVE, "radius": _optional(POSITIVE),
                     "behind": _optional(NONNEGATIVE)},
}


def _formation(path: str, value: Any) -> dict:
    if not isinstance(value, dict):
        raise _invalid(path, "a mapping {shape: ..., n: ..., ...}", value)
    shape = _choice(*_SHAPE_PARAMS)(_join(path, "shape"), value.get("shape"))
    params = _SHAPE_PARAMS[shape]
    signature = inspect.signature(formations.SHAPES[shape]).parameters
    defaults = {k: p.default for k, p in signature.items() if k in params}
    return _mapping({"shape": _text, "n": _integer(minimum=1), **params})(path, {**defaults, **value})


_GENERATED_FOLLOWERS = _mapping({
    "formation": _formation,
    "initial": _mapping({"spread": NONNEGATIVE, "seed": _integer(minimum=0),
                         "theta": _vector(2), "psi": _vector(2)}),
})
_LISTED_FOLLOWERS = _sequence(
    _mapping({"initial": _vector(5), "offset": _vector(3)}), min_len=1, what="followers")


def _followers(path: str, value: Any) -> Any:
    """The explicit list of Table II, or a ``{formation, initial}`` generator mapping."""
    if isinstance(value, dict):
        return _GENERATED_FOLLOWERS(path, value)
    if not isinstance(value, list):
        raise _invalid(path, "a list of {initial, offset} or a mapping {formation, initial}", value)
    return _LISTED_FOLLOWERS(path, value)


_LEADER_LINKS = _sequence(_integer(), what="follower indices")
_LISTED_GRAPH = _mapping({
    "leader": _LEADER_LINKS,
    "edges": _sequence(_sequence(_integer(), length=2, what="follower indices"), what="edges"),
})
_GENERATED_GRAPH = _mapping({
    "generator": _choice(*formations.GRAPHS), "k": _integer(minimum=1), "leader": _LEADER_LINKS})


def _graph(path: str, value: Any) -> dict:
    """Explicit ``{leader, edges}`` or ``{generator, k, leader}`` (k: nearest only, default 2).

    A generated graph over a base scenario's explicit one of the same name inherits its
    ``edges`` in the merge: ``edges: null`` drops them.
    """
    if isinstance(value, dict) and "generator" in value:
        value = dict(value)
        if "edges" in value:
            if value.pop("edges") is not None:
                raise ScenarioError(_join(path, "edges"), "a generated graph takes no edges (over a "
                                    "base scenario's graph of the same name, write edges: null)")
        return _GENERATED_GRAPH(path, {"k": 2, **value})
    return _LISTED_GRAPH(path, value)


_AXIS = _mapping(dict.fromkeys(("offset", "rate", "cos", "sin"), REAL))

_SCHEMA = _mapping({
    "name": _text,
    "description": _text,
    "time": _mapping({
        "t_final": POSITIVE,
        "dt": POSITIVE,
        "steady_window": _vector(2, NONNEGATIVE),
        "log_dt": POSITIVE,
    }),
    "seed": _integer(minimum=0),
    "positioning": _choice("global", "relative"),
    "vehicle": _mapping(dict.fromkeys(
        ("m11", "m22", "m33", "m55", "m66", "d11", "d22", "d33", "d55", "d66", "Gh"), POSITIVE)),
    "limits": _mapping({
        "physical": _mapping(dict.fromkeys(("u", "v", "w", "q", "r", "tau"), POSITIVE)),
        "designed": _mapping(dict.fromkeys(("u", "q", "r", "tau"), POSITIVE)),
    }),
    "leader": _mapping({"omega": NONNEGATIVE, "x": _AXIS, "y": _AXIS, "z": _AXIS}),
    "followers": _followers,
    "safety": _mapping({"distance": POSITIVE}),
    "topology": _mapping({
        "graphs": _named(_graph),
        "schedule": _sequence(
            _mapping({"graph": _text, "duration": POSITIVE}), min_len=1, what="schedule entries"),
        "repeat": _flag,
        "dwell_min": POSITIVE,
    }),
    "disturbance": _mapping({"sigma": NONNEGATIVE, "bound": POSITIVE, "rate_hz": POSITIVE}),
    "current": _mapping({"V0": _vector(3), "amplitude": _vector(3), "omega": NONNEGATIVE}),
    "comms": _optional(_mapping({
        "range": POSITIVE, "leader_range": POSITIVE,
        "drop": _number(lambda x: 0 <= x < 1, "a number in [0, 1)"),
        "period": POSITIVE, "delay": NONNEGATIVE, "seed": _optional(_integer(0)),
        "predict": _flag})),
    "decentralization": _sequence(_mapping({
        "t": NONNEGATIVE, "positioning": _choice("global", "relative"),
        "leader": _choice("distributed", "star"),
        "followers": _optional(_sequence(_integer(1), what="follower indices"))}),
        what="modes"),
    "gains": _mapping({
        "observer": _mapping({"K_eta": _vector(6, POSITIVE), "beta_eta": POSITIVE, "sign_eps": NONNEGATIVE}),
        "eso": _mapping({**{key: _vector(3, POSITIVE) for key in ("kq", "kr", "Kp1", "Kp2", "Kp3")},
                         "D_max": POSITIVE}),
        "guidance": _mapping({"Delta_y": POSITIVE, "U_eps": POSITIVE, "gamma_max": OPEN_UNIT}),
        "kinematic": _mapping(dict.fromkeys(("b_x", "b_theta", "b_psi"), POSITIVE)),
        "command_filter": _mapping({
            "omega_n": POSITIVE,
            "zeta": POSITIVE,
            "rate": _mapping(dict.fromkeys(("u", "theta", "psi"), POSITIVE)),
            "magnitude": _mapping(dict.fromkeys(("u", "theta"), POSITIVE)),
        }),
        "dynamic": _mapping(dict.fromkeys(("c_u", "c_q", "c_r", "w1", "w2", "l1", "l2"), POSITIVE)),
        "method3": _mapping({"T_f": POSITIVE, "k": _vector(3, POSITIVE), "Gamma": POSITIVE,
                             "sigma": POSITIVE, "width": POSITIVE,
                             "scale": _vector(5, POSITIVE)}),
    }),
})


# --- Cross-field rules. ---

def _multiple(span: float, step: float) -> bool:
    """True if span is a positive integer multiple of step, to REL_TOL."""
    ratio = span / step
    return round(ratio) >= 1 and abs(ratio - round(ratio)) <= REL_TOL * ratio


def _check_time(d: dict) -> None:
    time = d["time"]
    t_final, dt = time["t_final"], time["dt"]
    start, end = time["steady_window"]
    if not start < end <= t_final:
        raise ScenarioError("time.steady_window", f"must be [start, end] with 0 <= start < end <= "
                            f"t_final = {t_final}, got [{start}, {end}]")
    if not _multiple(time["log_dt"], dt):
        raise ScenarioError(
            "time.log_dt", f"must be a positive multiple of time.dt = {dt}, got {time['log_dt']}")
    fixed_step = "(the integrator is fixed-step, so every draw and switch must fall on a step)"
    period = 1.0 / d["disturbance"]["rate_hz"]
    if not _multiple(period, dt):
        raise ScenarioError(
            "time.dt", f"must divide the disturbance period 1/rate_hz = {period:g} {fixed_step}, got {dt}")
    for k, entry in enumerate(d["topology"]["schedule"]):
        if not _multiple(entry["duration"], dt):
            raise ScenarioError("time.dt", f"must divide topology.schedule[{k}].duration = "
                                f"{entry['duration']:g} {fixed_step}, got {dt}")


def _check_limits(limits: dict) -> None:
    for key, value in limits["designed"].items():
        bound = limits["physical"][key]
        if not value < bound:
            raise ScenarioError(
                f"limits.designed.{key}", f"must be below limits.physical.{key} = {bound:g}, got {value:g}")


def _check_hurwitz(field: str, k: tuple[float, float, float]) -> None:
    # ESO error matrix [[-k1, 1, 0], [-k2, 0, 1], [-k3, 0, 0]] (App. D). Routh-Hurwitz for
    # the cubic needs all k > 0 (the schema's rule) and k1*k2 > k3.
    k1, k2, k3 = k
    if not k1 * k2 > k3:
        triple = ", ".join(f"{x:g}" for x in k)
        raise ScenarioError(field, f"({triple}) is not Hurwitz: s^3 + k1 s^2 + k2 s + k3 needs k1*k2 > k3")


def _check_gains(eso: dict) -> None:
    _check_hurwitz("gains.eso.kq", eso["kq"])
    _check_hurwitz("gains.eso.kr", eso["kr"])
    for j, k in enumerate(zip(eso["Kp1"], eso["Kp2"], eso["Kp3"])):
        _check_hurwitz(f"gains.eso.Kp1[{j}], Kp2[{j}], Kp3[{j}]", k)


def _check_pitch(followers: tuple[dict, ...]) -> None:
    for i, follower in enumerate(followers):
        theta = follower["initial"][3]
        if not abs(theta) < math.pi / 2:
            raise ScenarioError(f"followers[{i}].initial[3]", "pitch theta must be in (-pi/2, pi/2) "
                                f"(Eq. (1) divides by cos theta), got {theta:g}")


def _generated_followers(spec: dict, leader: dict) -> tuple[np.ndarray, np.ndarray]:
    """Initial states and offsets of a ``{formation, initial}`` mapping.

    Each follower starts at its desired position at t = 0 (leader position plus offset)
    plus uniform noise of +-spread per axis; theta and psi are uniform in their ranges.
    """
    form, init = dict(spec["formation"]), spec["initial"]
    shape, n = form.pop("shape"), form.pop("n")
    offsets = formations.generate(shape, n, **form)
    for key in ("theta", "psi"):
        lo, hi = init[key]
        if not lo <= hi:
            raise ScenarioError(f"followers.initial.{key}",
                                f"must be [low, high] with low <= high, got [{lo:g}, {hi:g}]")
    lo, hi = init["theta"]
    if not (-math.pi / 2 < lo and hi < math.pi / 2):
        raise ScenarioError("followers.initial.theta", "pitch range must lie inside (-pi/2, pi/2) "
                            f"(Eq. (1) divides by cos theta), got [{lo:g}, {hi:g}]")
    # Leader path c0 + c1 t + a cos(omega t) + b sin(omega t) (Sec. VI) at t = 0.
    p0 = np.array([leader[axis]["offset"] + leader[axis]["cos"] for axis in "xyz"])
    rng = np.random.default_rng(init["seed"])
    spread = init["spread"]
    # The draw order is part of the file format: positions, then theta, then psi.
    position = p0 + offsets + rng.uniform(-spread, spread, size=(n, 3))
    theta = rng.uniform(*init["theta"], size=n)
    psi = rng.uniform(*init["psi"], size=n)
    return np.column_stack([position, theta, psi]), offsets


def _schedule(topology: dict, offsets: np.ndarray) -> SwitchingSchedule:
    """Build the graphs and sigma(t); TopologyError fields are relative to ``topology``."""
    n = offsets.shape[0]
    try:
        graphs = []
        for name, graph in topology["graphs"].items():
            if "generator" in graph:
                try:
                    edges = formations.edges(graph["generator"], offsets, graph["k"])
                except ValueError as err:
                    raise TopologyError(f"{name}.k", str(err)) from None
            else:
                edges = graph["edges"]
            top = Topology.from_edges(name, n, graph["leader"], edges)
            top.check_assumption2()
            graphs.append(top)
    except TopologyError as err:
        raise ScenarioError(f"topology.graphs.{err.field}", err.problem) from None
    entries = [(e["graph"], e["duration"]) for e in topology["schedule"]]
    try:
        return SwitchingSchedule(tuple(graphs), tuple(entries), topology["repeat"], topology["dwell_min"])
    except TopologyError as err:
        raise ScenarioError(f"topology.{err.field}", err.problem) from None


# --- The scenario. ---

def _frozen(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario (compared by identity). Build with ``load_scenario``.

    ``vehicle``, ``limits``, ``leader``, ``disturbance`` and ``gains`` are the validated
    mappings of the file: numbers as floats, lists as tuples of floats. ``initial`` is
    (N, 5) [x, y, z, theta, psi], ``offsets`` (N, 3) the formation offsets d_i (inertial
    frame, Eq. (2)). ``source`` is the resolved file path and ``raw`` the merged mapping
    (without ``base``, defaults not filled in).
    """

    name: str
    description: str
    t_final: float
    dt: float
    log_dt: float
    steady_window: tuple[float, float]
    seed: int
    positioning: str
    vehicle: dict[str, float]
    limits: dict
    leader: dict
    initial: np.ndarray
    offsets: np.ndarray
    schedule: SwitchingSchedule
    disturbance: dict
    current: dict
    comms: dict | None
    decentralization: tuple
    gains: dict
    source: str
    raw: dict
    safety_distance: float = 0.5

    def settings(self) -> dict[str, Any]:
        """Every setting by dotted path, defaults filled in: e.g. ``"gains.kinematic.b_x"``,
        ``"gains.eso.kq"`` and ``"gains.eso.kq[0]"``, ``"followers[2].initial[3]"``."""
        return dict(_leaves("", _SCHEMA("", self.raw)))

    def with_settings(self, settings: Mapping[str, Any]) -> Scenario:
        """A copy with settings replaced by dotted path (see ``settings``), validated again.

        Raises
        ------
        ScenarioError
            Naming the path if it is not a setting of this scenario (with the nearest
            valid paths), or if a new value is invalid.
        """
        known = self.settings()
        raw = copy.deepcopy(self.raw)
        for path, value in settings.items():
            check_setting_path(path, known)
            _assign(raw, _tokens(path), value, known)
        return _build(raw, self.source)

    @property
    def n_followers(self) -> int:
        """Number of followers N."""
        return self.initial.shape[0]

    def with_overrides(
        self, t_final: float | None = None, dt: float | None = None, seed: int | None = None
    ) -> Scenario:
        """A copy with some settings replaced, validated again (``raw`` shows the change).

        If a new ``t_final`` cuts the steady window, the window becomes
        [start, t_final]; if it starts at or after t_final, [0.7 t_final, t_final].
        A window that still fits is kept.

        Raises
        ------
        ScenarioError
            If the result is invalid, e.g. a dt that does not divide the disturbance period.
        """
        raw = copy.deepcopy(self.raw)
        time = raw["time"]
        if t_final is not None:
            time["t_final"] = t_final
            start, end = self.steady_window
            if isinstance(t_final, (int, float)) and t_final < end:
                time["steady_window"] = [start, t_final] if start < t_final else [0.7 * t_final, t_final]
        if dt is not None:
            time["dt"] = dt
        if seed is not None:
            raw["seed"] = seed
        return _build(raw, self.source)


def _build(raw: dict, source: str) -> Scenario:
    d = _SCHEMA("", raw)
    _check_time(d)
    _check_limits(d["limits"])
    _check_gains(d["gains"]["eso"])
    if isinstance(d["followers"], dict):
        initial, offsets = _generated_followers(d["followers"], d["leader"])
    else:
        _check_pitch(d["followers"])
        initial = np.array([f["initial"] for f in d["followers"]])
        offsets = np.array([f["offset"] for f in d["followers"]])
    n = offsets.shape[0]
    time = d["time"]
    return Scenario(
        name=d["name"],
        description=d["description"],
        t_final=time["t_final"],
        dt=time["dt"],
        log_dt=time["log_dt"],
        steady_window=time["steady_window"],
        seed=d["seed"],
        positioning=d["positioning"],
        vehicle=d["vehicle"],
        limits=d["limits"],
        leader=d["leader"],
        initial=_frozen(initial),
        offsets=_frozen(offsets),
        schedule=_schedule(d["topology"], offsets),
        disturbance=d["disturbance"],
        current=d["current"],
        comms=_comms(d, n),
        decentralization=tuple(d["decentralization"]),
        gains=d["gains"],
        source=source,
        raw=copy.deepcopy(raw),
        safety_distance=d["safety"]["distance"],
    )


def build_scenario(raw: Mapping[str, Any], source: str = "<memory>") -> Scenario:
    """Validate a merged scenario mapping (no ``base``), e.g. another scenario's ``raw``.

    Raises
    ------
    ScenarioError
        As ``load_scenario``.
    """
    if "base" in raw:
        raise ScenarioError("base", "build_scenario takes a merged mapping; use load_scenario for files")
    return _build(copy.deepcopy(dict(raw)), source)


# --- Settings by dotted path. ---

_TOKEN = re.compile(r"\[(\d+)\]|([^.\[\]]+)")


def _tokens(path: str) -> list[str | int]:
    """``"a.b[2].c"`` -> ``["a", "b", 2, "c"]``."""
    return [int(index) if index else key for index, key in _TOKEN.findall(path)]


def _leaves(prefix: str, value: Any) -> list[tuple[str, Any]]:
    """(path, value) of every leaf; a list of scalars is a leaf and so is each item."""
    if isinstance(value, dict):
        return [leaf for key, item in value.items() for leaf in _leaves(_join(prefix, key), item)]
    if isinstance(value, (list, tuple)):
        items = [leaf for k, item in enumerate(value) for leaf in _leaves(f"{prefix}[{k}]", item)]
        scalars = all(not isinstance(item, (dict, list, tuple)) for item in value)
        return ([(prefix, _plain(value))] if scalars else []) + items
    return [(prefix, value)]


def _plain(value: Any) -> Any:
    """Validated values back to YAML's types: tuples as lists."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def check_setting_path(path: str, known: Mapping[str, Any]) -> None:
    """Raise ScenarioError naming ``path`` and the nearest of ``known`` if it is not one.

    Parameters
    ----------
    path : str
        A dotted path, e.g. ``"gains.kinematic.b_x"``.
    known : mapping
        The valid paths, e.g. ``Scenario.settings()``.
    """
    if path in known:
        return
    near = difflib.get_close_matches(path, list(known), n=5, cutoff=0.6)
    if not near:
        # Nothing spelled alike: offer the settings under the longest valid prefix.
        parts = path.split(".")
        for cut in range(len(parts) - 1, 0, -1):
            stem = ".".join(parts[:cut]) + "."
            near = [key for key in known if key.startswith(stem) and "[" not in key[len(stem):]]
            if near:
                break
    top = sorted({key.split(".")[0].split("[")[0] for key in known})
    hint = f"nearby: {', '.join(near[:8])}" if near else f"top-level keys: {', '.join(top)}"
    raise ScenarioError(path, f"not a setting of this scenario; {hint}")


def _assign(raw: dict, tokens: list[str | int], value: Any, known: Mapping[str, Any]) -> None:
    """Set raw[tokens] = value, filling a missing parent from its default in ``known``."""
    node: Any = raw
    path = ""
    for token in tokens[:-1]:
        path = f"{path}[{token}]" if isinstance(token, int) else _join(path, token)
        if isinstance(node, dict) and token not in node:
            # A section left to its defaults (e.g. ``safety``): write it out in full.
            node[token] = _plain(known[path]) if path in known else {}
        node = node[token]
    node[tokens[-1]] = copy.deepcopy(value)


def _comms(d: dict, n: int) -> dict | None:
    """Check the message timing against the step and the modes against N."""
    c, dt = d["comms"], d["time"]["dt"]
    for k, m in enumerate(d["decentralization"]):
        for j, i in enumerate(m["followers"] or ()):
            if i > n:
                raise ScenarioError(f"decentralization[{k}].followers[{j}]",
                                    f"follower index {i} out of range 1..{n}")
    if c is None:
        if d["decentralization"]:
            raise ScenarioError("decentralization", "needs a comms section (messages)")
        return None
    for key in ("period", "delay"):
        if c[key] > 0 and not _multiple(c[key], dt):
            raise ScenarioError(f"comms.{key}", f"must be a multiple of time.dt = {dt} "
                                f"(the integrator is fixed-step), got {c[key]}")
    return {**c, "seed": d["seed"] + 1 if c["seed"] is None else c["seed"]}


# --- Files. ---

def _builtin_dir() -> Path:
    return Path(str(resources.files(__package__).joinpath("scenarios")))


def list_scenarios() -> list[str]:
    """Names of the built-in scenarios (``sim/scenarios/*.yaml``), sorted."""
    return sorted(path.stem for path in _builtin_dir().glob("*.yaml"))


def _locate(ref: str, relative_to: Path) -> Path | None:
    """A built-in name first, then a path (relative paths against ``relative_to``)."""
    if ref in list_scenarios():
        return _builtin_dir() / f"{ref}.yaml"
    path = relative_to / ref
    return path if path.is_file() else None


def _read(path: Path) -> dict:
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err)
        raise ScenarioError(str(path), f"YAML syntax error{where}: {problem}") from None
    if not isinstance(data, dict):
        raise ScenarioError(str(path), f"must contain a YAML mapping, got {type(data).__name__}")
    return data


def _merge(base: dict, over: dict) -> dict:
    """Deep merge: mappings merge recursively, everything else in ``over`` replaces."""
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _resolve(path: Path, chain: tuple[Path, ...]) -> dict:
    """The file's mapping merged over its base chain; ``chain`` holds the files above it."""
    data = _read(path)
    if "base" not in data:
        return data
    ref = data.pop("base")
    if not isinstance(ref, str):
        raise _invalid("base", "a built-in scenario name or a path relative to the file", ref)
    base = _locate(ref, path.parent)
    if base is None:
        raise ScenarioError(
            "base", f"{ref!r} (in {path}) is neither a built-in scenario ({', '.join(list_scenarios())}) "
            f"nor a file next to it")
    seen = chain + (path.resolve(),)
    if base.resolve() in seen:
        cycle = " -> ".join(str(p) for p in seen + (base.resolve(),))
        raise ScenarioError("base", f"cycle of base scenarios: {cycle}")
    return _merge(_resolve(base, seen), data)


def load_scenario(name_or_path: str) -> Scenario:
    """Load and validate a scenario.

    Parameters
    ----------
    name_or_path : str
        A built-in scenario name (see ``list_scenarios``) or a path to a YAML file.

    Raises
    ------
    ScenarioError
        If the file is missing or malformed, or any field is invalid; the message starts
        with the field's dotted path (or the file path) and says what is allowed.
    """
    path = _locate(name_or_path, Path.cwd())
    if path is None:
        raise ScenarioError(
            name_or_path, f"no such scenario file; built-in scenarios are: {', '.join(list_scenarios())}")
    return _build(_resolve(path, ()), str(path.resolve()))
