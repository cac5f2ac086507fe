"""Chapters 2, 3 and 5: the plant model's numbers, the margins of chapter 3's laws, and the
impact analysis of chapter 5, each against the thesis' stated value."""

from __future__ import annotations

import itertools
from functools import lru_cache
from typing import Any

import numpy as np

from ddarm.analysis import MODIFIED_2_7_5 as M
from ddarm.analysis.impact import fourth_order_closest_approach, second_order_double_root
from ddarm.analysis.laws import SCENARIO_GAIN_KEYS, LawParams, loop, margins, stability_limit_gain
from ddarm.analysis.sampled import ring_of
from ddarm.reproduce.claims import Claim, ClaimSet, overlaid, run_cached
from ddarm.results.ringdown import fit_ring
from ddarm.run.models import params_from_scenario, sampled_loop
from ddarm.studies.analyze import growth_rate_zero
from ddarm.studies.identify import THESIS_TAP, identify_tap, tap_window

#: This chapter's claims, in order (ddarm.reproduce lists the chapter modules).
CLAIMS = ClaimSet()


def _within(value: float, target: float, rel: float) -> bool:
    return abs(value - target) <= rel * abs(target)


@CLAIMS.claim("tap_identification", "2.22-2.26")
def tap_identification() -> Claim:
    """The simulated tap test identified as in §2.7.4: ω within 10 % of 90 rad/s, σ within
    25 % of −11.3 1/s, K' within 30 % of 1e4 N/m, |C'| within 30 % of 66 N·s/m (C' comes out
    negative in ddarm's sign convention, see ``identify_tap``)."""
    r = identify_tap(run_cached("ch2_tap_test"))
    ok = (
        _within(r.omega_rad_s, 90.0, 0.10)
        and _within(r.sigma_per_s, -11.3, 0.25)
        and _within(r.K_prime_N_per_m, 1e4, 0.30)
        and _within(abs(r.C_prime_Ns_per_m), 66.0, 0.30)
    )
    return Claim(
        "2.22-2.26",
        "tap-test identification: ω, σ, K', C'",
        "ω ≈ 90 rad/s, σ = −11.3 1/s, K' ≈ 1e4 N/m, C' ≈ 66 N·s/m (its simulation: 84, 64)",
        f"ω = {r.omega_rad_s:.1f}, σ = {r.sigma_per_s:.2f}, K' = {r.K_prime_N_per_m:.0f}, "
        f"C' = {r.C_prime_Ns_per_m:.1f}; m_A + m_B = {r.mass_total_kg:.2f} kg, "
        f"c3 = {r.c3_Ns_per_m:.1f}",
        ok,
    )


def _margin_claim(law: str, figure: str, gm: float, w: float, lp: LawParams, thesis: str) -> Claim:
    m = margins(loop(law, 1.0, M.tf_fourth_order(), lp))
    limit = stability_limit_gain(law, M.tf_fourth_order(), lp)
    # the thesis gives 2-4 significant figures: 1.2 (±0.05), 28 (±0.5), 118 / 85 / 48 rad/s
    ok = abs(m.gain_margin - gm) <= 0.05 * gm and abs(m.gain_margin_freq_rad_s - w) <= 0.05 * w
    ok = ok and limit is not None and abs(limit - m.gain_margin) < 1e-6 * m.gain_margin
    return Claim(
        figure,
        f"{law} on the fourth-order model: gain margin and its frequency",
        thesis,
        f"gain margin {m.gain_margin:.4g} at {m.gain_margin_freq_rad_s:.1f} rad/s; phase margin "
        f"{m.phase_margin_deg:.1f}° at {m.phase_margin_freq_rad_s:.3g} rad/s; "
        f"locus crosses at {limit:.4g}",
        ok,
    )


@CLAIMS.claim("p_margins", "3.4")
def p_margins() -> Claim:
    """Proportional control (eq. 3.6): gain margin 1.2 at 118 rad/s (Fig. 3.4), within 5 %."""
    return _margin_claim(
        "proportional", "3.4", 1.2, 118.0, LawParams(), "gain margin 1.2 at 118 rad/s"
    )


