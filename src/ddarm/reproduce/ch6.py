"""Chapter 6: the experiments on the DD Arm II, reproduced on the simulated arm.

Where the simulation disagrees with the thesis, the claim states what the thesis says and
checks what the simulation does; the documentation (docs/guide/sweeps.md and
docs/guide/analysis.md) explains the difference.
"""

from __future__ import annotations

import itertools

import numpy as np

from ddarm.reproduce.claims import Claim, ClaimSet, run_cached
from ddarm.results.runlog import RunLog

#: This chapter's claims, in order (ddarm.reproduce lists the chapter modules).
CLAIMS = ClaimSet()

P = "ch6_fig6_1_proportional"
I = "ch6_fig6_2_integral"  # noqa: E741
HZ = 1.0 / (2.0 * np.pi)


def _seg(log: RunLog, i: int) -> dict:
    return log.metrics["segments"][i]


def _contacts(log: RunLog) -> list[tuple[float, float]]:
    """(start time, peak true force) of each contact interval."""
    a = log.arrays
    c, t, f = a["in_contact"], a["t_s"], a["force_true_N"]
    edges = np.flatnonzero(np.diff(c.astype(np.int8))) + 1
    bounds = np.r_[0, edges, len(c)]
    return [(float(t[s]), float(f[s:e].max())) for s, e in itertools.pairwise(bounds) if c[s]]


def _kfp(k: float, *more: str) -> RunLog:
    return run_cached(P, f"controller.gains.k_fp={k}", *more)


@CLAIMS.claim("p_type0", "6.1")
def p_type0() -> Claim:
    """Type 0: a steady error on the 20 N step that shrinks as K_fp grows (default plant); the
    unity feedforward cancels it on the ideal plant; the ramp error grows."""
    gains = (-0.75, 0.0, 0.25, 0.5)
    errs = [_seg(_kfp(k), 1)["steady_error_N"] for k in gains]
    ideal = _seg(_kfp(0.0, "plant.ideal=true"), 1)["steady_error_N"]
    a = _kfp(0.25).arrays
    t, e = a["t_s"], a["force_ref_N"] - a["force_meas_N"]
    ramp_start = e[(t >= 4.2) & (t < 4.5)].mean()
    ramp_end = e[(t >= 5.7) & (t < 6.0)].mean()
    ok = all(x > y for x, y in itertools.pairwise(errs)) and errs[-1] > 0.3 and abs(ideal) < 0.2
    ok = ok and ramp_end > ramp_start + 0.1
    return Claim(
        "6.1",
        "P with feedforward is Type 0: finite step error shrinking with K_fp, growing ramp error",
        "finite steady error, smaller for larger K_fp; ramp error grows",
        f"20 N step error {', '.join(f'{x:.2f}' for x in errs)} N at K_fp {gains}; "
        f"ideal plant K_fp 0: {ideal:.2f} N; ramp error {ramp_start:.2f} → {ramp_end:.2f} N",
        ok,
    )


@CLAIMS.claim("p_oscillation", "6.1")
def p_oscillation() -> Claim:
    """After the step the force rings at the environment's natural frequency, ~15 Hz
    (asserted 12-16 Hz at K_fp = 0 and 0.25). At K_fp = 0.5, next to the simulated
    stability limit, the ring rises to about 16.4 Hz; that value is reported, not asserted."""
    freqs = {k: _kfp(k).metrics["dominant_freq_rad_s"] for k in (0.0, 0.25, 0.5)}
    hz = {k: float("nan") if w is None else w * HZ for k, w in freqs.items()}  # None: no ring
    ok = all(12.0 <= hz[k] <= 16.0 for k in (0.0, 0.25))
    return Claim(
        "6.1",
        "oscillation after the step near the environment frequency (12-16 Hz)",
        "≈ 15 Hz",
        ", ".join(
            ("no ring to fit" if freqs[k] is None else f"{f:.1f} Hz") + f" (K_fp {k})"
            for k, f in hz.items()
        ),
        ok,
    )


@CLAIMS.claim("p_stability", "6.1")
def p_stability() -> Claim:
    """Stable at K_fp = 0.5, unstable by 1.3 (thesis: unstable at ≈ 1; model: 1.2)."""
    s05, s13 = _kfp(0.5).metrics["stable"], _kfp(1.3).metrics["stable"]
    return Claim(
        "6.1",
        "P stable at K_fp = 0.5, unstable by K_fp = 1.3",
        "unstable at K_fp ≈ 1 (model: gain margin 1.2)",
        f"K_fp 0.5 stable={s05}, K_fp 1.3 stable={s13}",
        bool(s05 and not s13),
    )


