"""Motion along surfaces rendered by MuJoCo's own contact (``ddarm reproduce contact``): the
calibration against the thesis' slide surface, the force loop's limits, friction and its
creep, and the tasks of §8.3's future work (friction compensation, inertial readings) with
sliding, an unknown incline, an unknown contour and a step edge.

The claims' figures are ``contact.N``; their plots are written by :func:`contact_figures`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ddarm.reproduce.claims import Claim, ClaimSet, overlaid, run_cached
from ddarm.results.runlog import RunLog
from ddarm.run.models import sampled_loop
from ddarm.studies.identify import identify_tap

CLAIMS = ClaimSet()

#: The three surfaces of the calibration: the thesis' soft one, a softer and a stiffer one.
CALIBRATION = ((13000.0, 26.3), (5000.0, 10.0), (30000.0, 60.0))
#: The tilt of the incline [deg] and its normal into the surface (the plane turned about y).
TILT_DEG = 20.0
TILTED_NORMAL = (-float(np.sin(np.radians(TILT_DEG))), 0.0, -float(np.cos(np.radians(TILT_DEG))))
#: The 20 N hold of the limit claims (as chapter 3's maps: 2.5 s from rest).
HOLD = ("duration_s=2.5", "reference.force.segments=[{start_s=0.0, force_N=20.0}]")
#: (law, scenario, gain key, two gains bracketing the simulated limit) on each surface
LIMIT_CASES: dict[str, tuple[tuple[str, str, str, tuple[float, float]], ...]] = {
    "plane": (
        ("proportional", "ch6_fig6_1_proportional", "controller.gains.k_fp", (0.5, 0.55)),
        ("integral", "ch6_fig6_2_integral", "controller.gains.k_fi", (28.0, 30.0)),
    ),
    "tilted": (("integral", "ch6_fig6_2_integral", "controller.gains.k_fi", (26.0, 28.0)),),
}
SURFACES = {
    "plane": ("plant.environment=contact_plane",),
    "tilted": (
        "plant.environment=contact_plane",
        f"plant.environment_params.tilt_deg={TILT_DEG}",
        f"reference.force.direction=[{', '.join(repr(c) for c in TILTED_NORMAL)}]",
    ),
}
#: Where the step rises (contact_step: 5 mm, rising along -x).
STEP_EDGE_X_M = 0.3
#: The creep probe: the open-loop 20 N press, a tangential push on the tool for 1.5 s.
CREEP_LOADS_N = (1.5, 3.0, 4.5)
MU = 0.3


def _surface(k: float, c: float) -> tuple[str, str]:
    return (
        f"plant.environment_params.stiffness_N_per_m={k}",
        f"plant.environment_params.damping_Ns_per_m={c}",
    )


def sliding(log: RunLog) -> dict[str, Any]:
    """A run's ``metrics.sliding``."""
    out: dict[str, Any] = log.metrics["sliding"]
    return out


@CLAIMS.claim("contact_calibration", "contact.1")
def contact_calibration() -> Claim:
    """The tap test on the contact-rendered plane rings within 3 % in ω and 15 % in σ of the
    slide-joint soft surface's at three k and c (what differs is the slide surface's own
    0.04 kg; eq. 2.32 puts that at +1.2 % and +2.6 %)."""
    parts, ok = [], True
    for k, c in CALIBRATION:
        slide = identify_tap(run_cached("ch2_tap_test", *_surface(k, c)))
        plane = identify_tap(run_cached("contact_tap_plane", *_surface(k, c)))
        dw = plane.omega_rad_s / slide.omega_rad_s - 1
        ds = plane.sigma_per_s / slide.sigma_per_s - 1
        ok = ok and abs(dw) < 0.03 and abs(ds) < 0.15
        parts.append(
            f"k {k:g}, c {c:g}: slide ω {slide.omega_rad_s:.2f} σ {slide.sigma_per_s:.2f}, "
            f"plane ω {plane.omega_rad_s:.2f} σ {plane.sigma_per_s:.2f} ({dw:+.1%}, {ds:+.1%})"
        )
    return Claim(
        "contact.1",
        "MuJoCo's contact calibrated to N/m: the plane taps as the slide surface does",
        "the soft surface's tap (§2.7.4): ω ≈ 90 rad/s; within 3 % in ω, 15 % in σ",
        "; ".join(parts),
        ok,
    )


