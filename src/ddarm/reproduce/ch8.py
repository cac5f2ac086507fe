"""Beyond the thesis: the questions its §8.3 leaves open, answered on the simulated arm.

- Online identification and gain scheduling: the surface stiffens (and softens) under a
  20 N hold; recursive least squares identifies k_e, and ``adaptive_integral`` keeps K_fi at
  half the sampled-data model's limit there, beside a fixed K_fi.
- Impedance control with acceleration feedback instead of force feedback: an accelerometer
  at the tool; its bound on the target mass, tracking and impact beside force feedback.
- A second arm with a different drive system: a geared seven-joint arm (the Panda) tracks
  the chapter-6 reference and takes an impact at 0.5 m/s; its K_fi limit against k3 beside
  the DD Arm II's.
- A soft force sensor: "does PD control work better with this sensor?" P, PD (the derivative
  by differencing, eq. 3.4, as §6.2.3 proposes for a soft sensor) and I on the stock sensor
  (k2 = 5e5 N/m) and on covers of 5e4 and 2e4 N/m: the sampled-data loop model's stability
  limits, checked by simulation, and what the derivative buys on each.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import pairwise
from pathlib import Path

import numpy as np

from ddarm.analysis.sampled import SampledLoop, ring_of
from ddarm.control.adaptive import AdaptiveIntegralController
from ddarm.plant.faults import drifted_stiffness
from ddarm.reproduce.claims import Claim, ClaimSet, overlaid, run_cached
from ddarm.results.runlog import RunLog
from ddarm.run import loop
from ddarm.run.loop_model import loop_model
from ddarm.run.models import params_from_scenario, sampled_loop
from ddarm.scenario import load_scenario

#: This chapter's claims, in order (ddarm.reproduce lists the chapter modules).
CLAIMS = ClaimSet()

SOFT_SCENARIO = "ch8_soft_sensor"
#: The sensors' k2 [N/m]: the stock one (models/ddarm2.xml's sensor slides) and the two
#: covers.
SENSORS: tuple[tuple[str, float], ...] = (("stock", 5e5), ("5e4", 5e4), ("2e4", 2e4))
SOFT_LAWS = {"proportional": "k_fp", "pd": "k_fp", "integral": "k_fi"}
#: PD's derivative gains [s]: on each sensor the one the model gives the highest limit. The
#: grid stops at the noise's budget: K_fd √2 σ / T turns the sensor's σ = 0.1 N into 2.1 N
#: of command noise at 0.05 s, 8.5 N at 0.2 s, where the stock sensor's hold chatters off the
#: surface at half the noise-free model's limit (:data:`BEYOND_BUDGET_K_FD_S`).
K_FD_GRID_S = (0.005, 0.01, 0.02, 0.05)
#: Derivative gains past the budget, for the model alone (and one simulation) [s].
BEYOND_BUDGET_K_FD_S = (0.1, 0.2)
#: The model's search bound for K_fp with a derivative.
PD_SEARCH_BOUND = 100.0
#: The simulation brackets each model limit: stable at LOW times it, unstable at HIGH times.
LOW, HIGH = 0.8, 1.25


@dataclass(frozen=True)
class SoftSensorLaw:
    """One law on one sensor: its model limit, the simulation at LOW and HIGH times it, and
    its true-force RMS error at half of it."""

    law: str
    limit: float
    k_fd_s: float
    stable_low: bool
    stable_high: bool
    rms_half_N: float
    losses_half: int

    @property
    def bracketed(self) -> bool:
        return self.stable_low and not self.stable_high


def soft_sensor_law(k2: float, law: str) -> SoftSensorLaw:
    """``law`` on the sensor ``k2`` [N/m], in :data:`SOFT_SCENARIO`."""

    sets = [f"plant.sensor_stiffness_N_per_m={k2:g}", f'controller.preset="{law}"']
    model = sampled_loop(SOFT_SCENARIO, overlaid(*sets))
    k_fd = 0.0
    if law == "pd":
        limits = {g: _pd_limit(model, g) for g in K_FD_GRID_S}
        k_fd = max(limits, key=lambda g: limits[g])
        sets.append(f"controller.gains.k_fd={k_fd}")
        model = replace(model, k_fd_s=k_fd)
    limit = model.stability_limit_gain(law, hi=PD_SEARCH_BOUND if law == "pd" else None)
    if limit is None:
        raise ValueError(f"{law} on k2 = {k2}: no limit below the model's search bound")
    key = f"controller.gains.{SOFT_LAWS[law]}"

    def run(factor: float) -> dict:
        return run_cached(SOFT_SCENARIO, *sets, f"{key}={factor * limit:.6g}").metrics

    half = run(0.5)
    low, high = bool(run(LOW)["stable"]), bool(run(HIGH)["stable"])
    rms, losses = float(half["force_rms_error_true_N"]), int(half["contact_losses"])
    return SoftSensorLaw(law, limit, k_fd, low, high, rms, losses)


def soft_sensor_table() -> dict[str, dict[str, SoftSensorLaw]]:
    """Every law on every sensor of :data:`SENSORS`."""
    return {name: {law: soft_sensor_law(k2, law) for law in SOFT_LAWS} for name, k2 in SENSORS}


def derivative_gain(table: dict[str, dict[str, SoftSensorLaw]], sensor: str) -> float:
    """What the derivative buys on ``sensor``: PD's limit over P's (K_fp)."""
    return table[sensor]["pd"].limit / table[sensor]["proportional"].limit


def _pd_limit(model: SampledLoop, k_fd_s: float) -> float:
    """PD's K_fp limit at ``k_fd_s`` (inf: none below :data:`PD_SEARCH_BOUND`)."""
    found = replace(model, k_fd_s=k_fd_s).stability_limit_gain("pd", hi=PD_SEARCH_BOUND)
    return float("inf") if found is None else found


