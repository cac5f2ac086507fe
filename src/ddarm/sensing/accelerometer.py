"""An accelerometer at the tool (§8.3: "second order impedance control with acceleration
feedback instead of force feedback"), on the arm's side of the force sensor: it measures the
arm, not the tool beyond the sensor's spring.

Its reading at tick k is the tool point's mean acceleration over the tick just ended, (v_k −
v_{k−1}) / T, with v = J(q) q̇ of the true joint state through the controller's model of the
arm (an averaging converter over the sample period; gravity is not in it, as a reading with
the gravity the controller knows removed), plus white noise. The thesis had none and took
the force sensor instead, because an acceleration from the resolvers "requires a second
derivative, which will be extremely noisy" (§4.4); the law
:class:`~ddarm.control.impedance_acceleration.AccelerationImpedanceController` can take
either.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ddarm.dynamics import ArmModel

#: The accelerometer's noise stream: apart from the force sensor's, so that a run without an
#: accelerometer is the same, bit for bit, as before it existed.
ACCELEROMETER_STREAM = 0xACC1


class Accelerometer:
    """Reads ``bind``'s views of the true joint state once a tick into its column."""

    def __init__(self, arm: ArmModel, period_s: float, noise_m_s2: float, seed: int) -> None:
        self.arm = arm
        self._data = pin.Data(arm.model)  # its own: the suite's evaluation is not disturbed
        self.period_s = period_s
        self.noise_m_s2 = noise_m_s2
        self._rng = np.random.default_rng([seed, ACCELEROMETER_STREAM])
        self._q: np.ndarray | None = None
        self._qd: np.ndarray | None = None
        self._column = np.zeros((0, 3))
        self._noise = np.zeros((0, 3))
        self._v_prev = np.zeros(3)

    def bind(self, q_true: np.ndarray, qd_true: np.ndarray, column: np.ndarray) -> None:
        """Read the views ``q_true``, ``qd_true`` (joints,) into ``column`` (n, 3); the noise of
        every reading is drawn now, from the run's seed."""
        self._q, self._qd, self._column = q_true, qd_true, column
        self._noise = self._rng.normal(0.0, self.noise_m_s2, size=column.shape)
        self._v_prev = self._velocity()

    def _velocity(self) -> np.ndarray:
        assert self._q is not None and self._qd is not None
        arm = self.arm
        J = pin.computeFrameJacobian(arm.model, self._data, self._q, arm.tool_frame_id,
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)  # fmt: skip
        return J[:3] @ self._qd

    def tick(self, k: int) -> np.ndarray:
        """Tick ``k``'s reading (3,) [m/s²], written to row k of the column (a view)."""
        v = self._velocity()
        row = self._column[k]
        row[:] = (v - self._v_prev) / self.period_s if k else 0.0
        row += self._noise[k]
        self._v_prev = v
        return row


__all__ = ["ACCELEROMETER_STREAM", "Accelerometer"]
