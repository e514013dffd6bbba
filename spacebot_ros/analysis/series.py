"""Bounded time series for figures: every stride-th sample, never more than ``cap`` of them.

A bag can be far longer than a figure needs. Keeping every sample would make memory grow with
the bag; keeping every stride-th with a stride fixed in advance needs the length, which a bag
being written does not know. So the stride starts from the expected count (when known) and
doubles whenever the buffer fills: the kept samples are then always those whose index is a
multiple of the current stride, and memory is O(cap) for any bag length.
"""

from __future__ import annotations

import numpy as np


class KeptSeries:
    """Samples ``(t, x)`` of an ``n_channels`` signal, decimated to at most ``cap`` points.

    ``cap=None`` keeps everything (arrays grow). ``take()`` tells, before any decoding, whether
    the next sample will be kept, so plot-only topics are decoded only when needed.
    """

    def __init__(self, n_channels: int, cap: int | None = 20_000, expected: int = 0) -> None:
        if cap is not None:
            cap = max(2, int(cap) + int(cap) % 2)  # even, so halving keeps stride multiples
        self.cap = cap
        self.n_channels = n_channels
        self.stride = 1
        if cap is not None and expected > cap:
            self.stride = -(-expected // cap)
        size = cap if cap is not None else max(expected, 1024)
        self._t = np.empty(size)
        self._x = np.empty((size, n_channels))
        self.n = 0  # samples stored
        self.seen = 0  # samples offered

    def take(self) -> bool:
        """Count one offered sample; True if it is to be stored (then call ``store``)."""
        keep = self.seen % self.stride == 0
        self.seen += 1
        return keep

    def store(self, t: float, x) -> None:
        """Store the sample that the last ``take()`` accepted."""
        if self.n == len(self._t):
            self._make_room()
            if (self.seen - 1) % self.stride:  # the stride doubled: this one is no longer kept
                return
        self._t[self.n] = t
        self._x[self.n] = x
        self.n += 1

    def add(self, t: float, x) -> None:
        """``take`` and, if kept, ``store``."""
        if self.take():
            self.store(t, x)

    def extend(self, t: np.ndarray, x: np.ndarray) -> None:
        """Offer ``len(t)`` samples at once (vectorized ``add``)."""
        k = len(t)
        if not k:
            return
        idx = self.seen + np.arange(k)
        self.seen += k
        x = np.asarray(x, float).reshape(k, self.n_channels)
        sel = idx % self.stride == 0
        idx, t, x = idx[sel], t[sel], x[sel]
        while len(idx):
            room = len(self._t) - self.n
            if room == 0:
                self._make_room()
                sel = idx % self.stride == 0
                idx, t, x = idx[sel], t[sel], x[sel]
                continue
            m = min(room, len(idx))
            self._t[self.n : self.n + m] = t[:m]
            self._x[self.n : self.n + m] = x[:m]
            self.n += m
            idx, t, x = idx[m:], t[m:], x[m:]

    def _make_room(self) -> None:
        if self.cap is None:
            self._t = np.resize(self._t, 2 * len(self._t))
            self._x = np.resize(self._x, (2 * len(self._x), self.n_channels))
            return
        keep = self.n - self.n // 2  # indices 0, 2, 4, ... of the stored samples
        self._t[:keep] = self._t[0 : self.n : 2]
        self._x[:keep] = self._x[0 : self.n : 2]
        self.n = keep
        self.stride *= 2

    @property
    def t(self) -> np.ndarray:
        return self._t[: self.n].copy()

    @property
    def x(self) -> np.ndarray:
        return self._x[: self.n].copy()

    @property
    def nbytes(self) -> int:
        """Memory held by the buffers (what "the arrays kept" costs)."""
        return self._t.nbytes + self._x.nbytes