def _stability_scan(run, grid: np.ndarray) -> tuple[float | None, float | None]:  # type: ignore[no-untyped-def]
    """Walk ``grid`` upward: (last stable gain, first unstable gain), None where none."""
    last = None
    for k in grid:
        if not run(float(k)).metrics["stable"]:
            return last, float(k)
        last = float(k)
    return last, None


def p_limit(n: int) -> float:
    """The largest stable K_fp on a 0.05 grid from 0.5 to 1.0 with an n-cycle velocity window."""
    window = f"sensors.velocity_cycles=[{n},{n},{n},3,3,3]"
    last, _ = _stability_scan(lambda k: _kfp(k, window), np.round(np.arange(0.5, 1.0001, 0.05), 2))
    return 0.0 if last is None else last


@CLAIMS.claim("velocity_window", "§6.7.1")
def velocity_window() -> Claim:
    """The P stability limit for velocity windows n = 1, 3, 5 (§6.7.1: lag moves the limit).

    The thesis' arm went unstable near K_fp = 1 and its continuous model at 1.2; the
    simulated loop adds the 300 Hz hold, the 400 Hz sample age and the window's lag, and
    loses stability between 0.5 and 0.75 for every window."""
    limits = {n: p_limit(n) for n in (1, 3, 5)}
    ok = all(0.5 <= v < 0.75 for v in limits.values()) and limits[5] <= limits[1]
    return Claim(
        "§6.7.1",
        "largest stable K_fp for velocity windows n = 1, 3, 5",
        "≈ 1 on the arm (n = 5); 1.2 in the continuous model",
        ", ".join(f"n={n}: {v:.2f}" for n, v in limits.items()),
        ok,
    )


def _kfi(k: float, *more: str) -> RunLog:
    return run_cached(I, f"controller.gains.k_fi={k}", *more)


@CLAIMS.claim("i_type1", "6.2")
def i_type1() -> Claim:
    """Integral control, K_fi = 15: no step error (< 2 %), a constant ramp error ≈ rate/K_fi."""
    log = _kfi(15.0)
    step_err = _seg(log, 1)["steady_error_N"]
    a = log.arrays
    t, e = a["t_s"], a["force_ref_N"] - a["force_meas_N"]
    early = e[(t >= 4.8) & (t < 5.1)].mean()
    late = e[(t >= 5.7) & (t < 6.0)].mean()
    expected = 5.0 / 15.0
    ok = abs(step_err) < 0.4 and abs(late - early) < 0.1 and abs(late - expected) < 0.2 * expected
    return Claim(
        "6.2",
        "integral control is Type 1: zero step error, constant ramp error",
        "zero steady error on the step, constant error on the ramp",
        f"step error {step_err:.3f} N; ramp error {early:.3f} → {late:.3f} N "
        f"(rate/K_fi = {expected:.3f})",
        ok,
    )


@CLAIMS.claim("i_stability", "6.2")
def i_stability() -> Claim:
    """The integral stability limit lies between K_fi = 25 and 40 (model ≈ 28, arm high 30s)."""
    _, limit = _stability_scan(_kfi, np.arange(25.0, 40.01, 1.0))
    ok = limit is not None and 25.0 < limit <= 40.0
    return Claim(
        "6.2",
        "integral control goes unstable between K_fi = 25 and 40",
        "model ≈ 28 (gain margin 28); real arm in the upper thirties",
        f"first unstable K_fi on a 1.0 grid: {limit}",
        ok,
    )


@CLAIMS.claim("pd_vs_p", "6.3")
def pd_vs_p() -> Claim:
    """PD (K_fp 0.5, K_fd 0.01, a 10) against P at the same K_fp.

    The thesis found PD no better than P. Here P at K_fp = 0.5 is already near the simulated
    stability limit (0.5-0.75) and rings, while the filter's lag keeps PD calm: PD's error is
    smaller. Both are Type 0 with the same steady error, which is what the check asserts."""
    pd, p = run_cached("ch6_fig6_3_pd"), _kfp(0.5)
    e_pd, e_p = _seg(pd, 1)["steady_error_N"], _seg(p, 1)["steady_error_N"]
    r_pd, r_p = _seg(pd, 1)["rms_error_N"], _seg(p, 1)["rms_error_N"]
    return Claim(
        "6.3",
        "PD with a filtered force is Type 0 like P at the same K_fp",
        "PD not better than P; filtered-force lag turns gains into their opposites",
        f"20 N step: steady error PD {e_pd:.2f} / P {e_p:.2f} N; "
        f"RMS error PD {r_pd:.2f} / P {r_p:.2f} N",
        bool(pd.metrics["stable"] and abs(e_pd - e_p) < 0.3),
    )