def _simulated_limit(scenario: str, key: str, gains: tuple[float, float], sets: tuple[str, ...]
                     ) -> float:  # fmt: skip
    """Where the 20 N hold's growth rate crosses zero between two gains (linear)."""
    g0, g1 = gains
    s0, s1 = (
        run_cached(scenario, *sets, *HOLD, f"{key}={g}").metrics["force_growth_rate_per_s"]
        for g in gains
    )
    if s0 is None or s1 is None:
        raise ValueError(f"no growth rate at {key} = {g0:g} or {g1:g}: the hold did not ring")
    return float(g0 - s0 * (g1 - g0) / (s1 - s0))


def _limit_claim(surface: str, bound: float, figure: str, claim: str, thesis: str) -> Claim:
    parts, ok = [], True
    sets = SURFACES[surface]
    for law, scenario, key, gains in LIMIT_CASES[surface]:
        model = sampled_loop(scenario, overlaid(*sets, *HOLD)).stability_limit_gain(law)
        sim = _simulated_limit(scenario, key, gains, sets)
        if model is None:
            ok = False
            parts.append(f"{law}: sampled-data none, simulated {sim:.4g}")
            continue
        ok = ok and abs(model - sim) <= bound * sim
        parts.append(f"{law}: sampled-data {model:.4g}, simulated {sim:.4g} "
                     f"({(model - sim) / sim:+.1%})")  # fmt: skip
    return Claim(figure, claim, thesis, "; ".join(parts), ok)


@CLAIMS.claim("contact_sampled_limit", "contact.2")
def contact_sampled_limit() -> Claim:
    """On the contact-rendered plane (k_e, c_e read back from its contact pair, m_B the tool
    alone), the sampled-data model's P and I limits are within 5 % of the simulated ones."""
    return _limit_claim(
        "plane", 0.05, "contact.2",
        "the sampled-data model predicts the contact-rendered plane's limits within 5 %",
        "as on the slide surface (claims p_sampled_limit, i_sampled_limit)",
    )  # fmt: skip


@CLAIMS.claim("contact_tilted_limit", "contact.2")
def contact_tilted_limit() -> Claim:
    """On the plane tilted 20°, pressed along its normal, the force loop runs through the planar
    joints too: the sampled-data model, with the mass along the normal from the arm's inertia
    (as for the Panda), predicts the K_fi limit within 10 % of the simulated one."""
    return _limit_claim(
        "tilted", 0.10, "contact.2",
        "a 20° plane: the K_fi limit with the mass along the normal, within 10 %",
        "the issue's claim: the planar joints are heavier and coupled",
    )  # fmt: skip


def creep(load_N: float) -> tuple[float, float, float]:
    """The creep probe at a tangential push of ``load_N`` on the tool: (the tool's mean slip
    velocity [m/s], the friction force [N], the normal force [N]) over its last second."""
    push = (f"disturbances=[{{body='tool', start_s=1.0, duration_s=1.5, "
            f"force_N=[{load_N}, 0.0, 0.0]}}]")  # fmt: skip
    friction = f"plant.environment_params.friction={MU}"
    log = run_cached("contact_tap_plane", "duration_s=2.5", friction, push)
    a = log.arrays
    t = a["t_s"]
    s = (t > 1.5) & (t < 2.45)
    f = a["force_meas_world_N"][s]
    return (
        float(a["xd_tool_world_m_s"][s, 0].mean()),
        float(-f[:, 0].mean()),
        float(-f[:, 2].mean()),
    )


@CLAIMS.claim("contact_friction", "contact.3")
def contact_friction() -> Claim:
    """Coulomb friction on the pair: below μ F_n the tool creeps (MuJoCo's soft friction) at
    under 1 mm/s per newton, in proportion to the load; sliding (contact_slide), the ratio
    F_t/F_n the force sensor measures is μ within 10 %."""
    rows = [creep(load) for load in CREEP_LOADS_N]
    slopes = [v / f for v, f, _ in rows]
    ratio = sliding(run_cached("contact_slide"))["friction_ratio"]
    ok = (
        all(0 < s < 1e-3 for s in slopes)
        and all(f < MU * fn for _, f, fn in rows)
        and ratio is not None
        and abs(ratio / MU - 1) < 0.10
    )
    shown = "; ".join(f"{f:.2f} N of {MU * fn:.2f}: {1e3 * v:.3f} mm/s" for v, f, fn in rows)
    return Claim(
        "contact.3",
        "friction: creep below the cone, μ while sliding",
        f"Coulomb μ = {MU}; creep measured (MuJoCo's soft contact)",
        f"creep {shown} ({1e3 * float(np.mean(slopes)):.3f} mm/s per N); sliding F_t/F_n "
        f"{ratio:.4f}",
        ok,
    )


