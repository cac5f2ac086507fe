"""The wrist force sensor (thesis §6.7.2): k_s times the spring deflection, sampled at 400 Hz
asynchronously to the control loop with sample-and-hold, with Gaussian noise."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numba
import numpy as np


@numba.njit(cache=True)
def hold_sample(
    deflection_m: np.ndarray, neg_stiffness_N_per_m: float, noise_N: np.ndarray, held_N: np.ndarray
) -> None:
    """A force sample: held = −k_s · deflection + noise, in the tool frame, in place."""
    for i in range(3):
        held_N[i] = neg_stiffness_N_per_m * deflection_m[i] + noise_N[i]


@dataclass(frozen=True)
class ForceSensorParams:
    """Parameters of the force sensor.

    ``stiffness_N_per_m`` is the gain k_s from deflection to force (the stiffness of the
    sensor slides of the model), ``rate_hz`` the sampling rate, ``phase_s`` the time of the
    first sample in [0, 1/rate), ``noise_N`` the standard deviation of the noise on each axis
    of each sample, ``tool_mass_kg`` the tool mass whose weight is compensated in software.
    """

    stiffness_N_per_m: float
    rate_hz: float = 400.0
    phase_s: float = 0.0
    noise_N: float = 0.1
    tool_mass_kg: float = 0.1

    #: faults (ddarm.plant.faults): the reading is ``calibration`` times the force; a sample taken
    #: at t is seen from t + ``latency_s``
    calibration: float = 1.0
    latency_s: float = 0.0

    def __post_init__(self) -> None:
        if not 0 < self.calibration < np.inf:
            raise ValueError(f"calibration must be > 0, got {self.calibration}")
        if not 0 <= self.latency_s < np.inf:
            raise ValueError(f"latency_s must be >= 0, got {self.latency_s}")
        if self.stiffness_N_per_m <= 0:
            raise ValueError(f"stiffness_N_per_m must be > 0, got {self.stiffness_N_per_m}")
        if self.rate_hz <= 0:
            raise ValueError(f"rate_hz must be > 0, got {self.rate_hz}")
        if not 0 <= self.phase_s < 1.0 / self.rate_hz:
            raise ValueError(f"phase_s must be in [0, {1.0 / self.rate_hz}), got {self.phase_s}")
        if self.noise_N < 0:
            raise ValueError(f"noise_N must be >= 0, got {self.noise_N}")


class ForceSensor:
    """Sample-and-hold force readings in the sensor (tool) frame.

    The loop asks :meth:`schedule` where the latest sample of each control period falls,
    steps the physics to it, and calls :meth:`sample` with the deflection there. The reading
    held between samples is ``-k_s * deflection + noise``: the force the sensor spring exerts
    on the tool, in the tool frame (weight compensation happens in the world frame, in
    :class:`~ddarm.sensing.suite.SensorSuite`).
    """

    def __init__(
        self, params: ForceSensorParams, noise: np.ndarray, dropped: np.ndarray | None = None
    ) -> None:
        self.params = params
        self.period_s = 1.0 / params.rate_hz
        self._noise = noise  # (n_samples, 3) [N], drawn once from the run's generator
        self._last = len(noise) - 1
        self._neg_k = -params.stiffness_N_per_m * params.calibration
        self._n = 0
        self.held_N = np.zeros(3)  # (3,) [N] tool frame, the held sample (updated in place)
        self.held_time_s = 0.0
        #: a dropout fault: sample n is lost where dropped[n] (the last one is held)
        self._dropped = dropped
        #: a latency fault: samples taken, (time, reading), not yet seen
        self._pending: deque[tuple[float, np.ndarray]] = deque()
        self.delayed = params.latency_s > 0

    def reset(self, deflection_m: np.ndarray, t_s: float = 0.0) -> None:
        """Take the sample that is held at the start of the run (never dropped nor delayed:
        the controller starts from a reading)."""
        self._n = 0
        self._pending.clear()
        hold_sample(deflection_m, self._neg_k, self._noise[0], self.held_N)
        self.held_time_s = t_s
        self._n = 1

    def release(self, t_s: float) -> None:
        """With a latency: hold the newest sample taken at or before ``t_s`` − latency (the
        loop calls this before each tick's reading)."""
        pending, seen = self._pending, t_s - self.params.latency_s + 1e-12
        while pending and pending[0][0] <= seen:
            ts, value = pending.popleft()
            self.held_N[:] = value
            self.held_time_s = ts

    def last_sample_times(self, t0_s: np.ndarray, t1_s: np.ndarray) -> np.ndarray:
        """Times of the last sample in each interval (t0, t1], NaN where none falls."""
        p, phase = self.period_s, self.params.phase_s
        ts = phase + np.floor((t1_s - phase) / p + 1e-9) * p
        return np.where(ts > t0_s + 1e-12, ts, np.nan)

    def last_sample_time(self, t0_s: float, t1_s: float) -> float | None:
        """Time of the last sample in (t0, t1], or ``None`` if none falls there."""
        ts = float(self.last_sample_times(np.array([t0_s]), np.array([t1_s]))[0])
        return None if np.isnan(ts) else ts

    def schedule(self, n_ticks: int, period_s: float, dt_s: float) -> tuple[list[int], list[float]]:
        """For each tick, the physics substep at which its last sample is taken (-1: none)
        and that sample's time; the sample is taken at the substep nearest to it."""
        nsub = round(period_s / dt_s)
        t0 = np.arange(n_ticks) * period_s
        ts = self.last_sample_times(t0, t0 + period_s)
        has = ~np.isnan(ts)
        steps = np.where(has, np.clip(np.round((ts - t0) / dt_s), 0, nsub), -1).astype(int)
        return steps.tolist(), np.where(has, ts, 0.0).tolist()

    def sample(self, deflection_m: np.ndarray, t_s: float) -> None:
        """Take a sample from the deflection (3,) [m] of the sensor slides: ``held_N`` is
        overwritten in place (the loop's compiled tick reads it from there)."""
        n = self._n
        self._n = n + 1
        dropped = self._dropped
        if dropped is not None and dropped[n if n < self._last else self._last]:
            return  # lost: the last sample stays held
        noise = self._noise[n if n < self._last else self._last]
        if self.delayed:
            value = np.empty(3)
            hold_sample(deflection_m, self._neg_k, noise, value)
            self._pending.append((t_s, value))
            return
        hold_sample(deflection_m, self._neg_k, noise, self.held_N)
        self.held_time_s = t_s