def beyond_budget(k2: float) -> dict[float, float]:
    """The model's PD limit at the derivative gains past the noise budget, on sensor ``k2``."""

    model = sampled_loop(SOFT_SCENARIO, overlaid(f"plant.sensor_stiffness_N_per_m={k2:g}",
                                                 'controller.preset="pd"'))  # fmt: skip
    return {g: _pd_limit(model, g) for g in BEYOND_BUDGET_K_FD_S}


def _scaled_damping_gain(k2: float) -> float:
    """PD's limit over P's in the model alone for a cover whose damping scales with its
    stiffness (the stock sensor's c2/k2 kept), at the best K_fd of :data:`K_FD_GRID_S`."""

    stock = params_from_scenario(
        SOFT_SCENARIO, overlaid(f"plant.sensor_stiffness_N_per_m={SENSORS[0][1]:g}")
    )
    c2 = stock.c2 * k2 / stock.k2
    sets = [f"plant.sensor_stiffness_N_per_m={k2:g}", f"plant.sensor_damping_Ns_per_m={c2:g}",
            'controller.preset="pd"']  # fmt: skip
    model = sampled_loop(SOFT_SCENARIO, overlaid(*sets))
    pd = max(_pd_limit(model, g) for g in K_FD_GRID_S)
    return pd / (model.stability_limit_gain("proportional") or float("nan"))


@CLAIMS.claim("soft_sensor_pd", "§8.3")
def soft_sensor_pd() -> Claim:
    """Does PD control work better with a soft sensor (§8.3)? On the stock sensor and on
    covers of 5e4 and 2e4 N/m (the cover changes k2 alone; the sensor's identified damping
    c2 = 3651 N·s/m stays), each law's sampled-data limit is checked by simulation: a 20 N
    hold, ramped in, is stable at 0.8 times the limit and not at 1.25 times it (the bracket's
    width is what the hold's ring fit resolves at growth rates of a few per second). The
    answer is then read off the limits: PD's limit over P's, on each sensor, with K_fd the
    best within the noise's budget (:data:`K_FD_GRID_S`), and the RMS error of each law at
    half its limit. Past the budget the model is printed, and one simulation shows the budget
    is real (the stock sensor at K_fd = 0.2 s chatters at half the model's limit). The claim
    passes when every bracket holds and the budget's run fails, whichever way the answer
    goes; the tests assert the answer found."""
    table = soft_sensor_table()
    ok = all(r.bracketed for laws in table.values() for r in laws.values())
    lines = []
    for sensor, laws in table.items():
        p, pd, i = laws["proportional"], laws["pd"], laws["integral"]
        misses = [r.law for r in laws.values() if not r.bracketed]
        lines.append(
            f"{sensor}: limits P {p.limit:.3g}, PD {pd.limit:.3g} (K_fd {pd.k_fd_s:g} s; "
            f"×{derivative_gain(table, sensor):.2f} P's), I {i.limit:.3g}; RMS at half the "
            f"limit P {p.rms_half_N:.2f}, PD {pd.rms_half_N:.2f}, I {i.rms_half_N:.2f} N"
            + (f"; not bracketed: {', '.join(misses)}" if misses else "")
        )
    beyond = {s: beyond_budget(k2) for s, k2 in SENSORS}
    lines.append("the model past the noise budget, PD's limit at K_fd 0.1 / 0.2 s: " + ", ".join(
        f"{s} {b[0.1]:.3g} / {b[0.2]:.3g}" for s, b in beyond.items()))  # fmt: skip
    # the budget is real: the stock sensor at K_fd 0.2 s and half its noise-free limit
    half_limit = f"controller.gains.k_fp={0.5 * beyond['stock'][0.2]:.6g}"
    noisy = run_cached(SOFT_SCENARIO, "plant.sensor_stiffness_N_per_m=5e+05",
                       "controller.gains.k_fd=0.2", half_limit).metrics  # fmt: skip
    lines.append(
        f"simulated at K_fd 0.2 s on the stock sensor, K_fp half that limit: contact losses "
        f"{noisy['contact_losses']}, stable {noisy['stable']}"
    )
    ok = ok and not noisy["stable"]
    scaled = [f"{s} ×{_scaled_damping_gain(k2):.2f}" for s, k2 in SENSORS[1:]]
    lines.append(
        f"model only, a cover whose c2 scales with k2 (c2/k2 kept): PD/P at least "
        f"{', '.join(scaled)} (the grid's edge)"
    )
    stock = derivative_gain(table, "stock")
    covers = max(derivative_gain(table, s) for s, _ in SENSORS[1:])
    answer = (
        "no: the derivative buys less on a cover" if covers < stock
        else "yes: the derivative buys more on a cover"
    )  # fmt: skip
    return Claim("§8.3", "does PD control work better with a soft sensor?",
                 "the compliance filters without delay, so a differenced derivative may serve "
                 "(§6.2.3); an open question (§8.3)",
                 f"{answer} (×{covers:.2f} at best against ×{stock:.2f} on the stock sensor); "
                 + "; ".join(lines), ok)  # fmt: skip