@CLAIMS.claim("i_margins", "3.9")
def i_margins() -> Claim:
    """Integral control (eq. 3.11): gain margin 28 at 85 rad/s, phase margin near 90°."""
    c = _margin_claim(
        "integral", "3.9", 28.0, 85.0, LawParams(), "gain margin 28 at 85 rad/s; PM ≈ 90°"
    )
    pm = margins(loop("integral", 1.0, M.tf_fourth_order())).phase_margin_deg
    return Claim(c.figure, c.claim, c.thesis, c.simulated, c.passed and 85.0 <= pm <= 90.0)


@CLAIMS.claim("low_pass_margins", "3.18")
def low_pass_margins() -> Claim:
    """Second-order low-pass, a = 20: gain margin about 1854 at about 48 rad/s (Fig. 3.18),
    within 5 %."""
    return _margin_claim(
        "low_pass",
        "3.18",
        1854.0,
        48.0,
        LawParams(filter_a_rad_s=20.0),
        "gain margin ≈ 1854 at ≈ 48 rad/s",
    )


#: The maps of the soft surface: a 20 N hold, the law's gain across, k3 up.
MAP_HOLD = ("duration_s=2.5", "reference.force.segments=[{start_s=0.0, force_N=20.0}]")
MAP_K3 = ("plant.environment_params.stiffness_N_per_m", [5000.0, 13000.0, 25000.0, 40000.0])
MAPS = {
    "proportional": ("ch6_fig6_1_proportional", ("controller.gains.k_fp", 0.2, 1.0, 9)),
    "integral": ("ch6_fig6_2_integral", ("controller.gains.k_fi", 10.0, 50.0, 9)),
}


@lru_cache(maxsize=2)
def soft_map(law: str) -> tuple[Any, tuple[np.ndarray, np.ndarray]]:
    """The simulated map of ``law``'s gain against k3 (growth rate and stable flag per point)
    and the continuous model's limit at each k3 (:mod:`ddarm.batch.stability_map`)."""
    from ddarm.batch.stability_map import continuous_boundary, run_map  # lazy: defers matplotlib

    scenario, (key, lo, hi, n) = MAPS[law]
    x = (key, [round(float(v), 12) for v in np.linspace(lo, hi, n)])
    m = run_map(scenario, x, (MAP_K3[0], list(MAP_K3[1])), MAP_HOLD)
    boundary = continuous_boundary(scenario, key, MAP_K3[0], MAP_K3[1], MAP_HOLD)
    assert boundary is not None
    return m, boundary


def first_unstable(m: Any, k3: float) -> float | None:
    """The smallest gain of the map's row at ``k3`` that is unstable (None: none is)."""
    row = sorted(
        (r[m.x_key], bool(r["stable"]))
        for r in m.rows
        if r[m.y_key] == k3 and r.get("status") == "ok"
    )
    return next((g for g, ok in row if not ok), None)


def _stable_below(m: Any, k3: float, gain: float) -> bool:
    """Some completed point of the row at ``k3`` below ``gain`` is stable."""
    return any(
        r[m.y_key] == k3 and r[m.x_key] < gain and r.get("status") == "ok" and r["stable"]
        for r in m.rows
    )


def _map_table(m: Any, boundary: tuple[np.ndarray, np.ndarray]) -> tuple[list[str], dict]:
    text, limits = [], {}
    for k3, cont in zip(*boundary, strict=True):
        sim = first_unstable(m, float(k3))
        limits[float(k3)] = (sim, float(cont))
        shown = "none" if sim is None else f"{sim:g}"
        text.append(f"k3 {k3:g}: {shown} (model {cont:.3g})")
    return text, limits


@CLAIMS.claim("p_map", "3.4")
def p_map() -> Claim:
    """P on the soft surface over K_fp 0.2-1.0 and k3 5000-40 000 (a 20 N hold, 2.5 s): at
    every k3 with a continuous limit (eq. 2.32 has none at 5000), the first simulated gain
    that goes unstable lies below it, with a stable gain below that; where the model has no
    limit, no simulated point is unstable either. The sampled loop (ZOH, the force sample's age, the
    5-cycle velocity) costs P stability that the continuous model does not see; the thesis
    saw the same on the arm (unstable at ≈ 1 against the model's 1.2)."""
    m, boundary = soft_map("proportional")
    text, limits = _map_table(m, boundary)
    finite = {k: v for k, v in limits.items() if np.isfinite(v[1])}
    ok = (
        bool(finite)
        # where the model has a limit, the run goes unstable below it, from a stable start
        and all(s is not None and s < c and _stable_below(m, k, s) for k, (s, c) in finite.items())
        # where it has none (stable at every gain), so is the run
        and all(s is None for s, c in limits.values() if not np.isfinite(c))
    )
    return Claim(
        "3.4",
        "P over K_fp × k3: the sampled loop goes unstable below the continuous limit",
        "model limit 1.2 on the soft surface; the arm unstable at ≈ 1",
        "first unstable K_fp per k3: " + "; ".join(text),
        ok,
    )


