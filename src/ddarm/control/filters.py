"""Continuous transfer functions run at the loop rate: discretized once with scipy.signal,
then stepped per tick as a difference equation, three channels (x, y, z) at a time."""

from __future__ import annotations

import numpy as np
from scipy import signal


class DiscreteFilter:
    """A SISO transfer function num(s)/den(s), discretized at ``period_s``, on 3 channels.

    ``method`` is scipy.signal.cont2discrete's ('zoh' holds the input over the period, as the
    loop does; 'bilinear' is Tustin). The state is transposed direct form II; :meth:`reset`
    zeroes it.
    """

    def __init__(
        self, num: list[float], den: list[float], period_s: float, method: str = "zoh"
    ) -> None:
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
        """Filter one sample u (3,) and return the output (3,)."""
        b, a, z = self.b, self.a, self._z
        y = b[0] * u + z[0]
        for i in range(1, self.order):
            z[i - 1] = b[i] * u - a[i] * y + z[i]
        if self.order:
            z[self.order - 1] = b[self.order] * u - a[self.order] * y
        return y
