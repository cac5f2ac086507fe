"""The sampled-data loop model of a scenario (issue 14, part 1): the fourth-order plant under
the loop's zero-order hold, its force sensor's sample schedule, the velocity window, the
torque scale and the law's own integrator; stability from the monodromy's spectral radius.
The limits against the simulated arm are the ch3 claims (tests/reproductions)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from ddarm.cli.app import app
from ddarm.run import loop
from ddarm.run.models import sampled_loop
from ddarm.scenario import load_scenario

HOLD = ["duration_s=2.5", "reference.force.segments=[{start_s=0.0, force_N=20.0}]"]


def test_the_model_takes_the_loops_own_schedule_and_integrator():
    """Its sample offsets are the loop's schedule (3 ticks for 4 samples at 300 / 400 Hz) and
    its integrator the controller's filter, not restatements."""
    m = sampled_loop("ch6_fig6_2_integral")
    sim = loop.build(load_scenario("ch6_fig6_2_integral"))
    steps, _ = sim.sensors.force_schedule(3, sim.period_s, sim.plant.dt_s)
    assert m.sample_offsets_s == tuple(j * sim.plant.dt_s for j in steps)
    f = sim.controller.core.integrator
    assert m.integrator_b == tuple(f.b) and m.integrator_a == tuple(f.a)
    assert m.integrator_b == (0.0, pytest.approx(1 / 300)) and m.integrator_a == (1.0, -1.0)
    assert m.velocity_cycles == 5 and m.torque_scale == 0.97


@pytest.mark.parametrize(
    ("scenario", "law", "gain"),
    [("ch6_fig6_1_proportional", "proportional", 0.5), ("ch6_fig6_2_integral", "integral", 15.0)],
)
def test_the_models_law_is_its_controllers_tick_for_tick(scenario, law, gain):
    """The model's law (read off the controller's compiled kernel) against the controller's
    own force law, run on 200 ticks of random force samples and velocities from rest: the
    same commands to 1e-12 relative. And the model's velocity gain is the sensors' 1 / (n T)."""
    m = sampled_loop(scenario)
    sim = loop.build(load_scenario(scenario))
    core = sim.controller.core
    assert (core.k_fp, core.k_fi) == ((gain, 0.0) if law == "proportional" else (0.0, gain))
    d = m.law(law, gain)
    rng = np.random.default_rng(7)
    h, v = rng.normal(0, 20, 200), rng.normal(0, 0.05, 200)
    core.reset()
    z = np.zeros(len(d.out))
    for k in range(200):
        f_m, xd = np.array([h[k], 0.0, 0.0]), np.array([v[k], 0.0, 0.0])
        theirs = core(np.zeros(3), f_m, xd)[0]
        ours = d.meas * h[k] + d.vel * v[k] + d.out @ z
        z = d.state @ z + d.inp * h[k]
        assert ours == pytest.approx(theirs, rel=1e-12, abs=1e-12)
    assert d.vel == -core.kv
    assert m.velocity_gain_per_s == pytest.approx(1 / (5 * sim.period_s), rel=1e-15)
    assert m.velocity_gain_per_s == sim.sensors.velocity.inv_span_s[2]


def test_the_tap_ring_is_predicted():
    """The tap test's loop (open-loop force, K_v = 10: P at K_fp = 0): its slowest pair
    within 1 % in ω and 3 % in σ of the simulated ring (91.1 rad/s, −10.47 1/s, measured on
    the noise-free true force in tests/test_identification.py's way)."""
    from test_identification import _truth

    log = loop.run(loop.build(load_scenario("ch2_tap_test")))
    omega, sigma = _truth(log, 1.01)
    _, s = sampled_loop("ch2_tap_test").poles("proportional", 0.0)
    ring = s[np.argmax(s.real * (s.imag > 0) - 1e9 * (s.imag <= 0))]
    assert ring.imag == pytest.approx(omega, rel=0.01)
    assert ring.real == pytest.approx(sigma, rel=0.03)