@CLAIMS.claim("i_map", "3.9")
def i_map() -> Claim:
    """I on the soft surface over K_fi 10-50 and k3 5000-40 000 (a 20 N hold, 2.5 s): the
    continuous limit is conservative, as the thesis found (the arm unstable only in the upper
    thirties against the model's 28): every simulated point below it is stable, at every k3,
    and the map does reach instability (at three of its four k3)."""
    m, boundary = soft_map("integral")
    text, limits = _map_table(m, boundary)
    ok = all(sim is None or sim >= cont for sim, cont in limits.values()) and any(
        sim is not None for sim, _ in limits.values()
    )  # and the map reaches instability somewhere: the claim is not vacuous
    return Claim(
        "3.9",
        "I over K_fi × k3: stable wherever the continuous model says so",
        "model limit ≈ 28 on the soft surface; the arm unstable in the upper thirties",
        "first unstable K_fi per k3: " + "; ".join(text),
        ok,
    )


#: The simulated limits: two gains bracketing (or, where the loop bounces above them, just
#: below) the zero of the hold's growth rate, on the soft surface and on a k3 = 40 000 one.
SAMPLED_CASES = {
    "proportional": ("ch6_fig6_1_proportional", {13000.0: (0.53, 0.54), 40000.0: (0.23, 0.26)}),
    "integral": ("ch6_fig6_2_integral", {13000.0: (29.0, 31.0), 40000.0: (62.0, 64.0)}),
}


def _hold_growth(law: str, gains: tuple[float, float], *sets: str) -> list[float | None]:
    """The 20 N hold's fitted growth rate (``force_growth_rate_per_s``) of ``law``'s scenario
    at each gain, with ``sets``."""

    scenario, key = SAMPLED_CASES[law][0], SCENARIO_GAIN_KEYS[law]
    return [
        run_cached(scenario, *MAP_HOLD, *sets, f"{key}={g}").metrics["force_growth_rate_per_s"]
        for g in gains
    ]


def simulated_limit(law: str, k3: float) -> float:
    """Where the simulated hold's growth rate crosses zero: the zero of the line through
    its values at the case's two gains (``force_growth_rate_per_s``, linear in the gain
    near the crossing)."""
    g0, g1 = SAMPLED_CASES[law][1][k3]
    s0, s1 = _hold_growth(law, (g0, g1), f"{MAP_K3[0]}={k3}")
    assert s0 is not None and s1 is not None  # the cases are chosen where the hold rings
    return g0 - s0 * (g1 - g0) / (s1 - s0)


def _sampled_claim(law: str, figure: str, thesis: str) -> Claim:
    scenario, cases = SAMPLED_CASES[law]
    parts, ok = [], True
    for k3 in cases:
        sets = [*MAP_HOLD, f"{MAP_K3[0]}={k3}"]
        sampled = sampled_loop(scenario, overlaid(*sets)).stability_limit_gain(law)
        sim = simulated_limit(law, k3)
        plant = params_from_scenario(scenario, overlaid(*sets))
        cont = stability_limit_gain(law, plant.tf_fourth_order())
        if sampled is None:
            ok = False
            parts.append(f"k3 {k3:g}: sampled-data none, simulated {sim:.4g}")
            continue
        ok = ok and abs(sampled - sim) <= 0.05 * sim
        parts.append(
            f"k3 {k3:g}: sampled-data {sampled:.4g}, simulated {sim:.4g} "
            f"({(sampled - sim) / sim:+.1%}), continuous {cont or float('nan'):.4g}"
        )
    return Claim(figure, f"{law}: the sampled-data limit predicts the simulated one within 5 %",
                 thesis, "; ".join(parts), ok)  # fmt: skip


