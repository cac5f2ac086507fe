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

import numba
import numpy as np

from ddarm.control.controller import Command, ReferenceSample
from ddarm.control.estimation import ScalarRLS
from ddarm.control.gains import check_positive, check_range, gains
from ddarm.control.hybrid import ExplicitForceController, ExplicitForceLaw, explicit_projected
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
                f"slide_toward_world must be a nonzero finite vector, got {toward.tolist()}"
            )
        check_range("friction_forgetting", self.friction_forgetting, 0.5, 1.0)


#: :func:`surface_tick`'s settings: estimate the normal (1/0), the filter's share a tick, the
#: smallest force and sliding speed, the slide's speed, start and distance, the loop period,
#: compensate friction (1/0).
(P_ESTIMATE, P_ALPHA, P_MIN_FORCE, P_MIN_SPEED, P_SLIDE_SPEED, P_SLIDE_START, P_SLIDE_DISTANCE,
 P_PERIOD, P_COMPENSATE) = range(9)  # fmt: skip
#: its state: the normal (3), the slide's reference (3), the distance slid, whether the slide's
#: reference is set (1/0), whether the normal is
S_NORMAL, S_SLIDE, S_SLID, S_SLIDE_SET, S_NORMAL_SET = 0, 3, 6, 7, 8
#: its outputs: sliding (1/0), F_n and F_t measured, the feedforward [N]
O_SLIDING, O_NORMAL_N, O_TANGENTIAL_N, O_FEEDFORWARD_N = range(4)


@numba.njit(cache=True)
def surface_tick(
    settings: np.ndarray,
    state: np.ndarray,
    toward: np.ndarray,
    t_s: float,
    force_N: float,
    direction: np.ndarray,
    x_ref: np.ndarray,
    xd_ref: np.ndarray,
    mu: np.ndarray,
    pd_gains: np.ndarray,
    kw_qw_ref: np.ndarray,
    x: np.ndarray,
    xd: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    f_m: np.ndarray,
    force_gains: np.ndarray,
    b: np.ndarray,
    a: np.ndarray,
    z: np.ndarray,
    integral: np.ndarray,
    f_out: np.ndarray,
    tau_out: np.ndarray,
    out: np.ndarray,
) -> None:
    """One tick of :class:`SurfaceFollowingController` (see the module), compiled: the normal
    estimate, the slide's reference, :func:`~ddarm.control.hybrid.explicit_projected` along
    the estimate and the friction's feedforward at μ̂ (``mu[0]``, nan: none yet). ``state``
    is updated in place; ``out`` receives whether the tool slides and the measured F_n, F_t
    (for μ̂'s update) and the feedforward. ``force_gains``: K_ff, K_fp, K_fi, K_v, the
    integral's bound."""
    if state[S_NORMAL_SET] == 0.0:
        for i in range(3):
            state[S_NORMAL + i] = direction[i]
        state[S_NORMAL_SET] = 1.0
    n = state[S_NORMAL : S_NORMAL + 3]
    slide_speed = settings[P_SLIDE_SPEED]
    slide_on = (
        slide_speed > 0.0
        and t_s >= settings[P_SLIDE_START]
        and state[S_SLID] < settings[P_SLIDE_DISTANCE]
    )
    speed2 = xd[0] * xd[0] + xd[1] * xd[1] + xd[2] * xd[2]
    commanded = slide_on or (xd_ref[0] ** 2 + xd_ref[1] ** 2 + xd_ref[2] ** 2) > 0.0
    sliding = commanded and speed2 > settings[P_MIN_SPEED] ** 2
    if settings[P_ESTIMATE] != 0.0 and sliding:  # friction's tilt removed along the motion
        along = (f_m[0] * xd[0] + f_m[1] * xd[1] + f_m[2] * xd[2]) / speed2
        perp = np.empty(3)
        for i in range(3):
            perp[i] = f_m[i] - along * xd[i]
        size = np.sqrt(perp[0] ** 2 + perp[1] ** 2 + perp[2] ** 2)
        if size > settings[P_MIN_FORCE]:
            alpha = settings[P_ALPHA]
            for i in range(3):
                n[i] += alpha * (perp[i] / size - n[i])
            norm = np.sqrt(n[0] ** 2 + n[1] ** 2 + n[2] ** 2)
            for i in range(3):
                n[i] /= norm
    selection = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            selection[i, j] = n[i] * n[j]
    xr = np.empty(3)
    vr = np.empty(3)
    if slide_speed > 0.0:  # the slide's reference, kept on the tangent plane at the tool
        xs = state[S_SLIDE : S_SLIDE + 3]
        if state[S_SLIDE_SET] == 0.0:
            for i in range(3):
                xs[i] = x[i]
            state[S_SLIDE_SET] = 1.0
        off = (xs[0] - x[0]) * n[0] + (xs[1] - x[1]) * n[1] + (xs[2] - x[2]) * n[2]
        on = toward[0] * n[0] + toward[1] * n[1] + toward[2] * n[2]
        t = np.empty(3)
        for i in range(3):
            xs[i] -= off * n[i]
            t[i] = toward[i] - on * n[i]
        size_t = np.sqrt(t[0] ** 2 + t[1] ** 2 + t[2] ** 2)
        step = 0.0
        if slide_on and size_t > 1e-9:
            step = min(slide_speed * settings[P_PERIOD], settings[P_SLIDE_DISTANCE] - state[S_SLID])
            state[S_SLID] += step
        for i in range(3):
            unit = t[i] / size_t if size_t > 1e-9 else 0.0
            xs[i] += step * unit
            xr[i] = xs[i]
            vr[i] = slide_speed * unit if step > 0.0 else 0.0
    else:
        for i in range(3):
            xr[i] = x_ref[i]
            vr[i] = xd_ref[i]
    explicit_projected(
        pd_gains, kw_qw_ref, xr, x, vr, xd, q, qd, selection, force_N, n, force_gains[0],
        force_gains[1], force_gains[2], force_gains[3], f_m, b, a, z, integral, force_gains[4],
        f_out, tau_out,
    )  # fmt: skip
    f_n = f_m[0] * n[0] + f_m[1] * n[1] + f_m[2] * n[2]
    f_t = 0.0
    for i in range(3):
        f_t += (f_m[i] - f_n * n[i]) ** 2
    out[O_SLIDING] = 1.0 if sliding else 0.0
    out[O_NORMAL_N] = f_n
    out[O_TANGENTIAL_N] = np.sqrt(f_t)
    out[O_FEEDFORWARD_N] = 0.0
    mu_hat = mu[0]
    if settings[P_COMPENSATE] != 0.0 and mu_hat == mu_hat:  # μ̂ F_n along the commanded motion
        along = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2]
        v_t = np.empty(3)
        for i in range(3):
            v_t[i] = vr[i] - along * n[i]
        moving = np.sqrt(v_t[0] ** 2 + v_t[1] ** 2 + v_t[2] ** 2)
        if moving > 0.0:
            ff = max(mu_hat, 0.0) * max(f_n, 0.0)
            for i in range(3):
                f_out[i] += ff * v_t[i] / moving
            out[O_FEEDFORWARD_N] = ff


