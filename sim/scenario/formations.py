"""Formation generators and generated communication graphs for N followers.

Every generator returns the formation offsets d_i of Eq. (2) as an (N, 3) array in the
inertial frame, follower i at row i - 1. The leader travels mostly along +x (Sec. VI), so
"behind the leader" means towards -x. Graph generators return undirected edges as
1-based index pairs, ready for ``Topology.from_edges``.
"""
from __future__ import annotations

import math
from types import MappingProxyType
from typing import Callable

import numpy as np

#: Values of every generator's ``plane`` parameter.
PLANES = ("vertical", "horizontal")

#: Half-angle of the paper's wedge (Table II): d = r [-sqrt(3), 0, +-1], i.e. 30 degrees.
WEDGE_HALF_ANGLE = math.pi / 6


def wedge(n: int, spacing: float = 1.0, start: float | None = None,
          half_angle: float = WEDGE_HALF_ANGLE, plane: str = "vertical") -> np.ndarray:
    """A V (wedge) opening backwards from the leader, two followers per row.

    Row k = 1, 2, ... holds followers 2k - 1 (on the + side) and 2k (on the - side) at
    lateral distance r_k = start + (k - 1) spacing and r_k / tan(half_angle) behind the
    leader. With spacing 1, start 1.5 and the default 30 degrees this is Table II:
    d = [-1.5 sqrt(3), 0, +-1.5], [-2.5 sqrt(3), 0, +-2.5], [-3.5 sqrt(3), 0, +-3.5].

    Parameters
    ----------
    n : int
        Number of followers (an odd n leaves the last row with its + side only).
    spacing : float
        Lateral step between consecutive rows (m).
    start : float, optional
        Lateral distance of the first row (m); default 1.5 spacing.
    half_angle : float
        Angle between each arm and the -x axis (rad), in (0, pi/2).
    plane : {"vertical", "horizontal"}
        Plane of the V: x-z ("vertical", as Table II) or x-y ("horizontal").

    Returns
    -------
    ndarray, shape (n, 3)
    """
    _check_count(n)
    if not 0 < half_angle < math.pi / 2:
        raise ValueError(f"half_angle must be in (0, pi/2), got {half_angle}")
    start = 1.5 * spacing if start is None else start
    i = np.arange(n)
    r = start + (i // 2) * spacing
    side = np.where(i % 2 == 0, 1.0, -1.0)
    out = np.zeros((n, 3))
    # r * sqrt(3) in Table II is r / tan(30 deg); keep that form so the default is exact.
    out[:, 0] = -r * math.sqrt(3.0) if half_angle == WEDGE_HALF_ANGLE else -r / math.tan(half_angle)
    out[:, _lateral_axis(plane)] = side * r
    return out


def line_abreast(n: int, spacing: float = 1.0, behind: float | None = None,
                 plane: str = "horizontal") -> np.ndarray:
    """A line across the direction of travel, centred behind the leader.

    Parameters
    ----------
    n : int
        Number of followers, placed in order from the - end to the + end.
    spacing : float
        Distance between neighbours (m).
    behind : float, optional
        Distance of the line behind the leader (m); default one spacing.
    plane : {"horizontal", "vertical"}
        Direction of the line: along y ("horizontal") or along z ("vertical").

    Returns
    -------
    ndarray, shape (n, 3)
    """
    _check_count(n)
    out = np.zeros((n, 3))
    out[:, 0] = -(spacing if behind is None else behind)
    out[:, _lateral_axis(plane)] = (np.arange(n) - (n - 1) / 2) * spacing
    return out


def grid(n: int, spacing: float = 1.0, rows: int | None = None, behind: float | None = None,
         plane: str = "vertical") -> np.ndarray:
    """A rectangular grid behind the leader, filled row by row.

    Parameters
    ----------
    n : int
        Number of followers; the last row may be partly filled.
    spacing : float
        Distance between grid neighbours (m).
    rows : int, optional
        Number of rows; default ceil(sqrt(n)). There are ceil(n / rows) columns.
    behind : float, optional
        Distance from the leader to the nearest row (m); default one spacing.
    plane : {"vertical", "horizontal"}
        "vertical": the grid lies in the y-z plane at x = -behind, rows stacked in z.
        "horizontal": it lies in the x-y plane, rows receding in -x from x = -behind.

    Returns
    -------
    ndarray, shape (n, 3)
    """
    _check_count(n)
    rows = math.ceil(math.sqrt(n)) if rows is None else rows
    if rows < 1:
        raise ValueError(f"rows must be >= 1, got {rows}")
    cols = math.ceil(n / rows)
    behind = spacing if behind is None else behind
    i = np.arange(n)
    row, col = i // cols, i % cols
    across = (col - (cols - 1) / 2) * spacing
    out = np.zeros((n, 3))
    out[:, 1] = across
    if _check_option("plane", plane, PLANES) == "vertical":
        out[:, 0] = -behind
        out[:, 2] = (row - (rows - 1) / 2) * spacing
    else:
        out[:, 0] = -behind - row * spacing
    return out


def sphere_shell(n: int, spacing: float = 1.0, radius: float | None = None,
                 behind: float | None = None) -> np.ndarray:
    """Fibonacci points on a spherical shell centred behind the leader.

    Parameters
    ----------
    n : int
        Number of followers.
    spacing : float
        Target distance between neighbours (m); sets the radius when it is not given,
        from the area of a hexagonal cell, (sqrt(3)/2) spacing^2 per follower.
    radius : float, optional
        Shell radius (m).
    behind : float, optional
        Gap between the leader and the shell (m); default one spacing. The centre is at
        [-(radius + behind), 0, 0], so the leader stays outside the shell.

    Returns
    -------
    ndarray, shape (n, 3)
    """
    _check_count(n)
    if radius is None:
        radius = spacing * math.sqrt(n * math.sqrt(3.0) / 2.0 / (4.0 * math.pi))
    behind = spacing if behind is None else behind
    i = np.arange(n)
    # Golden-angle spiral: equal-area bands in z, longitudes advancing by the golden angle.
    z = 1.0 - 2.0 * (i + 0.5) / n
    rho = np.sqrt(1.0 - z**2)
    phi = i * math.pi * (3.0 - math.sqrt(5.0))
    unit = np.stack([z, rho * np.cos(phi), rho * np.sin(phi)], axis=1)
    return unit * radius + np.array([-(radius + behind), 0.0, 0.0])


#: Formation shapes by name.
SHAPES: MappingProxyType[str, Callable[..., np.ndarray]] = MappingProxyType({
    "wedge": wedge, "line_abreast": line_abreast, "grid": grid, "sphere_shell": sphere_shell})


def generate(shape: str, n: int, **params) -> np.ndarray:
    """Offsets of the named formation (see ``SHAPES``); ``params`` go to its generator."""
    return SHAPES[_check_option("shape", shape, tuple(SHAPES))](n, **params)


# --- Graphs. ---

def chain_edges(n: int) -> list[tuple[int, int]]:
    """Edges of the path F1 - F2 - ... - FN."""
    return [(i, i + 1) for i in range(1, n)]


def ring_edges(n: int) -> list[tuple[int, int]]:
    """The chain closed by FN - F1 (for n >= 3; a ring of two is the chain)."""
    return chain_edges(n) + ([(n, 1)] if n >= 3 else [])


def nearest_edges(offsets: np.ndarray, k: int) -> list[tuple[int, int]]:
    """Each follower linked to its k nearest in the formation, made undirected.

    Parameters
    ----------
    offsets : ndarray, shape (N, 3)
        The desired formation.
    k : int
        Neighbours per follower, 1 <= k < N. Ties go to the lower index.

    Returns
    -------
    list of (int, int)
        Sorted 1-based pairs (i, j), i < j, each once.
    """
    d = np.asarray(offsets, dtype=float)
    n = d.shape[0]
    if not 1 <= k < n:
        raise ValueError(f"k must be in 1..N-1 = {n - 1}, got {k}")
    # A k-d tree, not the dense (N, N) distance matrix (8.9 GiB at N = 20000): the k-th
    # neighbour's distance bounds a ball whose members are ranked by (distance, index),
    # so ties go to the lower index.
    # imported here: scipy.spatial would slow every command's start, and only the
    # generated 'nearest' graphs need it
    from scipy.spatial import cKDTree

    tree = cKDTree(d)
    reach = tree.query(d, k=k + 1)[0][:, -1]
    balls = tree.query_ball_point(d, r=reach * (1.0 + 1e-9) + 1e-300)
    pairs = set()
    for i in range(n):
        cand = np.array([j for j in balls[i] if j != i], dtype=int)
        dist = np.linalg.norm(d[cand] - d[i], axis=-1)
        for j in cand[np.lexsort((cand, dist))[:k]]:
            pairs.add((min(i, int(j)), max(i, int(j))))
    return [(int(i) + 1, int(j) + 1) for i, j in sorted(pairs)]


#: Graph generators.
GRAPHS = ("chain", "ring", "nearest")


def edges(generator: str, offsets: np.ndarray, k: int = 2) -> list[tuple[int, int]]:
    """Edges of a generated graph: ``"chain"``, ``"ring"`` or ``"nearest"`` (uses k)."""
    n = np.asarray(offsets).shape[0]
    option = _check_option("generator", generator, GRAPHS)
    if option == "nearest":
        return nearest_edges(offsets, k)
    return chain_edges(n) if option == "chain" else ring_edges(n)


def _check_count(n: int) -> None:
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")


def _check_option(what: str, value: str, options: tuple[str, ...]) -> str:
    if value not in options:
        raise ValueError(f"{what} must be one of {', '.join(options)}, got {value!r}")
    return value


def _lateral_axis(plane: str) -> int:
    """The across-track axis: z in a vertical plane, y in a horizontal one."""
    return {"vertical": 2, "horizontal": 1}[_check_option("plane", plane, PLANES)]