# --- Online identification and gain scheduling (§8.3, first item) -------------------------

STIFFENING, SOFTENING = "ch8_adaptive_stiffening", "ch8_adaptive_softening"
#: The change: the surface's stiffness drifts between these times [s].
CHANGE_S = (2.0, 3.0)
#: A fixed integral gain beside the adaptive law: the issue's 25 on the stiffening surface;
#: on the softening one, a third of the stiff surface's limit (150), a gain tuned there. Half
#: of it (75) bounces off the stiff surface at the approach and never settles: the impact is
#: chapter 5's problem, not the change's.
FIXED_K_FI = {STIFFENING: 25.0, SOFTENING: 50.0}


@dataclass(frozen=True)
class AdaptiveRun:
    """One run on a changing surface: its hold errors, contact losses after the approach,
    the true and identified stiffness and the gain at the ends of the holds before and after
    the change, and the ring after it (the true force error's RMS over the last second of the
    20 N hold)."""

    scenario: str
    law: str
    steady_errors_N: tuple[float, float]  # the 20 N hold (after the change) and the 25 N one
    losses_after_approach: int
    ring_rms_N: float
    true_stiffness_N_per_m: tuple[float, float]  # just before the change, at the end
    estimate_N_per_m: tuple[float, float]
    k_fi: tuple[float, float]


def _true_stiffness(scenario: str, t_s: np.ndarray) -> np.ndarray:
    k0 = params_from_scenario(scenario, overlaid()).k3
    faults = load_scenario(scenario, overlaid()).scenario.faults
    return np.array([drifted_stiffness(k0, faults, float(t)) for t in t_s])


def adaptive_run(scenario: str, fixed: bool) -> tuple[AdaptiveRun, RunLog]:
    """``scenario`` with its adaptive law, or (``fixed``) with integral control at
    :data:`FIXED_K_FI`."""
    sets = [] if not fixed else ['controller.preset="integral"',
                                 f"controller.gains.k_fi={FIXED_K_FI[scenario]}"]  # fmt: skip
    log = run_cached(scenario, *sets)
    a, m = log.arrays, log.metrics
    t = a["t_s"]
    contact = a["in_contact"].astype(int)
    after = t >= APPROACH_S
    losses = int(np.sum((np.diff(contact) < 0) & after[1:]))
    ring = (t >= 3.5) & (t < 4.5)
    err = a["force_true_N"] - a["force_ref_N"]
    before, end = int(np.searchsorted(t, CHANGE_S[0])) - 1, len(t) - 1
    k_true = _true_stiffness(scenario, t[[before, end]])
    if fixed:
        est, gain = (float("nan"), float("nan")), (FIXED_K_FI[scenario],) * 2
    else:
        k_hat = a["law_stiffness_estimate_N_per_m"]
        est = (float(k_hat[before]), float(k_hat[end]))
        gain = (float(a["law_k_fi_per_s"][before]), float(a["law_k_fi_per_s"][end]))
    segs = m["segments"]
    run = AdaptiveRun(
        scenario, "integral" if fixed else "adaptive_integral",
        (float(segs[1]["steady_error_N"]), float(segs[2]["steady_error_N"])), losses,
        float(np.sqrt(np.mean(err[ring] ** 2))), (float(k_true[0]), float(k_true[1])), est, gain,
    )  # fmt: skip
    return run, log


#: Contact losses are counted after the approach (the first contact's bounces, the same for
#: every law, are the start's and not the change's) [s].
APPROACH_S = 1.0


def _model_at(scenario: str, k3: float) -> SampledLoop:
    model = sampled_loop(scenario, overlaid())
    return replace(model, plant=replace(model.plant, k3=k3))


def _limit_at(scenario: str, k3: float) -> float:
    return _model_at(scenario, k3).stability_limit_gain("integral") or float("nan")