@CLAIMS.claim("p_sampled_limit", "3.4")
def p_sampled_limit() -> Claim:
    """P on the soft surface and on k3 = 40 000: the sampled-data loop model's limit
    (:mod:`ddarm.analysis.sampled`) within 5 % of the simulated limit, where the 20 N hold's
    growth rate crosses zero; the continuous limit (eq. 2.32) printed beside, about twice as
    high."""
    return _sampled_claim("proportional", "3.4", "model limit 1.2; the arm unstable at ≈ 1")


@CLAIMS.claim("i_sampled_limit", "3.9")
def i_sampled_limit() -> Claim:
    """I on the soft surface and on k3 = 40 000: the sampled-data limit within 5 % of the
    simulated one; the continuous limit beside it (lower: it is conservative for I)."""
    return _sampled_claim(
        "integral", "3.9", "model limit ≈ 28; the arm unstable in the upper thirties"
    )


@CLAIMS.claim("p_delay_budget", "3.4")
def p_delay_budget() -> Claim:
    """P on the soft surface: what each part of the sampled loop costs the stability limit,
    from the continuous model's (eq. 2.32) through the ZOH alone, the force sample's age and
    the 5-cycle velocity to the whole sampled-data model (with the torque scale, which raises
    it by 1/0.97). Each delay lowers the limit; the whole model's is its limit."""

    scenario = SAMPLED_CASES["proportional"][0]
    model = sampled_loop(scenario, overlaid(*MAP_HOLD))
    cont = stability_limit_gain(
        "proportional", params_from_scenario(scenario, overlaid(*MAP_HOLD)).tf_fourth_order()
    )
    steps = [("continuous", cont), *model.budget("proportional")]
    values = [v for _, v in steps]
    ok = (
        all(v is not None for v in values)
        and all(a > b for a, b in itertools.pairwise(values[:4]))  # type: ignore[operator]
        and abs((values[-1] or 0) - (model.stability_limit_gain("proportional") or 0)) < 1e-9
    )
    shown = "; ".join(
        f"{name} {v:.3f}" + ("" if i == 0 else f" ({v - values[i - 1]:+.3f})")  # type: ignore[operator]
        for i, (name, v) in enumerate(steps)
    )
    return Claim(
        "3.4",
        "P on soft: the delay budget of the stability limit",
        "the arm unstable at ≈ 1, the model's limit 1.2 (the loop's delays unmodelled)",
        shown,
        ok,
    )


@CLAIMS.claim("tap_ring_prediction", "3.4, 2.22")
def tap_ring_prediction() -> Claim:
    """The sampled-data model of the tap test's loop (open-loop force, K_v = 10) predicts its
    ring: its least-damped pair within 1 % in ω and 3 % in σ of the ring fitted to the
    simulated true force (noise-free, not sampled) after the tap."""

    log = run_cached("ch2_tap_test")
    t, f = log.arrays["t_s"], log.arrays["force_true_N"]
    _, before, w = tap_window(log)
    ring = fit_ring(t[w], f[w] - f[before].mean())
    model = ring_of(sampled_loop("ch2_tap_test", overlaid()))
    if ring is None:
        return Claim("3.4, 2.22", "the sampled-data model predicts the tap ring", "", "no ring",
                     False)  # fmt: skip
    dw = model.imag / ring.omega_rad_s - 1
    ds = model.real / ring.sigma_per_s - 1
    return Claim(
        "3.4, 2.22",
        "the sampled-data model predicts the tap test's ring (1 % in ω, 3 % in σ)",
        "ω ≈ 90 rad/s, σ ≈ −11.3 1/s on the arm (Fig. 2.22)",
        f"model {model.real:.2f} ± {model.imag:.2f}j, simulated {ring.sigma_per_s:.2f} ± "
        f"{ring.omega_rad_s:.2f}j (ω {dw:+.2%}, σ {ds:+.2%})",
        abs(dw) <= 0.01 and abs(ds) <= 0.03,
    )


#: The ``as_measured`` variant (:mod:`ddarm.scenario.variants`), and the gains bracketing
#: its simulated limits.
AS_MEASURED = ('plant.variant="as_measured"',)
AS_MEASURED_CASES = {"proportional": (0.9, 0.95), "integral": (35.0, 37.0)}


