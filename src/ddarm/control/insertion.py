"""Peg-in-hole insertion: the task a SCARA (Selective Compliance Assembly Robot Arm) was built
for, as the force-control laws of the thesis do it.

**Approach** (position control): the tool descends along the hole's axis n (the reference's
force direction) at ``approach_speed_m_per_s`` until the force along n reaches
``contact_force_N``: a guarded move, so that the peg meets the part slowly instead of winding up
an integral law's error in free space.

**Press** (force control, eq. 6.2): integral explicit force control along n at the reference's
force, taken over bumplessly (the integral preloaded with the contact's force), and across n a
compliant PD about the start: the lateral stiffness ``position.kp_N_per_m`` (x, y) is low, so
that the chamfer's reaction moves the peg to the hole instead of being held off by the arm
(accommodation by low stiffness; Whitney's lateral compliance). The wrist's joint PD is its
angular compliance.

**Search.** A peg that missed the chamfer stops on the part's face: no progress along n for
``search_wait_s`` while its tip is above the chamfer (``part_top_m`` along n, less the chamfer's
height). The law then presses with ``search_force_N`` and moves the lateral reference on an
Archimedean spiral about where it stopped, radius ``search_pitch_m`` per turn, along which it
moves at ``search_speed_m_per_s``, with the stiffer ``search_kp_N_per_m``; a drop along n of
``drop_m`` (the tip falling into the chamfer) ends it, the lateral reference held where the peg
is, the compliance and the force restored. Beyond ``search_radius_m`` it gives up (the outcome
"missed").

**In.** Once the tip is ``insertion_depth_m`` below the face the peg is in (the outcome
"inserted"), and the PD holds it there (position control again: it is not driven onto the
hole's floor).

**Jamming and wedging.** A peg that stops in the bore (slower than ``stall_speed_m_per_s`` for
``stall_time_s``, deeper than the chamfer) is classified from the measured force and moment by
Whitney's conditions (:mod:`ddarm.control.jamming`): wedged where λ = l/(μD) < 1, jammed where
the ratios lie on or beyond the jamming line, stalled otherwise. One that stops on the chamfer
(within :data:`BORE_MARGIN_M` of its foot) is "on_chamfer": its lateral stiffness holds it off
the hole against the chamfer's push. The law's telemetry logs the
phase, the depth, Whitney's ratios and the margin to the jamming line (with its μ), and the
spiral; the run's ``metrics.insertion`` reads them.

The law knows the part as an assembly program does: its face's height along n
(``part_top_m``, the coordinate x · (−n) of the face), the chamfer's height, the peg's
diameter and the nominal μ its classification assumes. It needs the force sensor's torque
channels (``sensors.moment``) to tell jamming; without them a stall is "stalled".
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import field

import numpy as np
from scipy.optimize import brentq

from ddarm.control import jamming
from ddarm.control.controller import Command, Mode, ReferenceSample
from ddarm.control.gains import check_positive, check_range, gains
from ddarm.control.hybrid import ExplicitForceController, ExplicitForceLaw, explicit_hybrid
from ddarm.control.position import PositionGains, PositionLaw, pd_law
from ddarm.sensing import Observation

#: The phases, as the telemetry's ``phase`` logs them.
APPROACH, PRESS, SEARCH, STALL, INSERTED = 0.0, 1.0, 2.0, 3.0, 4.0
#: The outcomes, as the telemetry's ``outcome`` logs them (0: none yet).
INSERTED_OUTCOME, MISSED, ON_CHAMFER = "inserted", "missed", "on_chamfer"
OUTCOME_CODES = {jamming.WEDGED: 1.0, jamming.JAMMED: 2.0, jamming.STALLED: 3.0, MISSED: 4.0,
                 INSERTED_OUTCOME: 5.0, ON_CHAMFER: 6.0}  # fmt: skip
#: About the mass the Cartesian force drives across the axis [kg] (the DD Arm II's m_A, 1.46 kg,
#: and the tool): what a lateral stiffness's critical damping is set for.
LATERAL_MASS_KG = 1.5
#: A stall this far [m] past the chamfer's foot or less is on the chamfer, not in the bore.
BORE_MARGIN_M = 0.0005


def _compliant() -> PositionGains:
    return PositionGains(kp_N_per_m=(50.0, 50.0, 2000.0), kd_Ns_per_m=(10.0, 10.0, 80.0))


@gains
class InsertionGains:
    """The force law along the hole's axis (K_fi [1/s], K_v [N·s/m]), the lateral compliance
    (``position``), the guarded approach, the spiral search and the stall's detection (see
    the module)."""

    k_fi: float = 15.0
    #: K_v: 100, not the thesis' 10, so that a peg that falls free down the bore goes at
    #: F / K_v = 0.1 m/s under 10 N, not 1 m/s
    kv_Ns_per_m: float = 100.0
    anti_windup_N: float | None = None
    #: the PD across the axis (its x, y stiffness: the lateral compliance) and the wrist's
    position: PositionGains = field(default_factory=_compliant)
    #: the lateral stiffness [N/m], in place of ``position``'s x and y (None: those), with the
    #: damping for ζ = 1 on the 1.5 kg the force drives; one number a map or a search can vary
    lateral_kp_N_per_m: float | None = None
    approach_speed_m_per_s: float = 0.02
    contact_force_N: float = 2.0
    #: the part: its face's height along the axis (x · (−n) there) [m], the chamfer's height
    #: below it [m], the peg's diameter [m] and the μ Whitney's conditions assume
    part_top_m: float = 0.25
    chamfer_height_m: float = 0.0025
    peg_diameter_m: float = 0.01
    friction: float = 0.3
    #: the depth below the face at which the peg is in [m]
    insertion_depth_m: float = 0.02
    search: bool = True
    search_wait_s: float = 0.2
    search_force_N: float = 5.0
    search_pitch_m: float = 0.0015
    search_speed_m_per_s: float = 0.01
    search_radius_m: float = 0.006
    search_kp_N_per_m: float = 3000.0
    drop_m: float = 0.0005
    stall_speed_m_per_s: float = 0.0005
    stall_time_s: float = 0.3

    def __post_init__(self) -> None:
        check_range("k_fi", self.k_fi, 1e-3, 1000.0)
        if self.lateral_kp_N_per_m is not None:
            check_range("lateral_kp_N_per_m", self.lateral_kp_N_per_m, 0.0, 1e5)
        check_range("kv_Ns_per_m", self.kv_Ns_per_m, 0.0, 1000.0)
        if self.anti_windup_N is not None:
            check_positive("anti_windup_N", self.anti_windup_N)
        check_range("approach_speed_m_per_s", self.approach_speed_m_per_s, 1e-4, 1.0)
        check_range("contact_force_N", self.contact_force_N, 0.01, 100.0)
        check_range("part_top_m", self.part_top_m, -10.0, 10.0)
        check_range("chamfer_height_m", self.chamfer_height_m, 0.0, 0.05)
        check_range("peg_diameter_m", self.peg_diameter_m, 1e-4, 0.1)
        check_range("friction", self.friction, 1e-3, 5.0)
        check_range("insertion_depth_m", self.insertion_depth_m, 1e-4, 1.0)
        check_range("search_wait_s", self.search_wait_s, 0.0, 100.0)
        check_range("search_force_N", self.search_force_N, 0.1, 200.0)
        check_range("search_pitch_m", self.search_pitch_m, 1e-5, 0.02)
        check_range("search_speed_m_per_s", self.search_speed_m_per_s, 1e-4, 0.5)
        check_range("search_radius_m", self.search_radius_m, 1e-4, 0.1)
        check_range("search_kp_N_per_m", self.search_kp_N_per_m, 0.0, 1e5)
        check_range("drop_m", self.drop_m, 1e-5, 0.05)
        check_range("stall_speed_m_per_s", self.stall_speed_m_per_s, 1e-6, 1.0)
        check_range("stall_time_s", self.stall_time_s, 0.0, 100.0)


class InsertionController(ExplicitForceController):
    """A guarded approach, integral force control along the hole's axis with a compliant PD
    across it, a spiral search where the peg misses the chamfer, and Whitney's classification of
    a stall (see the module)."""

    law = "insertion"
    description = (
        "peg-in-hole: guarded approach, integral force along the hole's axis, lateral "
        "compliance, spiral search, jamming and wedging told by Whitney's conditions"
    )
    Gains = InsertionGains
    gains: InsertionGains
    telemetry = (
        "phase",
        "outcome",
        "depth_m",
        "whitney_force_ratio",
        "whitney_moment_ratio",
        "whitney_lambda",
        "whitney_margin",
        "spiral_radius_m",
        "moment_x_Nm",
        "moment_y_Nm",
        "moment_z_Nm",
    )

    def _prepare(self) -> None:
        super()._prepare()
        g = self.gains
        if g.lateral_kp_N_per_m is not None:  # the one lateral stiffness, its damping ζ = 1
            k = g.lateral_kp_N_per_m
            kd = 2.0 * math.sqrt(k * LATERAL_MASS_KG)
            p = g.position
            self._position = PositionLaw(PositionGains(
                (k, k, p.kp_N_per_m[2]), (kd, kd, p.kd_Ns_per_m[2]), p.wrist_kp_Nm_per_rad,
                p.wrist_kd_Nms_per_rad,
            ))  # fmt: skip

    def setup(self) -> None:
        g = self.gains
        self.core = ExplicitForceLaw(0.0, 0.0, g.k_fi, g.kv_Ns_per_m, self.period_s,
                                     g.anti_windup_N)  # fmt: skip
        p = g.position
        stiff = (g.search_kp_N_per_m, g.search_kp_N_per_m, p.kp_N_per_m[2])
        # the search's lateral damping: critical on the mass the force drives
        kd = 2.0 * math.sqrt(g.search_kp_N_per_m * LATERAL_MASS_KG)
        damping = (kd, kd, p.kd_Ns_per_m[2])
        self._search_law = PositionLaw(PositionGains(stiff, damping, p.wrist_kp_Nm_per_rad,
                                                     p.wrist_kd_Nms_per_rad))  # fmt: skip
        self.reset()

    def reset(self) -> None:
        super().reset()
        self.phase = APPROACH
        self.mode = Mode.POSITION  # position while approaching, force from contact on
        self.outcome = ""
        self._x_hold: np.ndarray | None = None  # the lateral reference (3,)
        self._progress_at = math.nan  # the depth at the last progress, and its time
        self._progress_t = 0.0
        self._search_t0 = 0.0
        self._search_depth = 0.0
        self._values: tuple[float, ...] = (APPROACH, 0.0, 0.0) + (math.nan,) * 5 + (0.0,) * 3

    def _depth(self, x: np.ndarray, n: np.ndarray) -> float:
        """The tip's depth below the part's face along n [m]."""
        return float(x @ n) + self.gains.part_top_m

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        g = self.gains
        n = np.asarray(ref.force_direction_world, dtype=float)
        x = obs.x_tool_world_m
        f_n = float(obs.f_world_N @ n)
        depth = self._depth(x, n)
        t = obs.t_s
        if self._x_hold is None:
            self._x_hold = np.array(ref.x_world_m, dtype=float)
            self._progress_at, self._progress_t = depth, t
        if self.phase == APPROACH and f_n >= g.contact_force_N:
            self.phase, self.mode = PRESS, Mode.FORCE
            self._preload(f_n * n)
            self._progress_at, self._progress_t = depth, t
        if self.phase == APPROACH:  # down the axis at the approach speed
            assert self._x_hold is not None
            v = n * g.approach_speed_m_per_s
            self._telemetry(obs, depth, None)
            return self._pd(obs, ref, self._x_hold + v * t, v)
        ratios = self._ratios(obs, n, depth)  # once a tick: the stall's and the telemetry's
        self._watch(obs, n, depth, t, ratios)
        if self.phase == INSERTED:  # in: the PD holds the peg where it reached the depth
            assert self._x_hold is not None
            self._telemetry(obs, depth, None)
            return self._pd(obs, ref, self._x_hold, np.zeros(3))
        return self._press(obs, ref, n, depth, t, ratios)

    def _pd(self, obs: Observation, ref: ReferenceSample, x_ref: np.ndarray,
            xd_ref: np.ndarray) -> Command:  # fmt: skip
        """Position control on every axis toward ``x_ref`` moving at ``xd_ref``."""
        f, tau = np.empty(3), np.empty(len(obs.q))
        gains, kw_qw = self._position.operands(ref, len(obs.q))
        pd_law(gains, kw_qw, x_ref, obs.x_tool_world_m, xd_ref, obs.xd_tool_world_m_s, obs.q,
               obs.qd, f, tau)  # fmt: skip
        return Command(f, tau)

    def _ratios(self, obs: Observation, n: np.ndarray,
                depth: float) -> jamming.JammingRatios | None:  # fmt: skip
        """Whitney's ratios of the tick's measured force and moment with the tip in the bore
        (None above it, or without the torque channels)."""
        g = self.gains
        if obs.m_world_Nm is None or depth <= g.chamfer_height_m:
            return None
        return jamming.jamming_ratios(obs.f_world_N, obs.m_world_Nm, n, depth - g.chamfer_height_m,
                                      g.peg_diameter_m, g.friction)  # fmt: skip

    def _preload(self, f_world_N: np.ndarray) -> None:
        """The integral set so that the force law commands ``f_world_N`` at once (bumpless)."""
        c = self.core
        c.integral[:] = f_world_N / c.k_fi
        c.integrator.state[0, :] = c.integral

    def _watch(self, obs: Observation, n: np.ndarray, depth: float, t: float,
               ratios: jamming.JammingRatios | None) -> None:  # fmt: skip
        """Progress, the search's start and end, and the stall's classification."""
        g = self.gains
        if depth > self._progress_at + g.stall_speed_m_per_s * max(t - self._progress_t, 0.0):
            self._progress_at, self._progress_t = depth, t
            if self.phase == STALL:  # it moves again
                self.phase, self.outcome = PRESS, ""
        entrance = g.chamfer_height_m
        if self.phase == INSERTED:
            return
        if depth >= g.insertion_depth_m:
            self.phase, self.outcome, self.mode = INSERTED, INSERTED_OUTCOME, Mode.POSITION
            self._x_hold = np.array(obs.x_tool_world_m, dtype=float)
            return
        if self.phase == SEARCH:
            if depth > self._search_depth + g.drop_m:  # fell into the chamfer: found
                self.phase = PRESS
                self._x_hold = np.array(obs.x_tool_world_m, dtype=float)
                self._preload(g.search_force_N * n)
                self._progress_at, self._progress_t = depth, t
            elif self._spiral_radius(t) > g.search_radius_m:
                self.phase, self.outcome = STALL, MISSED
            return
        if self.phase != PRESS:
            return
        still_s = t - self._progress_t  # how long the tip has not gone deeper
        if depth < g.drop_m:  # on the face: the chamfer was missed
            if g.search and still_s >= g.search_wait_s:
                self.phase = SEARCH
                self._search_t0, self._search_depth = t, depth
                self._x_hold = np.array(obs.x_tool_world_m, dtype=float)
                self._preload(g.search_force_N * n)
            elif not g.search and still_s >= g.stall_time_s:
                self.phase, self.outcome = STALL, MISSED
        elif still_s >= g.stall_time_s:
            self.phase = STALL
            if depth < entrance + BORE_MARGIN_M:  # held off the bore on the chamfer
                self.outcome = ON_CHAMFER
            else:  # in the bore: why it stopped
                # why it stopped, by Whitney's conditions (without the torque channels: stalled)
                self.outcome = jamming.STALLED if ratios is None else jamming.classify(
                    ratios, g.friction)  # fmt: skip

    def _spiral_radius(self, t: float) -> float:
        """The spiral's radius [m] at ``t``: r = p θ / 2π at the angle θ whose arc from the
        centre, (p / 4π) (θ √(1 + θ²) + asinh θ), the search has run at its speed."""
        g = self.gains
        arc_m = g.search_speed_m_per_s * max(t - self._search_t0, 0.0)
        if arc_m <= 0.0:
            return 0.0
        scale = g.search_pitch_m / (4.0 * math.pi)

        def short(theta: float) -> float:
            return scale * (theta * math.sqrt(1.0 + theta * theta) + math.asinh(theta)) - arc_m

        top = math.sqrt(arc_m / scale) + 1.0  # the arc exceeds scale θ² there
        theta = brentq(short, 0.0, top, xtol=1e-12)
        return g.search_pitch_m * theta / (2.0 * math.pi)

    def _press(self, obs: Observation, ref: ReferenceSample, n: np.ndarray, depth: float,
               t: float, ratios: jamming.JammingRatios | None) -> Command:  # fmt: skip
        g = self.gains
        assert self._x_hold is not None
        x_ref = self._x_hold.copy()
        force = ref.force_N
        law = self._position
        radius = 0.0
        if self.phase == SEARCH:
            radius = self._spiral_radius(t)
            theta = 2.0 * math.pi * radius / g.search_pitch_m
            u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
            u /= np.linalg.norm(u)
            v = np.cross(n, u)
            x_ref = x_ref + radius * (math.cos(theta) * u + math.sin(theta) * v)
            force, law = g.search_force_N, self._search_law
        nj = len(obs.q)
        gains, kw_qw = law.operands(ref, nj)
        c = self.core
        integ = c.integrator
        f, tau = np.empty(3), np.empty(nj)
        explicit_hybrid(
            gains, kw_qw, x_ref, obs.x_tool_world_m, np.zeros(3), obs.xd_tool_world_m_s, obs.q,
            obs.qd, ref.force_axes, force, n, c.k_ff, c.k_fp, c.k_fi, c.kv, obs.f_world_N,
            integ.b, integ.a, integ.state, c.integral, c.integral_limit(), f, tau,
        )  # fmt: skip
        self._telemetry(obs, depth, ratios, radius)
        return Command(f, tau)

    def _telemetry(self, obs: Observation, depth: float, ratios: jamming.JammingRatios | None,
                   radius: float = 0.0) -> None:  # fmt: skip
        m = obs.m_world_Nm if obs.m_world_Nm is not None else (math.nan,) * 3
        r = ratios
        self._values = (
            self.phase, OUTCOME_CODES.get(self.outcome, 0.0), depth,
            r.f if r else math.nan, r.m if r else math.nan, r.lam if r else math.nan,
            r.jam_margin(self.gains.friction) if r else math.nan, radius,
            float(m[0]), float(m[1]), float(m[2]),
        )  # fmt: skip

    def telemetry_values(self) -> Sequence[float]:
        return self._values