def ring_decay_per_s(scenario: str, k3: float, k_fi: float) -> float:
    """The model's least-damped ring's real part σ [1/s] with integral control at ``k_fi`` on
    a surface of stiffness ``k3`` (negative: it decays)."""

    return float(ring_of(_model_at(scenario, k3), "integral", k_fi).real)


def _adaptive_claim(
    scenario: str, margin: float = 0.5
) -> tuple[bool, str, AdaptiveRun, AdaptiveRun]:
    ad, _ = adaptive_run(scenario, fixed=False)
    fx, _ = adaptive_run(scenario, fixed=True)
    k0, k1 = ad.true_stiffness_N_per_m
    lim0, lim1 = _limit_at(scenario, k0), _limit_at(scenario, k1)
    est_err = [
        e / k - 1 for e, k in zip(ad.estimate_N_per_m, ad.true_stiffness_N_per_m, strict=True)
    ]
    gain_err = [g / (margin * lim) - 1 for g, lim in zip(ad.k_fi, (lim0, lim1), strict=True)]
    adaptive_ok = (
        ad.losses_after_approach == 0
        and max(abs(e) for e in ad.steady_errors_N) < 0.05
        and all(abs(e) < 0.2 for e in est_err)
        and all(abs(e) < 0.25 for e in gain_err)
    )
    said = (
        f"adaptive: k̂_e {ad.estimate_N_per_m[0]:.0f} → {ad.estimate_N_per_m[1]:.0f} N/m against "
        f"{k0:.0f} → {k1:.0f} ({est_err[0]:+.1%}, {est_err[1]:+.1%}); K_fi "
        f"{ad.k_fi[0]:.1f} → {ad.k_fi[1]:.1f} against {margin:g} × the model's limit "
        f"{lim0:.1f} → {lim1:.1f} ({gain_err[0]:+.0%}, {gain_err[1]:+.0%}); steady errors "
        f"{ad.steady_errors_N[0]:+.3f}, {ad.steady_errors_N[1]:+.3f} N; ring RMS "
        f"{ad.ring_rms_N:.2f} N; contact losses after {APPROACH_S:g} s {ad.losses_after_approach}"
        f"; fixed K_fi {FIXED_K_FI[scenario]:g} (margin {FIXED_K_FI[scenario] / lim0:.2f} → "
        f"{FIXED_K_FI[scenario] / lim1:.2f} of the limit, the model's ring σ "
        f"{ring_decay_per_s(scenario, k0, FIXED_K_FI[scenario]):+.1f} → "
        f"{ring_decay_per_s(scenario, k1, FIXED_K_FI[scenario]):+.1f}/s): steady errors "
        f"{fx.steady_errors_N[0]:+.3f}, {fx.steady_errors_N[1]:+.3f} N, ring RMS "
        f"{fx.ring_rms_N:.2f} N, contact losses {fx.losses_after_approach}"
    )
    return adaptive_ok, said, ad, fx


@CLAIMS.claim("adaptive_stiffening", "§8.3")
def adaptive_stiffening() -> Claim:
    """The surface stiffens from 13 000 to 100 000 N/m between 2 and 3 s. The adaptive law
    identifies k_e (within 20 %: the rest point is found to some 25 µm, the resolver's quantum
    6 µm and the contact's own give, which on the stiff surface's 0.2 mm of penetration is
    12 %) and holds K_fi within 25 % of half the model's limit at the true stiffness, before
    and after, with no contact loss and the holds within 0.05 N. The fixed K_fi = 25 the
    issue expected to ring after the change does not: integral control's limit rises with
    k3 on this plant (30.3 → 146 on this scenario, §6.5's "a stiffer environment again
    permits higher gains"), so the change takes its margin from 0.82 to 0.17 of the limit.
    The claim asserts
    that it stays stable; the tests assert what it does."""
    ok, said, _, fx = _adaptive_claim(STIFFENING)
    ok = ok and fx.losses_after_approach == 0 and max(abs(e) for e in fx.steady_errors_N) < 0.05
    return Claim("§8.3", "online identification schedules K_fi as the surface stiffens",
                 "on-line estimation of proper gain values (§8.3); a stiffer surface permits "
                 "higher integral gains (§6.5)", said, ok)  # fmt: skip


@CLAIMS.claim("adaptive_softening", "§8.3")
def adaptive_softening() -> Claim:
    """The surface softens from 100 000 to 13 000 N/m between 2 and 3 s: the direction in
    which a fixed gain fails. K_fi = 50, a third of the stiff surface's limit (150), holds
    there and is 1.7 times the soft surface's (29.8): it goes unstable after the change
    (contact lost after the approach, or the ring's RMS above 1 N). The adaptive law, as in
    the stiffening run, follows k_e down and K_fi with it, and stays in contact with the
    holds within 0.05 N."""
    ok, said, _, fx = _adaptive_claim(SOFTENING)
    fixed_fails = fx.losses_after_approach > 0 or fx.ring_rms_N > 1.0
    return Claim("§8.3", "a fixed K_fi tuned on the stiff surface fails as it softens; the "
                 "adaptive law does not", "on-line estimation of proper gain values (§8.3)",
                 said, ok and fixed_fails)  # fmt: skip