@CLAIMS.claim("contact_slide", "contact.4")
def contact_slide() -> Claim:
    """Holding 20 N while moving 0.3 m along the plane at 0.1 m/s (μ = 0.3): normal-force RMS
    error ≤ 1 N, no contact loss, the friction ratio within 10 % of μ; the lag reported."""
    m = sliding(run_cached("contact_slide"))
    ok = (
        m["normal_force_rms_error_N"] is not None
        and m["normal_force_rms_error_N"] <= 1.0
        and m["contact_losses"] == 0
        and abs(m["friction_ratio"] / MU - 1) < 0.10
    )
    return Claim(
        "contact.4", "sliding on a plane at 20 N", "RMS ≤ 1 N, no loss, F_t/F_n within 10 % of μ",
        f"RMS {m['normal_force_rms_error_N']:.3f} N, {m['contact_losses']} losses, F_t/F_n "
        f"{m['friction_ratio']:.4f}, lag {1e3 * m['tangential_lag_m']:.2f} mm",
        ok,
    )  # fmt: skip


@CLAIMS.claim("contact_slide_compensated", "contact.5")
def contact_slide_compensated() -> Claim:
    """§8.3, friction compensation: μ estimated online (RLS) and its force fed forward; the lag
    is at most 25 % of the uncompensated run's and μ̂ is within 10 % of μ."""
    plain = sliding(run_cached("contact_slide"))["tangential_lag_m"]
    log = run_cached("contact_slide_compensated")
    lag = sliding(log)["tangential_lag_m"]
    mu_hat = float(log.arrays["law_friction_estimate"][-1])
    ok = abs(lag) <= 0.25 * abs(plain) and abs(mu_hat / MU - 1) < 0.10
    return Claim(
        "contact.5", "friction compensation: μ̂ by RLS, fed forward",
        "§8.3: compensation for friction during motion along a surface",
        f"lag {1e3 * lag:.2f} mm against {1e3 * plain:.2f} mm uncompensated "
        f"({lag / plain:.0%}); μ̂ {mu_hat:.4f}",
        ok,
    )  # fmt: skip


def _steady_along_true_normal(log: RunLog, normal: tuple[float, float, float]) -> float:
    """The mean true force along ``normal`` over the last second of the slide."""
    a = log.arrays
    t = a["t_s"]
    moving = np.linalg.norm(a["xd_tool_world_m_s"], axis=1) > 0.01
    end = t[moving][-1]
    s = moving & (t > end - 1.0)
    return float((a["force_true_world_N"][s] @ np.array(normal)).mean())


@CLAIMS.claim("contact_incline", "contact.6")
def contact_incline() -> Claim:
    """An unknown 20° plane: the normal estimate (friction's tilt removed with the direction of
    motion) is within 3° at steady state, and the steady force along the true normal within
    1 N of 20 N."""
    log = run_cached("contact_incline")
    m = sliding(log)
    force = _steady_along_true_normal(log, TILTED_NORMAL)
    angle = m["normal_angle_error_deg"]
    ok = angle is not None and angle <= 3.0 and abs(force - 20.0) <= 1.0
    return Claim(
        "contact.6", "an unknown incline: the normal estimated from the force",
        "within 3°, the force along the true normal within 1 N of 20 N",
        f"normal {angle:.2f}° off; {force:.3f} N along the true normal; "
        f"{m['contact_losses']} losses",
        ok,
    )  # fmt: skip


@CLAIMS.claim("contact_contour_cylinder", "contact.7")
def contact_contour_cylinder() -> Claim:
    """An unknown contour: the cylinder (R = 0.1 m) followed over 90° of arc at 0.05 m/s,
    normal-force RMS error ≤ 2 N and no contact loss."""
    log = run_cached("contact_contour_cylinder")
    m = sliding(log)
    arc = _arc_deg(log)
    ok = (
        m["normal_force_rms_error_N"] is not None
        and m["normal_force_rms_error_N"] <= 2.0
        and m["contact_losses"] == 0
        and arc >= 88.0
    )
    return Claim(
        "contact.7", "an unknown contour: 90° of a cylinder",
        "RMS ≤ 2 N, no contact loss",
        f"{arc:.1f}° of arc; RMS {m['normal_force_rms_error_N']:.3f} N, "
        f"{m['contact_losses']} losses; normal estimate {m['normal_angle_error_deg']:.2f}° off",
        ok,
    )  # fmt: skip