LOW_PASS = {15: (33.0, 100.0, 300.0), 45: (300.0, 500.0, 1500.0), 180: (1200.0, 3600.0, 7200.0)}


@CLAIMS.claim("low_pass", "6.7")
def low_pass() -> Claim:
    """Second-order low-pass: the best (lowest mean RMS error) stable response, and the
    unstable corner (a = 180, K_fp = 7200).

    The thesis judged a = 45 best (Fig. 6.7e), by eye: fast without oscillation. By RMS error
    the simulation ranks a = 180 with K_fp = 3600 first (a = 45, K_fp = 1500 second); the
    check asserts what the simulation does."""
    best: tuple[float, int, float] | None = None
    rows = []
    for a, gains in LOW_PASS.items():
        for k in gains:
            log = run_cached(f"ch6_fig6_7_low_pass_a{a}", f"controller.gains.k_fp={k}")
            rms = float(np.mean([s["rms_error_N"] for s in log.metrics["segments"]]))
            rows.append(f"a={a} K={k:g}: {'stable' if log.metrics['stable'] else 'unstable'}")
            if log.metrics["stable"] and (best is None or rms < best[0]):
                best = (rms, a, k)
    assert best is not None
    unstable_high = not run_cached(
        "ch6_fig6_7_low_pass_a180", "controller.gains.k_fp=7200.0"
    ).metrics["stable"]
    return Claim(
        "6.7",
        "low-pass force control: the best response and the unstable corner",
        "best response at a = 45 (Fig. 6.7e)",
        f"best stable: a = {best[1]}, K_fp = {best[2]:g} (mean RMS {best[0]:.2f} N); "
        f"a = 180, K_fp = 7200 unstable: {unstable_high}",
        bool(unstable_high and (best[1], best[2]) == (180, 3600.0)),
    )


@CLAIMS.claim("impedance_is_p", "6.8, 6.9")
def impedance_is_p() -> Claim:
    """Impedance control with Λ M⁻¹ = 1 + K_fp tracks like P control (eq. 6.6): RMS
    difference within 10 % of the 10 N step, with and without dynamics compensation, for
    mass ratios 0.25 … 1.25 (1.5 is at the stability limit of both)."""
    worst = 0.0
    for r in (0.25, 0.5, 0.75, 1.0, 1.25):
        p = _kfp(r - 1.0).arrays["force_meas_N"]
        imp = run_cached("ch6_fig6_8_impedance", f"controller.gains.mass_ratio={r}")
        dyn = run_cached(
            "ch6_fig6_9_impedance_dynamics", f"controller.gains.target_mass_kg={1.56 / r}"
        )
        for log in (imp, dyn):
            worst = max(worst, float(np.sqrt(np.mean((log.arrays["force_meas_N"] - p) ** 2))))
    return Claim(
        "6.8, 6.9",
        "impedance control responds like P control with K_fp = Λ M⁻¹ − 1",
        "impedance is P control in disguise (eq. 6.6)",
        f"largest RMS difference over mass ratios 0.25-1.25, both forms: {worst:.2f} N",
        worst < 1.0,
    )


def _impact(scenario: str, key: str, value: float) -> RunLog:
    return run_cached(scenario, f"{key}={value}")


