"""A run's followers over the groups of a threaded deployed kernel.

A kernel built for ``threads`` > 1 (codegen/deployed_kernels.py) steps k groups of the
same size side by side, one a thread (codegen/sil_driver.c, ``deployed_swarm.grouped_name``). A
run of n followers takes groups of ⌈n / threads⌉, as many as it fills (k ≤ threads,
none of them padding only); the last group's places past the n-th follower are padding, filled with the last follower's inputs
(finite numbers, so that no padding can look like a divergence) and never read back.
``Groups`` writes the run's arrays in the groups' layout and reads the outputs back in
the run's: with one group, the kernel's own layout, unchanged.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class Groups:
    """n followers as k groups of ``size``."""

    n: int
    k: int
    size: int

    @classmethod
    def of(cls, n: int, threads: int) -> Groups:
        """The groups of n followers on ``threads`` threads: of ⌈n / threads⌉ each, as
        many as hold the n (none of padding only)."""
        size = -(-n // max(1, min(threads, n)))
        return cls(n, -(-n // size), size)

    @property
    def padded(self) -> int:
        """The kernel's followers: k · size, n and the padding."""
        return self.k * self.size

    @cached_property
    def spans(self) -> tuple[tuple[int, int, int], ...]:
        """(g, lo, hi) of each group g: the run's followers lo..hi − 1 it holds (the
        last group's places past them are padding); asked at every block, found once."""
        return tuple((g, g * self.size, min((g + 1) * self.size, self.n))
                     for g in range(self.k))

    def pad(self, a: np.ndarray, out: np.ndarray) -> None:
        """Write ``a`` (rows, n) into ``out`` (rows, ``padded``), the padding a copy of
        the last follower's column."""
        out[:, :self.n] = a
        out[:, self.n:] = a[:, -1:]

    def dist(self, d: np.ndarray, out: np.ndarray) -> None:
        """Write the draws of L ticks, ``d`` (L, m, n, rows: tick j's plant step s of
        follower i), into ``out``'s first k·L·size·m columns (``out``: a block's of L
        or more ticks): group g's block of its L ticks after the groups before it,
        tick-major within it (column ((g·L + j)·size + i)·m + s), in one copy."""
        L, m, _, rows = d.shape
        # out.T is C-ordered (columns, rows): this reshape is a view of out's buffer
        o = out.T[:self.k * L * self.size * m].reshape(self.k, L, self.size, m, rows)
        by_follower = d.transpose(0, 2, 1, 3)                  # (L, n, m, rows), a view
        for g, lo, hi in self.spans:
            o[g, :, :hi - lo] = by_follower[:, lo:hi]
            o[g, :, hi - lo:] = by_follower[:, -1:]            # the padding, if any

    def picked(self, v: np.ndarray, L: int, at: slice, out: np.ndarray | None = None
               ) -> np.ndarray:
        """The ticks ``at`` (a slice of range(L)) of an output of L ticks, (rows, k·L·size
        or more columns, those past the L ticks' unread; column (g·L + j)·size + i tick j
        of group g's follower i), as (ticks, n, rows), the padding left out: the buffer's
        own order, each tick's columns one contiguous run, so the copy moves whole runs
        rather than transposing; into ``out`` where given, else in one copy or, with one
        group, a view of ``v`` (no copy: valid while ``v`` holds these ticks)."""
        rows = v.shape[0]
        # v.T is C-ordered (columns, rows): a view of the buffer by group, tick, follower
        w = v.T[:self.k * L * self.size].reshape(self.k, L, self.size, rows)[:, at]
        if out is None and self.k == 1:
            return w[0, :, :self.n]
        out = np.empty((w.shape[1], self.n, rows)) if out is None else out
        for g, lo, hi in self.spans:
            out[:, lo:hi] = w[g, :, :hi - lo]
        return out

    def last(self, v: np.ndarray, L: int) -> np.ndarray:
        """The last of L ticks of an output (rows, k·L·size or more; ``picked``'s
        layout) as (rows, n), C-ordered, in one copy."""
        out = np.empty((v.shape[0], self.n))
        for g, lo, hi in self.spans:
            col = (g * L + L - 1) * self.size
            out[:, lo:hi] = v[:, col:col + hi - lo]
        return out

    def followers(self, v: np.ndarray) -> np.ndarray:
        """An output of one column a follower (rows, ``padded``) as (rows, n), copied."""
        return v[:, :self.n].copy()