def test_a_poles_growth_rate_is_the_simulated_holds():
    """At K_fp = 0.5 on the soft surface the model's least-damped pair decays at the rate the
    simulated 20 N hold does (−0.51 against −0.58 1/s)."""
    _, s = sampled_loop("ch6_fig6_1_proportional", HOLD).poles("proportional", 0.5)
    sets = [*HOLD, "controller.gains.k_fp=0.5"]
    log = loop.run(loop.build(load_scenario("ch6_fig6_1_proportional", sets)))
    assert float(s.real.max()) == pytest.approx(log.metrics["force_growth_rate_per_s"], abs=0.15)


def test_slower_sampling_costs_stability_and_ticks_without_a_sample_are_held():
    """At 150 Hz every other tick has no sample (the held one stays): the limit falls."""
    fast = sampled_loop("ch6_fig6_1_proportional")
    slow = sampled_loop("ch6_fig6_1_proportional", ["sensors.force_rate_hz=150"])
    assert None in slow.sample_offsets_s
    assert slow.stability_limit_gain("proportional") < fast.stability_limit_gain("proportional")


def test_analyze_discrete_adds_the_limit_and_poles(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(
        app,
        ["analyze", "--law", "proportional", "--plant", "ch6_fig6_1_proportional",
         "--gains", "0.25:0.75:3", "--discrete", "--json"],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)["discrete"]
    assert d["stability_limit_gain"] == pytest.approx(0.532, abs=0.002)
    radius = [p["spectral_radius"] for p in d["poles"]]
    assert radius[0] < 1 < radius[-1]  # stable at 0.25, unstable at 0.75
    assert all(len(p["z"]) == len(p["s"]) for p in d["poles"])
    bad = CliRunner().invoke(
        app, ["analyze", "--law", "low_pass", "--plant", "press_soft", "--discrete"]
    )
    assert bad.exit_code == 2 and "expected one of" in bad.output
    pd = CliRunner().invoke(app, ["analyze", "--law", "pd", "--plant", "ch6_fig6_1_proportional",
                                  "--set", "k_fd=0", "--discrete", "--json"])  # fmt: skip
    assert pd.exit_code == 0, pd.output  # PD without its derivative is P: P's limit
    pd_limit = json.loads(pd.stdout)["discrete"]["stability_limit_gain"]
    assert pd_limit == pytest.approx(d["stability_limit_gain"], rel=1e-8)
    bad = CliRunner().invoke(app, ["analyze", "--law", "proportional", "--discrete"])
    assert bad.exit_code == 2  # a thesis preset is no scenario


def test_prediction_draws_continuous_sampled_and_simulated_limits_side_by_side(tmp_path):
    """analyze --discrete --simulate: the simulated limit is the hold's growth rate's zero
    crossing (not the first unstable flag), within 5 % of the sampled-data limit, both far
    below the continuous one; prediction.png draws all three."""
    r = CliRunner().invoke(
        app,
        ["analyze", "--law", "proportional", "--plant", "ch6_fig6_1_proportional",
         "--gains", "0.45:0.6:4", "--discrete", "--simulate", "--out", str(tmp_path), "--json",
         *(x for s in HOLD for x in ("--set", s))],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    sim, sampled = d["simulated"], d["discrete"]["stability_limit_gain"]
    assert len(sim["growth_rate_per_s"]) == 4
    assert sim["growth_rate_zero_gain"] == pytest.approx(sampled, rel=0.05)
    assert 0.45 < sim["growth_rate_zero_gain"] < 0.6 < d["stability_limit_gain"]
    assert (tmp_path / "prediction.png").stat().st_size > 10_000


def test_the_simulated_limit_is_the_growth_rates_zero_crossing():
    from ddarm.studies.analyze import growth_rate_zero

    assert growth_rate_zero([0.5, 0.4, 0.6], [-1.0, -2.0, 1.0]) == pytest.approx(0.55)
    assert growth_rate_zero([0.4, 0.5, 0.6], [-2.0, None, 1.0]) == pytest.approx(0.4 + 0.2 * 2 / 3)
    assert growth_rate_zero([0.4, 0.5], [-2.0, -1.0]) is None  # no crossing: no limit
    assert growth_rate_zero([0.4, 0.5], [None, None]) is None
