"""Online identification of the environment (issue 16, part 1): the three-stage recursive
least squares of ddarm.control.estimation on synthetic contacts whose truth is known, and the gain
scheduling law that reads it (ddarm.control.adaptive)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ddarm.analysis.sampled import stiffness_schedule
from ddarm.control.adaptive import AdaptiveIntegralController, AdaptiveIntegralGains
from ddarm.control.estimation import EnvironmentRLS
from ddarm.control.hybrid import ExplicitForceLaw
from ddarm.errors import InputError
from ddarm.run import loop
from ddarm.run.loop_model import loop_model
from ddarm.scenario import load_scenario

T = 1 / 300
P0 = 0.3e-3  # the surface's rest point, beyond where contact is detected [m]


def _contact(k: np.ndarray, c: float, p: np.ndarray, seed: int = 1) -> np.ndarray:
    """f = k (p − p0) + c ṗ + 0.1 N of white noise (the sensor's)."""
    v = np.gradient(p, T)
    return k * (p - P0) + c * v + np.random.default_rng(seed).normal(0, 0.1, len(p))


def _feed(rls: EnvironmentRLS, p: np.ndarray, f: np.ndarray) -> list:
    v = np.gradient(p, T)
    rls.start(float(p[0]))
    out = []
    for i in range(len(p)):
        rls.update(float(p[i]), float(v[i]), float(f[i]))
        out.append(rls.estimate)
    return out


def test_a_ramp_finds_the_rest_point_then_the_stiffness():
    """A 0.5 s ramp into a 20 000 N/m surface, then a 1 s hold. The rest point comes from
    the ramp, off by what stage 1 leaves out: the damping force c ṗ read as spring, c ṗ / k
    = 25 × 2 mm/s / 20 000 = 2.5 µm, to 1 µm (the noise's 0.1 N is 5 µm a sample, over 140).
    k_e to 0.5 % with its σ covering the truth; c_e, with nothing moving in the hold, is
    reported as unidentified (inf or wide)."""
    t = np.arange(0, 1.5, T)
    p = P0 + 0.02e-3 + np.minimum(t / 0.5, 1.0) * 1.0e-3
    f = _contact(np.full_like(t, 2e4), 25.0, p)
    est = _feed(EnvironmentRLS(rest_samples=140), p, f)[-1]
    assert est.rest_point_m == pytest.approx(P0 - 25.0 * 2e-3 / 2e4, abs=1e-6)
    assert est.stiffness_N_per_m == pytest.approx(2e4, rel=5e-3)
    assert abs(est.stiffness_N_per_m - 2e4) < 3 * est.stiffness_std_N_per_m + 20
    assert not est.damping_std_Ns_per_m < 25.0  # a hold cannot show a 25 N·s/m damping


def test_motion_identifies_the_damping():
    """With the penetration moving (±0.5 mm at 3 Hz, 9 mm/s) the damping is seen: a
    300 N·s/m surface to 10 %, its σ covering the truth. k_e stays within 3 %: its ratio
    carries c ṗ / (p − p0), whose swing (±2.8 N on 0.5-1.5 mm) averages out over a cycle,
    and the forgetting's memory (100 samples) is about one."""
    t = np.arange(0, 3.0, T)
    p = P0 + 0.02e-3 + np.minimum(t / 0.5, 1.0) * 1.0e-3
    p = p + np.where(t > 0.6, 0.5e-3 * np.sin(2 * np.pi * 3 * (t - 0.6)), 0.0)
    f = _contact(np.full_like(t, 2e4), 300.0, p)
    est = _feed(EnvironmentRLS(rest_samples=140, damping_min_speed_m_s=2e-3), p, f)[-1]
    assert est.damping_Ns_per_m == pytest.approx(300.0, rel=0.1)
    assert abs(est.damping_Ns_per_m - 300.0) < 3 * est.damping_std_Ns_per_m + 5
    assert est.stiffness_N_per_m == pytest.approx(2e4, rel=0.03)


def test_a_stiffening_surface_is_followed_at_the_forgetting_rate():
    """The surface stiffens from 13 000 to 100 000 N/m in a step under a held 20 N: the
    estimate follows at the forgetting factor's rate, (1 − λ) per sample on the ratio
    f / (p − p0): within 2 % after ln(2000 / 87 000) / ln λ ≈ 375 samples at λ = 0.99."""
    t = np.arange(0, 3.0, T)
    ramp = np.minimum(t / 0.5, 1.0)
    k = np.where(t < 1.0, 13000.0, 1e5)
    f_target = 20.0 * ramp
    p = P0 + 0.02e-3 + f_target / k
    f = _contact(k, 0.0, p)
    out = _feed(EnvironmentRLS(0.99, rest_samples=140), p, f)
    i_step = int(1.0 / T)
    assert out[i_step - 1].stiffness_N_per_m == pytest.approx(13000, rel=0.01)
    after = int(math.log(2000 / 87000) / math.log(0.99)) + 10
    assert out[i_step + after].stiffness_N_per_m == pytest.approx(1e5, rel=0.02)
    halfway = out[i_step + 69].stiffness_N_per_m  # 0.99 ** 69 = 0.5: at least half the way
    assert halfway > 13000 + 0.5 * 87000


def test_the_estimator_refuses_bad_settings_and_samples_before_a_contact():
    with pytest.raises(ValueError, match="forgetting"):
        EnvironmentRLS(forgetting=1.5)
    with pytest.raises(ValueError, match="rest_samples"):
        EnvironmentRLS(rest_samples=1)
    with pytest.raises(RuntimeError, match="start"):
        EnvironmentRLS().update(0.0, 0.0, 1.0)


def test_a_retuned_integral_does_not_bump():
    """ExplicitForceLaw.retune_integral keeps K_fi ∫e: after a change of K_fi from 15 to 60
    the term is unchanged, and the next tick (no error) commands what the old gain would
    have: the integrator's pending step T e_{k−1} at the gain it was taken with."""
    law = ExplicitForceLaw(0.0, 0.0, 15.0, 0.0, T)
    f_c, zero = np.array([0.0, 0.0, 20.0]), np.zeros(3)
    for _ in range(50):
        law(f_c, np.array([0.0, 0.0, 12.0]), zero)
    before = law.k_fi * law.integral[2]
    law.retune_integral(60.0)
    assert law.k_fi * law.integral[2] == pytest.approx(before, rel=1e-12)
    nxt = law(f_c, f_c, zero)[2]  # zero error: only the last tick's step comes in
    assert nxt == pytest.approx(before + 15.0 * T * 8.0, rel=1e-12)


def test_the_law_schedules_on_the_scenarios_own_loop_model():
    """The simulation hands the law its loop model; the schedule is that model's limits on
    the grid (stiffness_schedule, not a table of its own), interpolated between; the safe
    limit over an interval is its lowest."""
    sim = loop.build(load_scenario("ch8_adaptive_stiffening"))
    law = sim.controller
    assert isinstance(law, AdaptiveIntegralController)
    ks, limits = law.schedule()
    g = law.gains
    assert len(ks) == g.schedule_points and ks[0] == g.schedule_min_N_per_m
    model = loop_model(sim)
    assert tuple(limits) == stiffness_schedule(model, "integral", tuple(float(k) for k in ks))
    assert law.predicted_limit(float(ks[5])) == pytest.approx(limits[5], rel=1e-12)
    assert law.safe_limit(float(ks[3]), float(ks[9])) == pytest.approx(min(limits[3:10]))
    at_13000 = law.predicted_limit(13000.0)
    assert at_13000 == pytest.approx(29.8, abs=1.0)  # the soft surface's I limit (ch3)


def test_a_law_without_its_model_says_so():
    """Built outside a simulation, the law has no loop model to schedule on: the first
    contact says what it needs."""
    law = AdaptiveIntegralController(AdaptiveIntegralGains())
    with pytest.raises(InputError, match="sampled-data loop model"):
        law.schedule()


def test_the_run_records_the_laws_telemetry():
    """The law's telemetry is in the log as law_<name> columns, one value a tick: the
    estimate appears at the contact, K_fi starts at the gains' k_fi."""
    sim = loop.build(load_scenario("ch8_adaptive_stiffening", ["duration_s=1.5"]))
    log = sim.run()
    a = log.arrays
    for name in AdaptiveIntegralController.telemetry:
        assert a[f"law_{name}"].shape == a["t_s"].shape
    assert a["law_k_fi_per_s"][0] == 15.0
    k_hat = a["law_stiffness_estimate_N_per_m"]
    assert np.isnan(k_hat[0]) and k_hat[-1] == pytest.approx(13000, rel=0.05)


@pytest.mark.parametrize(
    ("key", "value"), [("margin", 1.5), ("forgetting", 0.5), ("k_fi_max", 1.0)]
)
def test_adaptive_gains_are_checked(key, value):
    with pytest.raises(ValueError, match=key):
        AdaptiveIntegralGains(**{key: value})
