"""n-cycle averaged velocity, thesis eq. 6.11: v = (p(t) - p(t - nT)) / (nT)."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def difference(
    q_in: np.ndarray,
    ring: np.ndarray,
    past: np.ndarray,
    inv_span_s: np.ndarray,
    qd_out: np.ndarray,
    k: int,
) -> None:
    """The averaged velocity's kernel (eq. 6.11): reading ``q_in[k]`` goes to slot k mod depth
    of the ``ring`` (depth, joints) and qd = (q − ring[past[slot]]) / (n T) into ``qd_out[k]``,
    with ``past[slot, j]`` the slot of joint j's reading n_j ticks ago and ``inv_span_s`` =
    1/(n T)."""
    slot = k % ring.shape[0]
    for j in range(q_in.shape[1]):
        q = q_in[k, j]
        ring[slot, j] = q
        qd_out[k, j] = (q - ring[past[slot, j], j]) * inv_span_s[j]


class AveragedVelocity:
    """Velocity from differencing a joint position n control cycles back (eq. 6.11).

    ``cycles`` gives n per joint (5 for joints 1-3 and 3 for joints 4-6 on the DD Arm II);
    ``period_s`` is the control period T. Averaging over n cycles delays the signal by about
    nT/2: 8.3 ms for n = 5 at 300 Hz.

    The history is a ring of ``depth`` = max n + 1 past readings: the reading of cycle k goes
    to slot k mod depth, and ``past_slot[s, j]`` is the slot of joint j's reading n_j cycles
    before the one in slot s. After :meth:`bind`, ``tick(k)`` runs the compiled kernel
    :func:`difference` on the bound views (a partial of it); :meth:`update` is its plain numpy
    definition.
    """

    def __init__(self, cycles: tuple[int, ...], period_s: float) -> None:
        self.cycles = np.asarray(cycles, dtype=np.int64)  # (joints,)
        self.period_s = period_s
        self.depth = int(self.cycles.max()) + 1
        self.ring = np.zeros((self.depth, len(cycles)))  # (depth, joints) past readings
        self.past_slot = (np.arange(self.depth)[:, None] - self.cycles[None, :]) % self.depth
        self.inv_span_s = 1.0 / (self.cycles * period_s)  # (joints,) 1 / (n T) [1/s]
        self._cols = np.arange(len(cycles))
        self._k = 0
        #: The velocity of tick k from the bound readings (set by bind()).
        self.tick: Callable[[int], None] = self._unbound

    def reset(self, q: np.ndarray) -> None:
        """Fill the history with ``q``: the arm starts at rest. The next reading is cycle 0."""
        self.ring[:] = q
        self._k = 0

    def update(self, q: np.ndarray) -> np.ndarray:
        """Push this cycle's position (joints,) and return the averaged velocity (joints,)."""
        s = self._k % self.depth
        self._k += 1
        self.ring[s] = q
        return (q - self.ring[self.past_slot[s], self._cols]) * self.inv_span_s

    def bind(self, q_in: np.ndarray, qd_out: np.ndarray) -> None:
        """Difference from now on the rows of ``q_in`` (n, joints) into those of ``qd_out``:
        ``tick(k)`` computes row k from reading ``q_in[k]``."""
        self.tick = partial(difference, q_in, self.ring, self.past_slot, self.inv_span_s, qd_out)

    @staticmethod
    def _unbound(k: int) -> None:
        raise RuntimeError("AveragedVelocity.tick before bind()")


#: The averaging windows of :func:`velocity_cycles` when a scenario sets none [cycles]: on the
#: joints the Cartesian force drives, and on a wrist held in joint space (§6.7.1).
FORCE_JOINT_CYCLES, HELD_JOINT_CYCLES = 5, 3


def velocity_cycles(configured: tuple[int, ...] | None, layout: Any) -> tuple[int, ...]:
    """A run's window per arm joint: the scenario's ``sensors.velocity_cycles``, or unset
    :data:`FORCE_JOINT_CYCLES` on the joints the force drives and :data:`HELD_JOINT_CYCLES`
    on the held ones (the DD Arm II's 5, 5, 5, 3, 3, 3)."""
    if configured is not None:
        return tuple(configured)
    return (FORCE_JOINT_CYCLES,) * layout.force_joints + (HELD_JOINT_CYCLES,) * (
        layout.n_arm - layout.force_joints
    )