class SurfaceFollowingController(ExplicitForceController):
    """An explicit force law along the surface's normal as the measured force shows it, with
    position or a slide across it and, optionally, friction fed forward (see the module; one
    compiled call a tick, :func:`surface_tick`, and μ̂'s update while the tool slides)."""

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
        settings = np.zeros(9)
        settings[P_ESTIMATE] = float(g.estimate_normal)
        settings[P_ALPHA] = 1.0 - math.exp(-self.period_s / g.normal_time_constant_s)
        settings[P_MIN_FORCE], settings[P_MIN_SPEED] = g.min_force_N, g.min_slide_speed_m_s
        settings[P_SLIDE_SPEED], settings[P_SLIDE_START] = g.slide_speed_m_per_s, g.slide_start_s
        settings[P_SLIDE_DISTANCE], settings[P_PERIOD] = g.slide_distance_m, self.period_s
        settings[P_COMPENSATE] = float(g.friction_compensation)
        self._settings = settings
        toward = np.asarray(g.slide_toward_world, dtype=float)
        self._toward = toward / np.linalg.norm(toward)
        self._state = np.zeros(9)
        self._out = np.zeros(4)
        self._mu = np.full(1, math.nan)  # μ̂ as the kernel reads it
        self._friction = ScalarRLS(g.friction_forgetting, 1.0, 1e3)
        self._values: tuple[float, ...] = (math.nan, math.nan, math.nan, math.nan, 0.0)

    def reset(self) -> None:
        super().reset()
        self._state[:] = 0.0
        self._mu[0] = math.nan
        self._friction = ScalarRLS(self.gains.friction_forgetting, 1.0, 1e3)
        self._values = (math.nan, math.nan, math.nan, math.nan, 0.0)

    def kernel_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """What :func:`surface_tick` takes of the law beyond an explicit law's operands: its
        settings, its state, the slide's direction, μ̂ (1,) and its outputs (4,), the last
        three read and written in place (the tick compiled whole calls it, then
        :meth:`after_tick`)."""
        return self._settings, self._state, self._toward, self._mu, self._out

    def after_tick(self) -> None:
        """After :func:`surface_tick`: μ̂'s update while the tool slides (F_t = μ F_n), the
        telemetry."""
        out = self._out
        mu_hat = self._mu[0]
        if out[O_SLIDING] and out[O_NORMAL_N] > self.gains.min_force_N:
            self._friction.update(float(out[O_NORMAL_N]), float(out[O_TANGENTIAL_N]))
            self._mu[0] = self._friction.theta
        n = self._state
        self._values = (float(n[0]), float(n[1]), float(n[2]), float(mu_hat),
                        float(out[O_FEEDFORWARD_N]))  # fmt: skip

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        n_joints = len(obs.q)
        gains, kw_qw = self._position.operands(ref, n_joints)
        c = self.core
        integ = c.integrator
        f, tau = np.empty(3), np.empty(n_joints)
        force_gains = np.array([c.k_ff, c.k_fp, c.k_fi, c.kv, c.integral_limit()])
        surface_tick(
            self._settings, self._state, self._toward, ref.t_s, ref.force_N,
            ref.force_direction_world, ref.x_world_m, ref.xd_world_m_s, self._mu, gains, kw_qw,
            obs.x_tool_world_m, obs.xd_tool_world_m_s, obs.q, obs.qd, obs.f_world_N,
            force_gains, integ.b, integ.a, integ.state, c.integral, f, tau, self._out,
        )  # fmt: skip
        self.after_tick()
        return Command(f, tau)

    def telemetry_values(self) -> Sequence[float]:
        return self._values
