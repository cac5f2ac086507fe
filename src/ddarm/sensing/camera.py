"""A camera that reports where the moving obstacles are (thesis §8.3: "realtime visual
feedback of object position for artificial potential update").

Frame j is taken at t_j = j / rate_hz (the first at t = 0) and measures every watched
coordinate c_i of the obstacles' centres [m] with Gaussian noise,

    z_j,i = c_i(t_j) + σ n_j,i,    n_j,i ~ N(0, 1) independent per frame and per axis,

and is delivered ``latency_s`` after it is taken: a tick at time t has every frame with
t_j + latency ≤ t (within :data:`TIME_TOLERANCE_S`, so that a delivery on a tick's time counts
whatever the rounding of the two sums). A frame is lost with probability ``dropout_p``:
independently per frame, or in bursts of mean length L = ``dropout_burst_frames`` frames, a
two-state Markov chain whose stationary loss share is p,

    P(lost_j | lost_j−1) = 1 − 1 / L,    P(lost_j | seen_j−1) = p / ((1 − p) L),

the first frame lost with probability p. The noise and the losses are drawn from the run's
seed, each on its own stream, so a frame keeps its noise whatever the dropout setting.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

#: The camera's random streams: apart from the other sensors', so that a run without a
#: camera is the same, bit for bit, as before it existed.
CAMERA_NOISE_STREAM = 0xCA0E
CAMERA_DROPOUT_STREAM = 0xCAD0
#: A frame delivered within this of a tick's time is there at that tick [s].
TIME_TOLERANCE_S = 1e-9


def _check(name: str, value: float, lo: float, hi: float, open_high: bool = False) -> None:
    inside = lo <= value < hi if open_high else lo <= value <= hi
    if not (math.isfinite(value) and inside):
        bracket = ")" if open_high else "]"
        raise ValueError(f"{name} must be in [{lo:g}, {hi:g}{bracket}, got {value!r}")


@dataclass(frozen=True)
class CameraParams:
    """The camera: ``rate_hz`` frames a second, each delivered ``latency_s`` after it is
    taken, with a noise of standard deviation ``noise_m`` [m] per axis; ``dropout_p`` of the
    frames lost, independently (``dropout_burst_frames`` None) or in bursts of that mean
    length [frames]. These are the camera's physical bounds; a scenario's
    ``[perception]`` has narrower ones (:class:`ddarm.scenario.schema.PerceptionConfig`)."""

    rate_hz: float = 30.0
    latency_s: float = 0.05
    noise_m: float = 0.002
    dropout_p: float = 0.0
    dropout_burst_frames: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0.0):
            raise ValueError(f"rate_hz must be > 0, got {self.rate_hz!r}")
        _check("latency_s", self.latency_s, 0.0, math.inf, open_high=True)
        _check("noise_m", self.noise_m, 0.0, math.inf, open_high=True)
        _check("dropout_p", self.dropout_p, 0.0, 1.0, open_high=True)
        L = self.dropout_burst_frames
        if L is not None:
            _check("dropout_burst_frames", L, 1.0, math.inf, open_high=True)
            least = self.dropout_p / (1.0 - self.dropout_p)
            if least > L:
                raise ValueError(
                    f"dropout_burst_frames must be at least p / (1 - p) = {least:.4g} frames "
                    f"for dropout_p = {self.dropout_p:g} (shorter bursts cannot lose that share); "
                    f"got {L:g}"
                )

    @property
    def period_s(self) -> float:
        """The time between two frames taken [s]."""
        return 1.0 / self.rate_hz


@dataclass(frozen=True)
class Frame:
    """One delivered frame: its number, when it was taken [s], and the measured coordinates
    (m,) [m]."""

    index: int
    captured_s: float
    centre_world_m: np.ndarray


class Camera:
    """Frames of the coordinates ``truth(t)`` (m,) [m] returns, taken and delivered as
    :class:`CameraParams` says, drawn from ``seed``. :meth:`delivered_until` hands over the
    frames delivered since the last call, in the order they were taken."""

    def __init__(
        self, params: CameraParams, truth: Callable[[float], np.ndarray], seed: int
    ) -> None:
        self.params = params
        self._truth = truth
        self.seed = seed
        self.reset()

    def reset(self) -> None:
        """Back to before frame 0, the random streams restarted from the seed."""
        self._noise = np.random.default_rng([self.seed, CAMERA_NOISE_STREAM])
        self._loss = np.random.default_rng([self.seed, CAMERA_DROPOUT_STREAM])
        self._next = 0
        self._lost_before = False
        #: frames taken so far, and of them those lost
        self.taken = 0
        self.lost = 0

    def _is_lost(self) -> bool:
        """Whether the frame being taken is lost (the chain of the module's docstring)."""
        p, L = self.params.dropout_p, self.params.dropout_burst_frames
        if p == 0.0:
            return False
        u = float(self._loss.random())
        if L is None or self._next == 0:
            lost = u < p
        elif self._lost_before:
            lost = u < 1.0 - 1.0 / L
        else:
            lost = u < p / ((1.0 - p) * L)
        self._lost_before = lost
        return lost

    def delivered_until(self, t_s: float) -> list[Frame]:
        """The frames delivered by ``t_s`` and not handed over before (times non-decreasing
        between calls)."""
        rate, latency, sigma = self.params.rate_hz, self.params.latency_s, self.params.noise_m
        out = []
        while self._next / rate + latency <= t_s + TIME_TOLERANCE_S:
            t_j = self._next / rate
            true = np.asarray(self._truth(t_j), dtype=float)
            z = true + sigma * self._noise.standard_normal(true.shape)
            lost = self._is_lost()
            self.taken += 1
            if lost:
                self.lost += 1
            else:
                out.append(Frame(self._next, t_j, z))
            self._next += 1
        return out


__all__ = ["CAMERA_DROPOUT_STREAM", "CAMERA_NOISE_STREAM", "Camera", "CameraParams", "Frame"]
