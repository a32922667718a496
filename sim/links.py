"""Link models of the communication model: who hears whom in one message period.

A link model is a small description (``LinkModel``) registered in ``LINK_MODELS``; the
scenario's ``comms.model`` names one. A new one is one function of the signature below
and one entry here. It draws, for one broadcast, the follower links A (symmetric 0/1,
zero diagonal) and the leader links b from the true positions, the comms parameters and
the run's seeded generator (drawn in a fixed order, so runs are reproducible).
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np


@dataclass(frozen=True)
class LinkModel:
    """One link model: its scenario name, a line for reports, and its draw.

    ``links(params, P, p0, rng) -> (A, b)``: ``params`` the comms parameters (range,
    leader_range, drop, ...), ``P`` (3, N) the followers' positions, ``p0`` (3,) the
    leader's, ``rng`` the run's generator; A (N, N) and b (N,) as floats 0/1.
    """

    name: str
    description: str
    links: Callable[[Any, np.ndarray, np.ndarray, np.random.Generator],
                    tuple[np.ndarray, np.ndarray]]


def range_links(params: Any, P: np.ndarray, p0: np.ndarray,
                rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Links within ``range`` (``leader_range`` to the leader), each lost with
    probability ``drop``, independently per undirected link and period."""
    n = P.shape[1]
    dist = np.linalg.norm(P[:, :, None] - P[:, None, :], axis=0)
    keep = rng.random((n, n)) >= params.drop
    keep = np.triu(keep, 1)
    keep = keep | keep.T
    A = ((dist <= params.range) & keep).astype(float)
    np.fill_diagonal(A, 0.0)
    leader_up = rng.random(n) >= params.drop
    b = (np.linalg.norm(P - p0[:, None], axis=0) <= params.leader_range) & leader_up
    return A, b.astype(float)


RANGE = LinkModel("range", "range-limited links, each lost with a fixed probability",
                  range_links)

#: The registered link models, by scenario name (``comms.model``).
LINK_MODELS: Mapping[str, LinkModel] = MappingProxyType({m.name: m for m in (RANGE,)})
#: The model of a ``comms`` section that names none.
DEFAULT_LINK_MODEL = RANGE.name