#: The contour's cylinder: its axis (along y) at x = 0.4 m, z = 0.2 m; the tool tip's sphere
#: (10 mm, its centre 10 mm above the tool_tip site on the vertical tool) rolls round it.
CYLINDER_AXIS_XZ_M = (0.4, 0.2)
CYLINDER_RADIUS_M = 0.1
TIP_RADIUS_M = 0.01


def _arc_deg(log: RunLog) -> float:
    """How far round the cylinder's axis the tool went [deg], from its top line: the angle
    of the tip sphere's centre about the axis at the end."""
    centre = log.arrays["x_tool_world_m"][-1] + np.array([0.0, 0.0, TIP_RADIUS_M])
    ax, az = CYLINDER_AXIS_XZ_M
    return float(np.degrees(np.arctan2(ax - centre[0], centre[2] - az)))


@CLAIMS.claim("contact_step", "contact.8")
def contact_step() -> Claim:
    """A 5 mm step edge met at 0.05 m/s: how the hold passes it (the force peak and the recovery
    time); it passes when the tool ends on the upper face, in contact, with the force back
    within 1 N of 20 N."""
    log = run_cached("contact_step")
    m = sliding(log)
    a = log.arrays
    x = a["x_tool_world_m"]
    before = (a["t_s"] > 0.3) & (x[:, 0] > STEP_EDGE_X_M + 0.02)  # pressed on the lower face
    rise = float(x[-30:, 2].mean() - x[before, 2].mean())
    final = float(-a["force_true_world_N"][-30:, 2].mean())
    ok = (
        log.error is None
        and m["contact_losses"] == 0
        and abs(rise - 0.005) < 0.0005
        and abs(final - 20) < 1
    )
    return Claim(
        "contact.8", "a step edge: the peak and the recovery",
        "reported (no thesis value)",
        f"peak {m['normal_force_peak_N']:.1f} N, recovered in "
        f"{m['normal_force_recovery_s']:.2f} s; risen {1e3 * rise:.2f} mm; "
        f"{final:.2f} N at the end; {m['contact_losses']} losses",
        ok,
    )  # fmt: skip


@CLAIMS.claim("contact_fast_approach", "contact.9")
def contact_fast_approach() -> Claim:
    """§8.3, inertial readings: a fast free-space move (25 m/s²) reads the tool's 0.1 kg as
    2.5 N, over the supervisor's 2 N threshold. Uncompensated it trips a false contact switch;
    compensated (tool mass × the accelerometer's or the model's acceleration) it does not, and
    the free-space residual is ≤ 0.3 N RMS."""
    parts, ok = [], True
    for comp in ("none", "accelerometer", "model"):
        log = run_cached("contact_fast_approach", f'sensors.inertial_compensation="{comp}"')
        a = log.arrays
        t = a["t_s"]
        moving = (t > 0.2) & (t < 0.8)
        rms = float(np.sqrt(np.mean(a["force_meas_N"][moving] ** 2)))
        tripped = any(w["to"] == "impact" for w in log.switches)
        ok = ok and (tripped if comp == "none" else not tripped and rms <= 0.3)
        parts.append(f"{comp}: {'a false switch' if tripped else 'no switch'}, {rms:.3f} N RMS")
    return Claim(
        "contact.9", "inertial readings: compensated, no false contact",
        "§8.3: correct interpretation of inertial force readings without contact",
        "; ".join(parts), ok,
    )  # fmt: skip


def contact_figures(out_dir: Path) -> list[Path]:
    """The contact claims' figures (:mod:`ddarm.viz.contact_plots`): the force along the path,
    the friction ratio and the lag (slide, compensated), the normal estimate's error
    (incline), the contour's path over the cylinder, the force through the step."""
    from ddarm.viz import contact_plots as plots  # lazy: defers matplotlib

    slides = [
        ("uncompensated", run_cached("contact_slide").arrays),
        ("friction fed forward", run_cached("contact_slide_compensated").arrays),
    ]
    incline = run_cached("contact_incline").arrays
    contour = run_cached("contact_contour_cylinder").arrays
    step = run_cached("contact_step").arrays
    return [
        plots.slide_figure(slides, MU, out_dir / "contact_4_5_slide.png"),
        plots.normal_error_figure(
            incline, TILTED_NORMAL, TILT_DEG, out_dir / "contact_6_incline.png"
        ),
        plots.contour_figure(
            contour,
            CYLINDER_AXIS_XZ_M,
            CYLINDER_RADIUS_M,
            TIP_RADIUS_M,
            out_dir / "contact_7_contour.png",
        ),
        plots.step_figure(step, STEP_EDGE_X_M, out_dir / "contact_8_step.png"),
    ]
