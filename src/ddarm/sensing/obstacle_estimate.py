"""Where the obstacles are now, from the camera's late frames (:mod:`ddarm.sensing.camera`):
the two estimators a potential field may read.

- :class:`HeldFrame` (``raw``): the latest delivered frame, held until the next,
  x̂(t) = z_j. At a tick it is ``latency`` plus the frame's age old: on a target moving at v
  it lags by v (latency + age).
- :class:`ConstantVelocityKalman` (``kalman``): per coordinate, the state s = (p, v) [m, m/s]
  of a constant-velocity target driven by white acceleration of spectral density q
  [m²/s³], updated with each frame at the time it was *taken*, and predicted to the tick's
  time, which compensates the latency. Between two frames taken Δ apart:

      predict:  s⁻ = F s,   P⁻ = F P Fᵀ + Q,   F = [[1, Δ], [0, 1]],
                Q = q [[Δ³/3, Δ²/2], [Δ²/2, Δ]]
      update:   S = H P⁻ Hᵀ + σ²,   K = P⁻ Hᵀ / S,   s = s⁻ + K (z − H s⁻),
                P = (I − K H) P⁻ (I − K H)ᵀ + K σ² Kᵀ   (Joseph's form),   H = [1, 0]

  and at a tick at time t, after the latest frame taken at t_j: x̂(t) = p + v (t − t_j).
  The first frame starts it at s = (z, 0), P = diag(σ², v₀²), v₀ the prior spread of an
  obstacle's speed (:data:`INITIAL_SPEED_SD_M_S`). Every coordinate has the same model and
  the same frames, so one P serves them all.

Before the first frame arrives both report the ``prior``: the centres the scenario gives its
obstacles (what was known of the scene before the camera saw it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ddarm.sensing.camera import Frame

#: The prior spread of an obstacle's speed, per axis, at its first frame [m/s].
INITIAL_SPEED_SD_M_S = 1.0
#: The largest process noise a predictor takes [m²/s³].
MAX_PROCESS_NOISE_M2_PER_S3 = 1e4


class ObstacleEstimator(Protocol):
    """An estimator of the watched coordinates (m,) [m] from the delivered frames."""

    def reset(self) -> None: ...

    def update(self, frame: Frame) -> None: ...

    def estimate(self, t_s: float) -> np.ndarray: ...


class HeldFrame:
    """``raw``: the latest delivered frame's coordinates, held (the ``prior`` before any)."""

    def __init__(self, prior_world_m: np.ndarray) -> None:
        self._prior = np.array(prior_world_m, dtype=float)
        self.reset()

    def reset(self) -> None:
        self._z = self._prior.copy()

    def update(self, frame: Frame) -> None:
        self._z = np.array(frame.centre_world_m, dtype=float)

    def estimate(self, t_s: float) -> np.ndarray:
        """x̂(t) = z_j (m,) [m]: a copy."""
        return self._z.copy()


@dataclass(frozen=True)
class KalmanParams:
    """A constant-velocity predictor's model: the white acceleration's spectral density
    ``process_noise_m2_per_s3`` (q > 0) and the frames' noise ``noise_m`` (σ ≥ 0, the
    camera's)."""

    process_noise_m2_per_s3: float
    noise_m: float
    initial_speed_sd_m_s: float = INITIAL_SPEED_SD_M_S

    def __post_init__(self) -> None:
        q = self.process_noise_m2_per_s3
        if not (math.isfinite(q) and 0.0 < q <= MAX_PROCESS_NOISE_M2_PER_S3):
            raise ValueError(
                f"process_noise_m2_per_s3 must be > 0 and <= {MAX_PROCESS_NOISE_M2_PER_S3:g}, "
                f"got {q!r}"
            )
        if not (math.isfinite(self.noise_m) and self.noise_m >= 0.0):
            raise ValueError(f"noise_m must be >= 0, got {self.noise_m!r}")
        if not (math.isfinite(self.initial_speed_sd_m_s) and self.initial_speed_sd_m_s > 0.0):
            raise ValueError(f"initial_speed_sd_m_s must be > 0, got {self.initial_speed_sd_m_s!r}")


def transition(dt_s: float) -> np.ndarray:
    """F (2, 2) of a constant velocity over ``dt_s``."""
    return np.array([[1.0, dt_s], [0.0, 1.0]])


def process_covariance(q_m2_per_s3: float, dt_s: float) -> np.ndarray:
    """Q (2, 2) [m², m²/s, m²/s²] of white acceleration of density q over ``dt_s``."""
    d = dt_s
    return q_m2_per_s3 * np.array([[d**3 / 3.0, d**2 / 2.0], [d**2 / 2.0, d]])


class ConstantVelocityKalman:
    """``kalman``: the constant-velocity predictor of the module's docstring."""

    def __init__(self, params: KalmanParams, prior_world_m: np.ndarray) -> None:
        self.params = params
        self._prior = np.array(prior_world_m, dtype=float)
        self.reset()

    def reset(self) -> None:
        m = len(self._prior)
        self.state = np.zeros((2, m))  # (p, v) per coordinate [m, m/s]
        self.P = np.zeros((2, 2))  # the covariance all coordinates share
        self.t_s: float | None = None  # when the latest frame was taken

    def update(self, frame: Frame) -> None:
        """The predict and update steps with a frame (taken after the one before)."""
        z = np.asarray(frame.centre_world_m, dtype=float)
        r = self.params.noise_m**2
        if self.t_s is None:
            self.state[0] = z
            self.state[1] = 0.0
            self.P = np.diag([r, self.params.initial_speed_sd_m_s**2])
            self.t_s = frame.captured_s
            return
        dt = frame.captured_s - self.t_s
        F = transition(dt)
        s = F @ self.state
        P = F @ self.P @ F.T + process_covariance(self.params.process_noise_m2_per_s3, dt)
        S = P[0, 0] + r
        K = P[:, 0] / S  # (2,)
        self.state = s + np.outer(K, z - s[0])
        A = np.eye(2) - np.outer(K, [1.0, 0.0])
        P = A @ P @ A.T + r * np.outer(K, K)
        self.P = 0.5 * (P + P.T)
        self.t_s = frame.captured_s

    def estimate(self, t_s: float) -> np.ndarray:
        """x̂(t) = p + v (t − t_j) (m,) [m]; the prior before any frame."""
        if self.t_s is None:
            return self._prior.copy()
        return self.state[0] + self.state[1] * (t_s - self.t_s)


__all__ = [
    "INITIAL_SPEED_SD_M_S",
    "ConstantVelocityKalman",
    "HeldFrame",
    "KalmanParams",
    "ObstacleEstimator",
    "process_covariance",
    "transition",
]