# --- Impedance with acceleration feedback instead of force feedback (§8.3) ----------------

ACC_TRACKING, ACC_IMPACT = "ch8_acceleration_tracking", "ch8_acceleration_impact"
FORCE_TRACKING, FORCE_IMPACT = "ch6_fig6_8_impedance", "ch6_fig6_12_impedance_impact"


def tool_inertia_z_kg() -> float:
    """Λ_zz of the controller's model of the arm at the tracking scenario's start [kg]:
    1.685, the tool-mass error of the default plant in it (the arm's own is 1.56)."""

    sim = loop.build(load_scenario(ACC_TRACKING, overlaid()))
    assert sim.arm is not None
    return float(sim.arm.arm_inertia(sim.q0)[2, 2])


def _acc_run(scenario: str, ratio: float, *sets: str) -> RunLog:
    """The acceleration-feedback law at mass ratio Λ M⁻¹ = ``ratio`` (M = Λ_zz / ratio)."""
    key = ("controller.gains.contact_gains.target_mass_kg" if scenario == ACC_IMPACT
           else "controller.gains.target_mass_kg")  # fmt: skip
    return run_cached(scenario, f"{key}={tool_inertia_z_kg() / ratio:.6g}", *sets)


def _force_run(scenario: str, ratio: float, *sets: str) -> RunLog:
    key = ("controller.gains.contact_gains.mass_ratio" if scenario == FORCE_IMPACT
           else "controller.gains.mass_ratio")  # fmt: skip
    return run_cached(scenario, f"{key}={ratio:g}", *sets)


def _steady(log: RunLog) -> list[float]:
    return [float(s["steady_error_N"]) for s in log.metrics["segments"]]


@CLAIMS.claim("acceleration_mass_limit", "§8.3")
def acceleration_mass_limit() -> Claim:
    """Acceleration feedback cannot make the arm heavier than twice its own inertia. The
    reading is the last tick's mean acceleration, so along the force axis the arm's
    acceleration obeys Λ a_k = (Λ − M) a_{k−1} + …: a pole at z = 1 − M/Λ, inside the unit
    circle only for M < 2Λ, a mass ratio Λ M⁻¹ above 0.5 (on the simulated plant, with the
    model's Λ 1.685 kg, the arm's 1.56 kg and the torque scale 0.97: M < Λ_model +
    Λ_true / 0.97, r > 0.51). Simulated (a 3 s hold of the
    chapter-6 reference): r = 0.55 holds with no contact loss, r = 0.45 chatters on and off
    the surface. The force-feedback law has no such bound: r = 0.25, the thesis' best at
    impact, holds (the tracking figure's bias aside)."""
    lam = tool_inertia_z_kg()
    short = "duration_s=3.0"
    above, below = (_acc_run(ACC_TRACKING, r, short).metrics for r in (0.55, 0.45))
    force = _force_run(FORCE_TRACKING, 0.25, short).metrics
    ok = (
        above["contact_losses"] == 0 and bool(above["stable"])
        and below["contact_losses"] >= 10
        and force["contact_losses"] == 0
    )  # fmt: skip
    said = (
        f"Λ_zz = {lam:.3f} kg: the bound M < 2Λ = {2 * lam:.2f} kg (r > 0.5); r = 0.55 (z = "
        f"{1 - 1 / 0.55:+.2f}): contact losses {above['contact_losses']}, stable "
        f"{above['stable']}; r = 0.45 (z = {1 - 1 / 0.45:+.2f}): contact losses "
        f"{below['contact_losses']}; force feedback at r = 0.25: contact losses "
        f"{force['contact_losses']}"
    )
    return Claim("§8.3", "acceleration feedback adds at most the arm's own inertia (r > 0.5)",
                 "acceleration feedback sets the active inertia (§4.4); untried (§8.3)",
                 said, ok)  # fmt: skip


