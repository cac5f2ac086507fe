"""Force control along a surface the controller is not told: hybrid control (Raibert and Craig's
selection, §4) in a frame that follows the surface's normal as the measured force shows it, a
slide along the surface, and friction compensation (§8.3).

**The normal estimate.** The force the tool applies to a surface is F_n n + F_t t̂: its normal
part, and friction along the direction t̂ the tool slides. While the tool slides, t̂ is its
velocity's direction v̂ (a sliding tool moves along the surface), so

    f_⊥ = f_m − (f_m · v̂) v̂ = F_n n

removes friction's tilt exactly. A tool at rest cannot do this: static friction may point
anywhere inside its cone, and the measured force's direction is then the normal only within
atan μ. So the estimate n̂ starts from the reference's direction and moves only while the tool
slides (faster than ``min_slide_speed_m_s``) and the force exceeds ``min_force_N``: it follows
f_⊥ / |f_⊥| through a first-order filter (time constant ``normal_time_constant_s``), and holds
when the tool stops.

**The selection follows it.** S = n̂ n̂ᵀ: the explicit force law acts along n̂ on the error
S (f_c − f_m), with f_c = f_c n̂; position (or the slide) acts across it, I − S.

**The slide.** With ``slide_speed_m_per_s`` > 0, from ``slide_start_s`` the position reference
moves at that speed along the surface, toward ``slide_toward_world`` projected onto the plane
across n̂, for ``slide_distance_m``: a contour the controller does not know is followed,
because the reference is kept on the tangent plane at the tool (its part along n̂ dropped
each tick). Without it the scenario's path is the reference, across n̂.

**Friction compensation.** With ``friction_compensation``, μ is estimated online while the
tool slides: recursive least squares (:class:`~ddarm.control.estimation.ScalarRLS`, as the
environment's identification) on F_t = μ F_n, with F_n = f_m · n̂ and F_t the measured force's
part across n̂. μ̂ F_n is fed forward along the commanded motion, so the position loop no
longer has to lag to push the friction.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import field

import numpy as np

from ddarm.control.controller import Command, ReferenceSample
from ddarm.control.estimation import ScalarRLS
from ddarm.control.gains import check_positive, check_range, gains
from ddarm.control.hybrid import ExplicitForceController, ExplicitForceLaw
from ddarm.control.position import PositionGains
from ddarm.sensing import Observation


@gains
class SurfaceFollowingGains:
    """The explicit force law along the normal (K_fp, K_fi [1/s], K_v [N·s/m]), the normal
    estimate, the slide and the friction compensation (see the module)."""

    k_fp: float = 0.0
    k_fi: float = 15.0
    kv_Ns_per_m: float = 10.0
    anti_windup_N: float | None = None
    position: PositionGains = field(default_factory=PositionGains)
    #: estimate the normal from the measured force (False: the reference's direction)
    estimate_normal: bool = True
    normal_time_constant_s: float = 0.05  # the estimate's first-order filter
    min_force_N: float = 2.0  # the estimate moves only while the force exceeds this
    #: friction's tilt is removed (and μ estimated) only while the tool slides this fast
    min_slide_speed_m_s: float = 0.005
    slide_speed_m_per_s: float = 0.0  # the slide's speed along the surface (0: the path)
    slide_toward_world: tuple[float, float, float] = (1.0, 0.0, 0.0)  # where it heads
    slide_start_s: float = 0.0
    slide_distance_m: float = 0.3
    friction_compensation: bool = False
    #: the μ estimate's forgetting factor (memory about 1 / (1 − λ) samples)
    friction_forgetting: float = 0.995

    def __post_init__(self) -> None:
        check_range("k_fp", self.k_fp, -10.0, 10.0)
        check_range("k_fi", self.k_fi, 0.0, 1000.0)
        check_range("kv_Ns_per_m", self.kv_Ns_per_m, 0.0, 1000.0)
        if self.anti_windup_N is not None:
            check_positive("anti_windup_N", self.anti_windup_N)
        check_range("normal_time_constant_s", self.normal_time_constant_s, 1e-4, 100.0)
        check_range("min_force_N", self.min_force_N, 0.0, 1000.0)
        check_range("min_slide_speed_m_s", self.min_slide_speed_m_s, 1e-6, 10.0)
        check_range("slide_speed_m_per_s", self.slide_speed_m_per_s, 0.0, 5.0)
        check_range("slide_start_s", self.slide_start_s, 0.0, 1e6)
        check_range("slide_distance_m", self.slide_distance_m, 0.0, 100.0)
        toward = np.asarray(self.slide_toward_world, dtype=float)
        if not (np.all(np.isfinite(toward)) and np.linalg.norm(toward) > 1e-9):
            raise ValueError(
                f"slide_toward_world must be a nonzero finite vector, got {list(toward)}"
            )
        check_range("friction_forgetting", self.friction_forgetting, 0.5, 1.0)


class SurfaceFollowingController(ExplicitForceController):
    """An explicit force law along the surface's normal as the measured force shows it, with
    position or a slide across it and, optionally, friction fed forward (see the module)."""

    law = "surface_following"
    description = (
        "explicit force control along an estimated surface normal, sliding along it, with "
        "friction compensation (§8.3)"
    )
    Gains = SurfaceFollowingGains
    gains: SurfaceFollowingGains
    telemetry = (
        "normal_x",
        "normal_y",
        "normal_z",
        "friction_estimate",
        "friction_feedforward_N",
    )

    def setup(self) -> None:
        g = self.gains
        self.core = ExplicitForceLaw(
            0.0, g.k_fp, g.k_fi, g.kv_Ns_per_m, self.period_s, g.anti_windup_N
        )
        self._alpha = 1.0 - math.exp(-self.period_s / g.normal_time_constant_s)
        toward = np.asarray(g.slide_toward_world, dtype=float)
        self._toward = toward / np.linalg.norm(toward)
        self._friction = ScalarRLS(g.friction_forgetting, 1.0, 1e3)
        self._normal: np.ndarray | None = None
        self._x_slide: np.ndarray | None = None
        self._slid_m = 0.0
        self._values = (math.nan, math.nan, math.nan, math.nan, 0.0)

    def reset(self) -> None:
        super().reset()
        self._friction = ScalarRLS(self.gains.friction_forgetting, 1.0, 1e3)
        self._normal, self._x_slide, self._slid_m = None, None, 0.0
        self._values = (math.nan, math.nan, math.nan, math.nan, 0.0)

    @property
    def normal(self) -> np.ndarray | None:
        """The present normal estimate (3,), into the surface (None before the first tick)."""
        return None if self._normal is None else self._normal.copy()

    @property
    def friction_estimate(self) -> float:
        """μ̂ (nan before the tool has slid)."""
        return self._friction.theta if self._friction.n else math.nan

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        g = self.gains
        if self._normal is None:
            self._normal = np.array(ref.force_direction_world, dtype=float)
        f_m, v = obs.f_world_N, obs.xd_tool_world_m_s
        speed = float(np.linalg.norm(v))
        # sliding: the tool moves, and is meant to (a ring or a drift at rest is no slide)
        commanded = float(np.linalg.norm(ref.xd_world_m_s)) > 0.0 or self._sliding_now(ref)
        sliding = commanded and speed > g.min_slide_speed_m_s
        if g.estimate_normal and sliding:
            self._estimate(f_m - (f_m @ v) / speed**2 * v)
        n = self._normal
        f_n = float(f_m @ n)
        if sliding and f_n > g.min_force_N:  # friction: F_t = μ F_n
            self._friction.update(f_n, float(np.linalg.norm(f_m - f_n * n)))
        ref = ref._replace(force_direction_world=n, force_selection=np.outer(n, n))
        if g.slide_speed_m_per_s > 0.0:
            ref = self._slide(obs, ref, n)
        cmd = super().compute(obs, ref)
        feedforward = 0.0
        if g.friction_compensation and self._friction.n:
            xd_ref = ref.xd_world_m_s - (ref.xd_world_m_s @ n) * n
            moving = float(np.linalg.norm(xd_ref))
            if moving > 0.0:
                feedforward = max(self._friction.theta, 0.0) * max(f_n, 0.0)
                cmd = Command(cmd.force_world_N + feedforward * xd_ref / moving, cmd.tau_joint_Nm)
        self._values = (float(n[0]), float(n[1]), float(n[2]), self.friction_estimate,
                        feedforward)  # fmt: skip
        return cmd

    def _sliding_now(self, ref: ReferenceSample) -> bool:
        """Whether the gains' slide moves the reference at ``ref``'s time."""
        g = self.gains
        return (
            g.slide_speed_m_per_s > 0.0
            and ref.t_s >= g.slide_start_s
            and self._slid_m < g.slide_distance_m
        )

    def _estimate(self, f_perp: np.ndarray) -> None:
        """One step of the normal's filter toward f_⊥ (the measured force less friction)."""
        size = float(np.linalg.norm(f_perp))
        if size > self.gains.min_force_N and self._normal is not None:
            n = self._normal + self._alpha * (f_perp / size - self._normal)
            self._normal = n / np.linalg.norm(n)

    def _slide(self, obs: Observation, ref: ReferenceSample, n: np.ndarray) -> ReferenceSample:
        """The reference of the slide: it moves along the plane across n̂ toward the gains'
        direction, and is kept on that plane at the tool (a contour is followed)."""
        g = self.gains
        x = obs.x_tool_world_m
        if self._x_slide is None:
            self._x_slide = np.array(x, dtype=float)
        xr = self._x_slide - ((self._x_slide - x) @ n) * n  # on the tangent plane at the tool
        t = self._toward - (self._toward @ n) * n
        norm_t = float(np.linalg.norm(t))
        xd = np.zeros(3)
        if ref.t_s >= g.slide_start_s and self._slid_m < g.slide_distance_m and norm_t > 1e-9:
            step = min(g.slide_speed_m_per_s * self.period_s, g.slide_distance_m - self._slid_m)
            xd = g.slide_speed_m_per_s * t / norm_t
            xr = xr + step * t / norm_t
            self._slid_m += step
        self._x_slide = xr
        return ref._replace(x_world_m=xr, xd_world_m_s=xd)

    def telemetry_values(self) -> Sequence[float]:
        return self._values
