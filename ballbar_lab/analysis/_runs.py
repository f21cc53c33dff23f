"""Where a bool mask holds: the ``j`` with ``mask[j:j + hold]`` all true, kept as intervals.

A mask of 10**7 samples that is true almost everywhere holds at ~10**7 positions but has only a
few runs: :func:`true_runs` finds the runs' bounds a cache-sized chunk at a time, and
:class:`Holds` answers the first / last such ``j`` by bisection over them; :func:`first_false`
and :func:`last_false` read a range a chunk at a time and stop at the first false entry found.

>>> import numpy as np
>>> starts, ends = true_runs(np.array([1, 1, 0, 1, 1, 1, 1, 0], dtype=bool))
>>> starts.tolist(), ends.tolist()
([0, 3], [2, 7])
>>> holds = Holds(starts, ends, hold=3)           # j = 3, 4
>>> holds.first(1), holds.last(stop=7), holds.last(stop=6), holds.first(5)
(3, 4, 3, None)
>>> Holds(*false_runs(starts, ends, 8), hold=1).first(0)
2
"""

from __future__ import annotations

import numpy as np

_CHUNK = 1 << 16   # entries compared at a time (the temporaries stay in cache)


def true_runs(mask: np.ndarray):
    """Bounds of the true runs of ``mask``: ``starts[k] <= j < ends[k]``, ascending, non-empty."""
    n = mask.size
    changes = []   # i with mask[i] != mask[i - 1]: alternately a run's start and its end
    for lo in range(1, n, _CHUNK):
        hi = min(lo + _CHUNK, n)
        changes.append(np.flatnonzero(mask[lo:hi] != mask[lo - 1:hi - 1]) + lo)
    head = [0] if n and mask[0] else []
    tail = [n] if n and mask[-1] else []
    edges = np.concatenate([np.array(head, dtype=np.int64), *changes,
                            np.array(tail, dtype=np.int64)])
    return edges[0::2], edges[1::2]


def false_runs(starts: np.ndarray, ends: np.ndarray, size: int):
    """Bounds of the false runs of a mask of ``size`` entries with true runs ``starts, ends``."""
    gap_starts = np.concatenate([np.zeros(1, dtype=np.int64), ends])
    gap_ends = np.concatenate([starts, np.full(1, size, dtype=np.int64)])
    keep = gap_ends > gap_starts
    return gap_starts[keep], gap_ends[keep]


class Holds:
    """The ``j`` where ``hold`` consecutive entries of a mask are all true: ``starts[k] <= j <=
    lasts[k]`` over the runs (``starts``, ``ends``) at least ``hold`` long."""

    def __init__(self, starts: np.ndarray, ends: np.ndarray, hold: int):
        long = ends - starts >= hold
        self.starts, self.lasts, self.hold = starts[long], ends[long] - hold, int(hold)

    def first(self, p: int) -> int | None:
        """The first ``j >= p``, or None."""
        k = int(np.searchsorted(self.lasts, p))   # the first run still holding at p
        return None if k == self.starts.size else max(int(self.starts[k]), int(p))

    def last(self, stop: int) -> int | None:
        """The last ``j`` with ``j + hold <= stop`` (the mask cut at ``stop``), or None."""
        q = int(stop) - self.hold
        k = int(np.searchsorted(self.lasts, q, side="right"))   # runs holding only up to q
        if k < self.starts.size and self.starts[k] <= q:         # the next run, cut at q
            return q
        return int(self.lasts[k - 1]) if k else None


def first_false(mask: np.ndarray, lo: int, hi: int) -> int | None:
    """The first ``i`` in lo..hi-1 with ``mask[i]`` false, or None (read a chunk at a time)."""
    for a in range(lo, hi, _CHUNK):
        part = mask[a:min(a + _CHUNK, hi)]
        if not part.all():
            return a + int(np.argmin(part))
    return None


def last_false(mask: np.ndarray, lo: int, hi: int) -> int | None:
    """The last ``i`` in lo..hi-1 with ``mask[i]`` false, or None (read a chunk at a time)."""
    for b in range(hi, lo, -_CHUNK):
        part = mask[max(b - _CHUNK, lo):b]
        if not part.all():
            return b - 1 - int(np.argmin(part[::-1]))
    return None
