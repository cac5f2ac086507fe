"""n-cycle averaged velocity, thesis eq. 6.11: v = (p(t) - p(t - nT)) / (nT)."""

from __future__ import annotations

import numpy as np


class AveragedVelocity:
    """Velocity from differencing a joint position n control cycles back (eq. 6.11).

    ``cycles`` gives n per joint (5 for joints 1-3 and 3 for joints 4-6 on the DD Arm II);
    ``period_s`` is the control period T. Averaging over n cycles delays the signal by about
    nT/2: 8.3 ms for n = 5 at 300 Hz.

    The history is a ring of ``depth`` = max n + 1 past readings: the reading of cycle k goes
    to slot k mod depth, and ``past_slot[s, j]`` is the slot of joint j's reading n_j cycles
    before the one in slot s. The loop's compiled tick (:func:`ddarm.sensing.tick.read_joints`)
    uses the same ring; :meth:`update` is its plain numpy definition.
    """

    def __init__(self, cycles: tuple[int, ...], period_s: float) -> None:
        self.cycles = np.asarray(cycles, dtype=np.int64)  # (6,)
        self.period_s = period_s
        self.depth = int(self.cycles.max()) + 1
        self.ring = np.zeros((self.depth, len(cycles)))  # (depth, 6) past readings
        self.past_slot = (np.arange(self.depth)[:, None] - self.cycles[None, :]) % self.depth
        self.inv_span_s = 1.0 / (self.cycles * period_s)  # (6,) 1 / (n T) [1/s]
        self._cols = np.arange(len(cycles))
        self._k = 0

    def reset(self, q: np.ndarray) -> None:
        """Fill the history with ``q``: the arm starts at rest. The next reading is cycle 0."""
        self.ring[:] = q
        self._k = 0

    def update(self, q: np.ndarray) -> np.ndarray:
        """Push this cycle's position (6,) and return the averaged velocity (6,)."""
        s = self._k % self.depth
        self._k += 1
        self.ring[s] = q
        return (q - self.ring[self.past_slot[s], self._cols]) * self.inv_span_s