@CLAIMS.claim("acceleration_tracking", "§8.3")
def acceleration_tracking() -> Claim:
    """On the chapter-6 reference at mass ratios 0.6, 1 and 1.5. With acceleration feedback
    the law's statics are its spring's alone (ẍ = 0 in a hold: f = K Δx), so each hold's
    error is the same at every ratio (within 0.05 N). Force feedback's are not: its K_fp =
    r − 1 scales what the arm adds to the command (the torque scale 0.97, the tool-mass
    error), by 1/r for r < 1. At r = 1 the two are one law: RMS errors within 5 %."""
    ratios = (0.6, 1.0, 1.5)
    acc = {r: _acc_run(ACC_TRACKING, r) for r in ratios}
    force = {r: _force_run(FORCE_TRACKING, r) for r in ratios}
    holds = (0, 1, 3)
    acc_err = {r: [_steady(log)[i] for i in holds] for r, log in acc.items()}
    force_err = {r: [_steady(log)[i] for i in holds] for r, log in force.items()}
    spread = max(max(e[i] for e in acc_err.values()) - min(e[i] for e in acc_err.values())
                 for i in range(len(holds)))  # fmt: skip
    rms = {r: (acc[r].metrics["force_rms_error_true_N"], force[r].metrics["force_rms_error_true_N"])
           for r in ratios}  # fmt: skip
    same = abs(rms[1.0][0] - rms[1.0][1]) <= 0.05 * rms[1.0][1]
    stable = all(bool(log.metrics["stable"]) for log in acc.values())
    ok = spread < 0.05 and same and stable
    said = (
        "; ".join(
            f"r = {r:g}: hold errors acceleration {', '.join(f'{e:+.2f}' for e in acc_err[r])} N, "
            f"force {', '.join(f'{e:+.2f}' for e in force_err[r])} N; RMS {rms[r][0]:.2f} / "
            f"{rms[r][1]:.2f} N"
            for r in ratios
        )
        + f"; the acceleration law's spread over r {spread:.3f} N"
    )
    return Claim("§8.3", "acceleration-feedback impedance: its holds are its spring's, at any "
                 "target mass", "impedance control is P control in disguise (eq. 6.6)",
                 said, ok)  # fmt: skip


@CLAIMS.claim("acceleration_impact", "§8.3")
def acceleration_impact() -> Claim:
    """Impact at 0.75 m/s (Fig. 6.12's approach). Force feedback at r = 0.25 keeps contact
    (the thesis' best); acceleration feedback cannot go there (r > 0.5, above) and at r = 0.25
    chatters. At r = 0.6, near its bound, it holds the surface after the impact with at most
    the two bounces the metric allows; its peak is printed beside force feedback's at the
    same ratio. The averaged velocity differenced instead of an accelerometer (what the
    thesis had) does not chatter at r = 0.25 (its five-cycle lag filters the delay's pole
    away) but bounces, with a higher peak: printed, not asserted."""
    force25 = _force_run(FORCE_IMPACT, 0.25).metrics
    acc25 = _acc_run(ACC_IMPACT, 0.25).metrics
    acc60, force60 = _acc_run(ACC_IMPACT, 0.6), _force_run(FORCE_IMPACT, 0.6)
    diff25 = _acc_run(ACC_IMPACT, 0.25, 'controller.gains.contact_gains.acceleration="differenced"')

    def peak(log: RunLog) -> float:
        return float(np.max(log.arrays["force_true_N"]))

    ok = (
        force25["contact_losses"] == 0
        and acc25["contact_losses"] >= 10
        and bool(acc60.metrics["stable"])
        and diff25.metrics["contact_losses"] < 10
    )
    said = (
        f"force feedback r = 0.25: contact losses {force25['contact_losses']}; acceleration "
        f"r = 0.25: {acc25['contact_losses']} (chatter); r = 0.6: acceleration "
        f"{acc60.metrics['contact_losses']} losses, peak {peak(acc60):.0f} N; force "
        f"{force60.metrics['contact_losses']}, {peak(force60):.0f} N; differenced velocity "
        f"r = 0.25: {diff25.metrics['contact_losses']} losses, peak {peak(diff25):.0f} N"
    )
    return Claim("§8.3", "at impact, force feedback reaches the heavy target an accelerometer "
                 "cannot", "best Λ M⁻¹ ≈ 0.25 at impact (Fig. 6.12)", said, ok)  # fmt: skip


# -- a second arm, geared (the Panda) ------------------------------------------------------

PANDA_TRACKING = "ch8_panda_tracking"
PANDA_IMPACT = "ch8_panda_impact"
DD_TRACKING = "ch6_fig6_2_integral"
DD_IMPACT = "ch6_fig6_13_impact_transition"
#: The surfaces of the stability map [N/m]: the soft one, between, and the stiff one of the
#: adaptive claims.
MAP_STIFFNESSES_N_PER_M = (13000.0, 40000.0, 100000.0)
#: A hold of 20 N for 2 s at each point of the map (a ring grows or dies within it).
_MAP_HOLD = ("duration_s=2.0", "reference.force.segments=[{start_s=0.0,force_N=20.0}]")
#: Bisection steps on K_fi per stiffness, from [_MAP_LOW, _MAP_HIGH] (a bracket of 1/32 of it).
_MAP_STEPS, _MAP_LOW, _MAP_HIGH = 5, 4.0, 260.0