@CLAIMS.claim("integral_impact", "6.10")
def integral_impact() -> Claim:
    """Integral control at impact (K_fi 7.5): jumps away, strikes harder the second time,
    settles; a larger gain (15) never settles."""
    key = "controller.gains.contact_gains.k_fi"
    low, high = (_impact("ch6_fig6_10_integral_impact", key, k) for k in (7.5, 15.0))
    strikes = _contacts(low)
    f_end = low.arrays["force_true_N"][low.arrays["t_s"] > 2.5]
    settled = abs(f_end.mean() - 20.0) < 1.0 and np.ptp(f_end) < 2.0
    g_end = high.arrays["force_true_N"][high.arrays["t_s"] > 2.5]
    never = np.ptp(g_end) > 20.0
    ok = len(strikes) >= 2 and strikes[1][1] > strikes[0][1] and settled and never
    return Claim(
        "6.10",
        "integral control at impact bounces, strikes harder the second time, settles",
        "K_fi = 7.5 bounces and settles; larger K_fi never settled",
        f"K_fi 7.5: {low.metrics['contact_losses']} losses, strikes "
        f"{strikes[0][1]:.0f} then {strikes[1][1]:.0f} N, settled={settled}; "
        f"K_fi 15 settles={not never}",
        bool(ok),
    )


@CLAIMS.claim("proportional_impact", "6.11")
def proportional_impact() -> Claim:
    """P with feedforward at impact: negative gains keep contact, positive ones bounce; the
    impact peak is of the thesis' order (≈ 90 N) and grows slightly as K_fp → −1."""
    key = "controller.gains.contact_gains.k_fp"
    runs = {k: _impact("ch6_fig6_11_proportional_impact", key, k) for k in (-1.0, -0.75, 0.0, 0.75)}
    peaks = {k: r.metrics["peak_impact_force_N"] for k, r in runs.items()}
    ok = (
        runs[-0.75].metrics["contact_losses"] == 0
        and runs[0.75].metrics["contact_losses"] >= 5
        and 45.0 <= peaks[-0.75] <= 180.0
        and peaks[-1.0] > peaks[-0.75] > peaks[0.0]
    )
    return Claim(
        "6.11",
        "negative K_fp keeps contact at impact; +0.75 bounces; peak ≈ 90 N, growing as K_fp → −1",
        "impact ≈ 90 N at 75 cm/s; best K_fp ≈ −0.75",
        f"losses: K_fp −0.75 {runs[-0.75].metrics['contact_losses']}, +0.75 "
        f"{runs[0.75].metrics['contact_losses']}; peaks −1/−0.75/0: "
        f"{peaks[-1.0]:.0f}/{peaks[-0.75]:.0f}/{peaks[0.0]:.0f} N",
        bool(ok),
    )


@CLAIMS.claim("impedance_impact", "6.12")
def impedance_impact() -> Claim:
    """Impedance at impact: mass ratio 0.25 behaves like K_fp −0.75 (keeps contact), 1.75 like
    +0.75 (bounces)."""
    key = "controller.gains.contact_gains.mass_ratio"
    low, high = (_impact("ch6_fig6_12_impedance_impact", key, r) for r in (0.25, 1.75))
    ok = low.metrics["contact_losses"] == 0 and high.metrics["contact_losses"] >= 3
    return Claim(
        "6.12",
        "impedance mass ratio 0.25 keeps contact at impact, 1.75 bounces",
        "ratios 0.25 / 1 / 1.75 ≈ K_fp −0.75 / 0 / 0.75; best Λ M⁻¹ ≈ 0.25",
        f"contact losses: ratio 0.25 {low.metrics['contact_losses']}, "
        f"1.75 {high.metrics['contact_losses']}",
        bool(ok),
    )


@CLAIMS.claim("transition", "6.13")
def transition() -> Claim:
    """Impact control, 0.15 s blend, integral control: no contact loss, 20 ± 1 N within 1 s."""
    log = run_cached("ch6_fig6_13_impact_transition")
    a = log.arrays
    t0 = log.metrics["first_contact_s"]
    late = a["force_true_N"][a["t_s"] >= t0 + 1.0]
    ok = log.metrics["contact_losses"] == 0 and bool(np.all(np.abs(late - 20.0) <= 1.0))
    modes = [w["to"] for w in log.switches]
    return Claim(
        "6.13",
        "impact control blended into integral control keeps contact and settles at 20 N",
        "smooth transition, no bounce",
        f"contact losses {log.metrics['contact_losses']}; "
        f"peak {log.metrics['peak_impact_force_N']:.0f} N; "
        f"|f − 20| ≤ 1 N from 1 s after contact: {ok}; modes {' → '.join(modes)}",
        bool(ok and modes == ["impact", "blend", "force"]),
    )


