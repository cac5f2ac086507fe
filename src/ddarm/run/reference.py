"""References: the force profile and the position path a scenario asks the arm to follow."""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

from ddarm.control.controller import ReferenceSample


@dataclass(frozen=True)
class ForceProfile:
    """Piecewise-linear force magnitude [N] along a fixed world direction.

    Segment i starts at ``starts_s[i]`` with value ``values_N[i]`` and changes at
    ``rates_N_per_s[i]`` until the next segment starts. Before the first segment the force
    is zero.
    """

    starts_s: tuple[float, ...]
    values_N: tuple[float, ...]
    rates_N_per_s: tuple[float, ...]
    direction_world: tuple[float, float, float]

    def at(self, t_s: float) -> float:
        """Commanded force magnitude at ``t_s``."""
        i = bisect.bisect_right(self.starts_s, t_s) - 1
        if i < 0:
            return 0.0
        return self.values_N[i] + self.rates_N_per_s[i] * (t_s - self.starts_s[i])


@dataclass(frozen=True)
class PositionPath:
    """Straight lines through waypoints [m], each from rest to rest at ``speed_m_per_s``, then a
    hold. With ``accel_m_per_s2`` each segment has a trapezoidal speed profile (a triangle
    if it is too short to reach the speed); without it the speed steps at the waypoints.
    """

    waypoints_world_m: np.ndarray  # (n, 3), the first is the start
    speed_m_per_s: float
    accel_m_per_s2: float | None = None
    start_s: float = 0.0  # the path holds its start until then

    def __post_init__(self) -> None:
        seg = np.diff(self.waypoints_world_m, axis=0)
        lengths = np.linalg.norm(seg, axis=1)
        v, acc = self.speed_m_per_s, self.accel_m_per_s2
        profiles = []  # per segment: (duration, peak speed, ramp time)
        for length in lengths:
            if acc is None:
                profiles.append((length / v, v, 0.0))
            else:
                peak = min(v, float(np.sqrt(acc * length)))
                ramp = peak / acc
                cruise = (length - peak * ramp) / peak if peak > 0 else 0.0
                profiles.append((2 * ramp + cruise, peak, ramp))
        times = np.concatenate([[0.0], np.cumsum([p[0] for p in profiles])])
        units = seg / np.maximum(lengths, 1e-12)[:, None]
        object.__setattr__(self, "_times", times.tolist())
        object.__setattr__(self, "_profiles", profiles)
        object.__setattr__(self, "_units", units)

    def at(self, t_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Desired tool position (3,) [m] and velocity (3,) [m/s] at ``t_s``."""
        times: list[float] = self._times  # type: ignore[attr-defined]
        if t_s < self.start_s:
            return self.waypoints_world_m[0], np.zeros(3)
        t_s -= self.start_s
        if len(times) == 1 or t_s >= times[-1]:
            return self.waypoints_world_m[-1], np.zeros(3)
        i = bisect.bisect_right(times, t_s) - 1
        duration, peak, ramp = self._profiles[i]  # type: ignore[attr-defined]
        tau = t_s - times[i]
        if ramp == 0.0:
            s, speed = peak * tau, peak
        elif tau < ramp:  # accelerating
            s, speed = 0.5 * peak / ramp * tau**2, peak * tau / ramp
        elif tau <= duration - ramp:  # cruising
            s, speed = 0.5 * peak * ramp + peak * (tau - ramp), peak
        else:  # decelerating
            left = duration - tau
            s = peak * (duration - ramp) - 0.5 * peak / ramp * left**2
            speed = peak * left / ramp
        u = self._units[i]  # type: ignore[attr-defined]
        return self.waypoints_world_m[i] + u * s, u * speed


class References:
    """Force profile, position path and wrist angles, sampled per tick."""

    def __init__(
        self,
        force: ForceProfile | None,
        path: PositionPath,
        wrist_rad: np.ndarray,
        force_axes: str | None = None,
    ) -> None:
        self.force = force
        self.path = path
        self.wrist_rad = np.asarray(wrist_rad, dtype=float)
        self._dir = np.asarray(force.direction_world if force else (0.0, 0.0, -1.0))
        on_an_axis = np.count_nonzero(self._dir) == 1
        #: S = n nᵀ for a direction off the world axes (None on one: S = diag(axes))
        self._selection = None if on_an_axis else np.outer(self._dir, self._dir)
        if on_an_axis:
            main = "xyz"[int(np.argmax(np.abs(self._dir)))]
            axes = force_axes if force_axes is not None else main
            self._axes = np.array([1.0 if a in axes else 0.0 for a in "xyz"])
        else:  # the world axes the direction has a part on (what the metrics leave out)
            self._axes = (self._dir != 0).astype(float)

    def at(self, t_s: float) -> ReferenceSample:
        """All references at ``t_s``."""
        x, xd = self.path.at(t_s)
        f = self.force.at(t_s) if self.force else 0.0
        return ReferenceSample(
            t_s, f, self._dir, self._axes, x, xd, self.wrist_rad, self._selection
        )

    def schedule(self, n_ticks: int, period_s: float) -> ReferenceSchedule:
        """The references at every tick k·T, computed once before the run."""
        samples = [self.at(k * period_s) for k in range(n_ticks)]
        return ReferenceSchedule(
            force_N=np.array([r.force_N for r in samples]),
            x_world_m=np.array([r.x_world_m for r in samples]).reshape(n_ticks, 3),
            xd_world_m_s=np.array([r.xd_world_m_s for r in samples]).reshape(n_ticks, 3),
            direction_world=self._dir,
            force_axes=self._axes,
            wrist_rad=self.wrist_rad,
            period_s=period_s,
            force_selection=self._selection,
        )


@dataclass(frozen=True)
class ReferenceSchedule:
    """References sampled at every tick; :meth:`sample` is the loop's O(1) read."""

    force_N: np.ndarray  # (n,) [N]
    x_world_m: np.ndarray  # (n, 3) [m]
    xd_world_m_s: np.ndarray  # (n, 3) [m/s]
    direction_world: np.ndarray  # (3,)
    force_axes: np.ndarray  # (3,)
    wrist_rad: np.ndarray  # (3,)
    period_s: float
    force_selection: np.ndarray | None = None  # (3, 3) S = n nᵀ off the world axes

    def __post_init__(self) -> None:
        object.__setattr__(self, "_force_list", self.force_N.tolist())

    def sample(self, k: int) -> ReferenceSample:
        """The references at tick ``k``."""
        return ReferenceSample(
            k * self.period_s,
            self._force_list[k],  # type: ignore[attr-defined]
            self.direction_world,
            self.force_axes,
            self.x_world_m[k],
            self.xd_world_m_s[k],
            self.wrist_rad,
            self.force_selection,
        )