@dataclass(frozen=True)
class ArmLimit:
    """One arm's integral-force stability limit at a surface stiffness: the simulation's
    bracket (stable at ``stable_k_fi``, not at ``unstable_k_fi``) and the scalar
    sampled-data model's limit (its m_A the arm's mass along the force)."""

    k3_N_per_m: float
    stable_k_fi: float
    unstable_k_fi: float
    model_k_fi: float | None


def _holds(scenario: str, k3: float, k_fi: float) -> bool:
    log = run_cached(scenario, *_MAP_HOLD, f"plant.environment_params.stiffness_N_per_m={k3}",
                     f"controller.gains.k_fi={k_fi:.6g}")  # fmt: skip
    return bool(log.metrics["stable"]) and log.metrics["contact_losses"] == 0


def arm_limits(scenario: str) -> list[ArmLimit]:
    """K_fi's limit on each of :data:`MAP_STIFFNESSES_N_PER_M` for ``scenario``'s arm, by
    bisection on the simulation (geometric: the limit spans decades), beside the model's."""

    out = []
    for k3 in MAP_STIFFNESSES_N_PER_M:
        lo, hi = _MAP_LOW, _MAP_HIGH
        for _ in range(_MAP_STEPS):
            mid = float(np.sqrt(lo * hi))
            lo, hi = (mid, hi) if _holds(scenario, k3, mid) else (lo, mid)
        sets = overlaid(*_MAP_HOLD, f"plant.environment_params.stiffness_N_per_m={k3}")
        model = loop_model(loop.build(load_scenario(scenario, sets)))
        out.append(ArmLimit(k3, lo, hi, model.stability_limit_gain("integral")))
    return out


@CLAIMS.claim("panda_stability_map", "§8.3")
def panda_stability_map() -> Claim:
    """K_fi's stability limit against k3 on both arms: the geared arm, heavier along z
    (3.8 kg beside 1.6), has the lower limit on every surface, and both limits rise with k3
    (§6.5: "a stiffer environment again permits higher gains"). The scalar
    sampled-data model (m_A the arm's mass along z) brackets the DD Arm II's limit; on the
    geared arm it is conservative (asserted only below the simulation): two things it lacks
    damp the ring there, the joints' Coulomb friction (frictionless, the simulated limit on
    the soft surface falls from 25-28 to 17.6-18.1) and the x, y and orientation PDs, which
    the inertia's coupling (Λ is not diagonal on the Panda) brings into the force axis."""
    dd, panda = arm_limits(DD_TRACKING), arm_limits(PANDA_TRACKING)
    lower = all(p.unstable_k_fi <= d.stable_k_fi * 1.01 for d, p in zip(dd, panda, strict=True))
    rising = all(a.stable_k_fi < b.stable_k_fi for arm in (dd, panda) for a, b in pairwise(arm))
    dd_model = all(
        d.model_k_fi is not None and 0.7 * d.stable_k_fi <= d.model_k_fi <= 1.4 * d.unstable_k_fi
        for d in dd
    )
    conservative = all(p.model_k_fi is not None and p.model_k_fi < p.unstable_k_fi for p in panda)

    def row(limits: list[ArmLimit]) -> str:
        return ", ".join(
            f"k3 {x.k3_N_per_m:.0f}: {x.stable_k_fi:.1f}-{x.unstable_k_fi:.1f} (model "
            f"{x.model_k_fi:.1f})"
            if x.model_k_fi is not None
            else f"k3 {x.k3_N_per_m:.0f}: –"
            for x in limits
        )

    said = f"K_fi limit, simulated (scalar model): DD Arm II {row(dd)}; Panda {row(panda)}"
    return Claim("§8.3", "a geared arm, heavier along the force, has the lower K_fi limit on "
                 "every surface", "different manipulators having different drive systems",
                 said, lower and rising and dd_model and conservative)  # fmt: skip


@CLAIMS.claim("panda_tracking", "§8.3")
def panda_tracking() -> Claim:
    """The chapter-6 force-tracking reference (Fig. 6.2: 10 N, 20 N, a 5 N/s ramp, 30 N)
    under integral control K_fi = 15 on both arms: the geared arm tracks it too, steps to
    within 0.1 N steady, the ramp with a constant lag (type 1, §6.2.2), no contact lost; its
    joint friction (Coulomb, up to 0.64 N·m) is what the integral removes."""
    panda = run_cached(PANDA_TRACKING)
    dd = run_cached(DD_TRACKING)

    p, d = panda.metrics["segments"], dd.metrics["segments"]
    steps_ok = all(abs(s["steady_error_N"]) < 0.1 for s in p if s["kind"] == "hold")
    ok = bool(panda.metrics["stable"]) and panda.metrics["contact_losses"] == 0 and steps_ok
    said = (
        "steady errors per segment [N], Panda "
        + ", ".join(f"{s['steady_error_N']:+.3f}" for s in p)
        + "; DD Arm II "
        + ", ".join(f"{s['steady_error_N']:+.3f}" for s in d)
        + f"; RMS error {panda.metrics['force_rms_error_true_N']:.2f} N against "
        f"{dd.metrics['force_rms_error_true_N']:.2f} N; Panda contact losses "
        f"{panda.metrics['contact_losses']}"
    )
    return Claim("§8.3", "integral force control tracks the chapter-6 reference on a geared "
                 "arm too", "Fig. 6.2: integral control tracks best", said, ok)  # fmt: skip