@CLAIMS.claim("steel_proportional", "6.14")
def steel_proportional() -> Claim:
    """On the steel top, P control tolerates gains that are unstable on the soft surface.

    The thesis' arm stayed stable up to K_fp = 2 on the pedestal top. The simulated arm is
    stable at 1.0 and 1.5 and sits at its limit at 2: with this scenario's seed it settles,
    with others (e.g. seed 61) it falls into a slow bouncing limit cycle, so only 1.0 and 1.5
    are asserted and 2.0 is reported. On the soft surface P is unstable from 0.6 on."""
    s = {
        k: run_cached("ch6_fig6_14_steel_z_proportional", f"controller.gains.k_fp={k}")
        for k in (1.0, 1.5, 2.0)
    }
    stable = {k: r.metrics["stable"] for k, r in s.items()}
    soft_1 = _kfp(1.0).metrics["stable"]
    ok = stable[1.0] and stable[1.5] and not soft_1
    return Claim(
        "6.14",
        "P force control stays stable on steel at gains unstable on the soft surface",
        "stable up to K_fp = 2 on the pedestal top",
        f"steel z stable at K_fp 1.0/1.5/2.0: {stable[1.0]}/{stable[1.5]}/{stable[2.0]}; "
        f"soft at 1.0: {soft_1}",
        bool(ok),
    )


@CLAIMS.claim("steel_integral", "6.16, 6.17")
def steel_integral() -> Claim:
    """Integral control is stable at K_fi = 50 on the pedestal top (z) and the angle iron (x)."""
    z = run_cached("ch6_fig6_16_steel_z_integral", "controller.gains.k_fi=50.0")
    x = run_cached("ch6_fig6_17_steel_x_integral", "controller.gains.k_fi=50.0")
    return Claim(
        "6.16, 6.17",
        "integral control stable at K_fi = 50 on steel, z and x",
        "stable at K_fi = 50 (z and x)",
        f"stable z: {z.metrics['stable']}, x: {x.metrics['stable']}",
        bool(z.metrics["stable"] and x.metrics["stable"]),
    )


@CLAIMS.claim("steel_impact_z", "6.18")
def steel_impact_z() -> Claim:
    """Impact at 0.4 m/s on the pedestal top: K_fp = 0 bounces at least once; K_fp = −0.85
    comes back within 1 s and stays in contact."""
    key = "controller.gains.contact_gains.k_fp"
    open_loop = _impact("ch6_fig6_18_steel_z_impact", key, 0.0)
    neg = _impact("ch6_fig6_18_steel_z_impact", key, -0.85)
    strikes = _contacts(neg)
    back = len(strikes) >= 1 and (len(strikes) == 1 or strikes[-1][0] - strikes[0][0] < 1.0)
    stays = bool(neg.arrays["in_contact"][neg.arrays["t_s"] > strikes[-1][0] + 0.1].all())
    ok = open_loop.metrics["contact_losses"] >= 1 and back and stays
    return Claim(
        "6.18",
        "steel impact: open loop bounces; K_fp = −0.85 returns softly and stays",
        "impact at ≈ 40 cm/s always bounced once; K_fp = −0.85 re-contacts within 1 s",
        f"losses K_fp 0: {open_loop.metrics['contact_losses']}, −0.85: "
        f"{neg.metrics['contact_losses']}; last re-contact {strikes[-1][0] - strikes[0][0]:.3f} s "
        f"after the first",
        bool(ok),
    )


@CLAIMS.claim("steel_impact_x", "6.19")
def steel_impact_x() -> Claim:
    """Impact on the angle iron (x): K_fp = −0.75 gives fewer and smaller peaks than +0.75."""
    key = "controller.gains.contact_gains.k_fp"
    pos = _contacts(_impact("ch6_fig6_19_steel_x_impact", key, 0.75))
    neg = _contacts(_impact("ch6_fig6_19_steel_x_impact", key, -0.75))
    later_pos = max(p for _, p in pos[1:]) if len(pos) > 1 else 0.0
    later_neg = max(p for _, p in neg[1:]) if len(neg) > 1 else 0.0
    ok = len(neg) < len(pos) and later_neg < later_pos
    return Claim(
        "6.19",
        "angle iron: K_fp = −0.75 bounces less, and less hard, than +0.75",
        "fewer, smaller peaks with −0.75 than with +0.75",
        f"strikes {len(neg)} vs {len(pos)}; largest re-strike {later_neg:.0f} vs {later_pos:.0f} N",
        bool(ok),
    )