def _variant_limit(law: str) -> float | None:
    """The ``as_measured`` arm's simulated limit on the soft surface: the zero of the 20 N
    hold's growth rate between the two bracketing gains (None if they do not bracket it)."""

    gains = AS_MEASURED_CASES[law]
    return growth_rate_zero(list(gains), _hold_growth(law, gains, *AS_MEASURED))


@CLAIMS.claim("as_measured_variant", "3.4, 3.9, 2.22")
def as_measured_variant() -> Claim:
    """The ``as_measured`` plant variant is as stable as the thesis found the real arm, and
    still rings as its tap test did: simulated P limit in [0.9, 1.1], I limit in [35, 40],
    the tap ring (identified as §2.7.4 does) within 5 % of ω = 90 rad/s and 15 % of σ =
    −11.3 1/s. The sampled-data model's limits on it are printed beside."""

    p, i = _variant_limit("proportional"), _variant_limit("integral")
    tap = identify_tap(run_cached("ch2_tap_test", *AS_MEASURED))
    sets = [*MAP_HOLD, *AS_MEASURED]
    model = {
        law: sampled_loop(SAMPLED_CASES[law][0], overlaid(*sets)).stability_limit_gain(law)
        for law in SAMPLED_CASES
    }
    w, sigma = tap.omega_rad_s, tap.sigma_per_s
    if p is None or i is None:
        return Claim("3.4, 3.9, 2.22", "the as_measured variant: the real arm's limits", "",
                     f"the growth rate does not cross zero between the bracketing gains "
                     f"(P {AS_MEASURED_CASES['proportional']}, I {AS_MEASURED_CASES['integral']})",
                     False)  # fmt: skip
    ok = (
        0.9 <= p <= 1.1
        and 35.0 <= i <= 40.0
        and abs(w / THESIS_TAP["omega_rad_s"] - 1) <= 0.05
        and abs(sigma / THESIS_TAP["sigma_per_s"] - 1) <= 0.15
    )
    return Claim(
        "3.4, 3.9, 2.22",
        "the as_measured variant: the real arm's limits and its tap ring",
        "P unstable at ≈ 1, I in the upper thirties; tap ω ≈ 90 rad/s, σ ≈ −11.3 1/s",
        f"P {p:.3f} (sampled-data {model['proportional']:.3f}), I {i:.2f} (sampled-data "
        f"{model['integral']:.2f}); tap ω {w:.1f} ({w / 90 - 1:+.1%}), σ {sigma:.2f} "
        f"({sigma / -11.3 - 1:+.1%})",
        ok,
    )


@CLAIMS.claim("impact_double_root", "5.3-5.4")
def impact_double_root() -> Claim:
    """Eq. 5.4 solved exactly on the second-order model (m_r = m_A, m_e = m_B, §2.7.5, K_v = 10):
    K_fp = −0.99867 (K'_f = 1.33e-3). The thesis reads K_fp ≈ −0.9985 (K'_f ≈ 1.5e-3) off
    Figs. 5.3-5.4 without stating their parameters; asserted is agreement to the thesis' last
    digit, |K_fp + 0.9985| ≤ 5e-4."""
    k_prime, k_fp = second_order_double_root(M)
    return Claim(
        "5.3-5.4",
        "second-order model: gain of the critically damped double root",
        "K_fp ≈ −0.9985 (K'_f ≈ 1.5e-3)",
        f"K_fp = {k_fp:.5f} (K'_f = {k_prime:.3g})",
        abs(k_fp + 0.9985) <= 5e-4,
    )


@CLAIMS.claim("impact_closest_approach", "5.7")
def impact_closest_approach() -> Claim:
    """Fourth-order model: the environment poles come closest to the real axis at
    K_fp ≈ −0.8 (Fig. 5.7), within 0.05."""
    k, im = fourth_order_closest_approach(M)
    return Claim(
        "5.7",
        "fourth-order model: gain where the environment poles are closest to the real axis",
        "K_fp ≈ −0.8",
        f"K_fp = {k:.3f} (|Im| = {im:.1f} rad/s there)",
        abs(k + 0.8) <= 0.05,
    )