@CLAIMS.claim("panda_impact", "§8.3")
def panda_impact() -> Claim:
    """Impact at 0.5 m/s, impact control K_fp = −0.75 (ch. 5). The DD Arm II keeps contact
    at K_v = 10; the geared arm, 2.4 times heavier along z, does not: the impact's damping
    ratio (K_v + c3) / 2√(m k3 (1 + K_fp)) falls from 0.24 to 0.16 and it bounces off once.
    With K_v = 40 (its scenario's) it keeps contact. A more negative K_fp does not help (it
    chatters): it softens the contact's spring but adds no damping."""
    panda = run_cached(PANDA_IMPACT).metrics
    panda10 = run_cached(PANDA_IMPACT, "controller.gains.impact_gains.kv_Ns_per_m=10.0").metrics
    dd = run_cached(DD_IMPACT, "reference.path.speed_m_per_s=0.5").metrics
    ok = (
        panda["contact_losses"] == 0
        and bool(panda["stable"])
        and panda10["contact_losses"] >= 1
        and dd["contact_losses"] == 0
    )
    said = (
        f"contact losses: Panda K_v = 40 {panda['contact_losses']} (peak "
        f"{panda['peak_impact_force_N']:.0f} N), K_v = 10 {panda10['contact_losses']} (peak "
        f"{panda10['peak_impact_force_N']:.0f} N); DD Arm II K_v = 10 {dd['contact_losses']} "
        f"(peak {dd['peak_impact_force_N']:.0f} N)"
    )
    return Claim("§8.3", "impact control keeps a geared arm on the surface at 0.5 m/s, with "
                 "K_v raised for its mass", "K_fp = −0.75: no contact loss (Fig. 6.13)",
                 said, ok)  # fmt: skip


def chapter8_figures(out_dir: Path) -> list[Path]:
    """The identification figure (both changing surfaces), the soft sensor's limits and the
    two arms' K_fi limits against k3."""
    from ddarm.viz.identification import identification_figure  # lazy: defers matplotlib

    panels = []
    margin = 0.5
    for scenario in (STIFFENING, SOFTENING):
        _, ad = adaptive_run(scenario, fixed=False)
        _, fx = adaptive_run(scenario, fixed=True)
        law = loop.build(load_scenario(scenario, overlaid())).controller
        assert isinstance(law, AdaptiveIntegralController)
        margin = law.gains.margin
        panels.append((scenario, ad.arrays, fx.arrays, FIXED_K_FI[scenario], law.predicted_limit))
    paths = [identification_figure(panels, _true_stiffness, margin,
                                   out_dir / "ch8_adaptive_identification.png")]  # fmt: skip
    paths.append(_soft_sensor_figure(out_dir / "ch8_soft_sensor_limits.png"))
    paths.append(_arm_map_figure(out_dir / "ch8_panda_stability_map.png"))
    return paths


def _arm_map_figure(path: Path) -> Path:
    """K_fi's limit against k3 on both arms: the simulation's brackets and the scalar
    sampled-data model's limits (:func:`arm_limits`)."""
    from ddarm.viz.chapter8_plots import ArmLimits, arm_limits_figure  # lazy: defers matplotlib

    arms = []
    for scenario, label in (
        (DD_TRACKING, "DD Arm II (direct drive)"), (PANDA_TRACKING, "Panda (geared, 7 joints)")
    ):  # fmt: skip
        limits = arm_limits(scenario)
        arms.append(ArmLimits(
            label,
            np.array([x.k3_N_per_m for x in limits]),
            np.array([x.stable_k_fi for x in limits]),
            np.array([x.unstable_k_fi for x in limits]),
            np.array([x.model_k_fi if x.model_k_fi is not None else np.nan for x in limits]),
        ))  # fmt: skip
    return arm_limits_figure(arms, path)


def _soft_sensor_figure(path: Path) -> Path:
    """P's, PD's and I's limits on each sensor, and what the derivative buys."""
    from ddarm.viz.chapter8_plots import soft_sensor_figure  # lazy: defers matplotlib

    table = soft_sensor_table()
    names = [s for s, _ in SENSORS]
    limits = {
        law: [table[s][law].limit for s in names] for law in ("proportional", "pd", "integral")
    }
    return soft_sensor_figure(names, limits, path)


__all__ = [
    "CLAIMS",
    "SENSORS",
    "AdaptiveRun",
    "ArmLimit",
    "SoftSensorLaw",
    "adaptive_run",
    "arm_limits",
    "chapter8_figures",
    "derivative_gain",
    "soft_sensor_table",
]
