"""Continuous transfer functions run at the loop rate: discretized once with scipy.signal,
then stepped per tick as a difference equation, three channels (x, y, z) at a time."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def filter_step(b: np.ndarray, a: np.ndarray, z: np.ndarray, u: np.ndarray, y: np.ndarray) -> None:
    """One sample of a transposed direct form II filter on each channel, compiled: y = b₀u + z₀,
    then z_{i−1} = b_i u − a_i y + z_i and z_{n−1} = b_n u − a_n y, with ``z`` (max(n, 1), 3)
    updated in place and the output written to ``y`` (3,)."""
    order = a.shape[0] - 1
    for c in range(u.shape[0]):
        out = b[0] * u[c] + z[0, c]
        for i in range(1, order):
            z[i - 1, c] = b[i] * u[c] - a[i] * out + z[i, c]
        if order:
            z[order - 1, c] = b[order] * u[c] - a[order] * out
        y[c] = out


class DiscreteFilter:
    """A SISO transfer function num(s)/den(s), discretized at ``period_s``, on 3 channels.

    ``method`` is scipy.signal.cont2discrete's ('zoh' holds the input over the period, as the
    loop does; 'bilinear' is Tustin). The state is transposed direct form II; :meth:`reset`
    zeroes it.
    """

    def __init__(
        self, num: list[float], den: list[float], period_s: float, method: str = "zoh"
    ) -> None:
        # lazy: scipy.signal takes about a second to import, and a run whose laws need no
        # filter (position, open-loop force) should not pay for it
        from scipy import signal

        b, a, _ = signal.cont2discrete((num, den), period_s, method=method)
        b = np.atleast_1d(np.squeeze(b)).astype(float)
        a = np.atleast_1d(np.squeeze(a)).astype(float)
        order = len(a) - 1
        b = np.concatenate([np.zeros(order + 1 - len(b)), b]) if len(b) < order + 1 else b
        self.b = b / a[0]  # (order + 1,)
        self.a = a / a[0]
        self.order = order
        self._z = np.zeros((max(order, 1), 3))

    def reset(self) -> None:
        self._z[:] = 0.0

    @property
    def state(self) -> np.ndarray:
        """The filter's state (order, 3), writable (e.g. for integrator anti-windup)."""
        return self._z

    def step(self, u: np.ndarray) -> np.ndarray:
        """Filter one sample u (3,) and return the output (3,), a new array."""
        y = np.empty(3)
        filter_step(self.b, self.a, self._z, u, y)
        return y
