"""n-cycle averaged velocity, thesis eq. 6.11: v = (p(t) - p(t - nT)) / (nT)."""

from __future__ import annotations

import numpy as np


class AveragedVelocity:
    """Velocity from differencing a joint position n control cycles back (eq. 6.11).

    ``cycles`` gives n per joint (5 for joints 1-3 and 3 for joints 4-6 on the DD Arm II);
    ``period_s`` is the control period T. Averaging over n cycles delays the signal by about
    nT/2: 8.3 ms for n = 5 at 300 Hz.
    """

    def __init__(self, cycles: tuple[int, ...], period_s: float) -> None:
        self.cycles = np.asarray(cycles, dtype=np.int64)  # (6,)
        self.period_s = period_s
        self._depth = int(self.cycles.max()) + 1
        self._buf = np.zeros((self._depth, len(cycles)))  # ring of past positions
        cols = np.arange(len(cycles))
        # _past[k]: flat indices into the ring of the positions n cycles before slot k
        self._past = np.array(
            [((k - self.cycles) % self._depth) * len(cycles) + cols for k in range(self._depth)]
        )
        self._scale = 1.0 / (self.cycles * period_s)
        self._k = 0

    def reset(self, q: np.ndarray) -> None:
        """Fill the history with ``q``: the arm starts at rest."""
        self._buf[:] = q
        self._k = 0

    def update(self, q: np.ndarray) -> np.ndarray:
        """Push this cycle's position (6,) and return the averaged velocity (6,)."""
        k = self._k = (self._k + 1) % self._depth
        self._buf[k] = q
        v = q - self._buf.take(self._past[k])
        v *= self._scale
        return v
