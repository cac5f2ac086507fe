"""Fault injection (issue 13, part 6): each fault of ``[faults]`` takes effect as specified,
runs stay deterministic per seed, a run without faults is unchanged, and ``ddarm
robustness`` runs the suite."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from ddarm.cli.app import app
from ddarm.dynamics import ArmModel
from ddarm.errors import ScenarioError
from ddarm.run import loop
from ddarm.scenario import load_scenario
from ddarm.sensing.force_sensor import ForceSensor, ForceSensorParams

HOLD = [  # integral force control holding 20 N on the soft surface
    "duration_s=2.0",
    "reference.force.segments=[{start_s=0.0, force_N=20.0}]",
]
SETS = [arg for s in HOLD for arg in ("--set", s)]
LATE = 1.0  # [s] the hold is steady from here (the step at 0 has settled)


def _run(*faults: str, scenario: str = "ch6_fig6_2_integral", base=HOLD):
    sim = loop.build(load_scenario(scenario, [*base, *faults]))
    return sim, sim.run()


@pytest.fixture(scope="module")
def baseline():
    return _run()


def _late(log):
    return log.arrays["t_s"] >= LATE


def test_a_run_without_faults_is_unchanged_by_an_all_default_faults_table(baseline):
    """``[faults]`` at its defaults is no fault: bit for bit the run without the table."""
    _, log = _run("faults.force_noise_scale=1.0", "faults.torque_limit_scale=1.0")
    for key, a in baseline[1].arrays.items():
        assert np.array_equal(a, log.arrays[key]), key


def test_dropout_holds_the_last_sample_and_loses_the_stated_share():
    """A lost sample leaves the last one held (unit), and over a run the share of samples
    seen is 1 − p within four binomial standard deviations; the reading's age then exceeds
    a sample period, which it never does without dropout."""
    params = ForceSensorParams(stiffness_N_per_m=1e4, rate_hz=400.0)
    dropped = np.array([False, False, True, True, False])
    s = ForceSensor(params, np.zeros((5, 3)), dropped)
    s.reset(np.array([0.0, 0.0, -1e-3]))
    s.sample(np.array([0.0, 0.0, -2e-3]), 0.0025)
    assert s.held_N[2] == pytest.approx(20.0) and s.held_time_s == 0.0025
    s.sample(np.array([0.0, 0.0, -3e-3]), 0.005)  # lost
    s.sample(np.array([0.0, 0.0, -4e-3]), 0.0075)  # lost
    assert s.held_N[2] == pytest.approx(20.0) and s.held_time_s == 0.0025
    s.sample(np.array([0.0, 0.0, -5e-3]), 0.01)
    assert s.held_N[2] == pytest.approx(50.0)

    p = 0.5
    _, log = _run(f"faults.force_dropout_p={p}")
    t, age = log.arrays["t_s"], log.arrays["force_age_s"]
    seen = len(np.unique(np.round(t - age, 9)))  # the distinct samples the loop read
    n = 2.0 * 400  # samples taken over the run
    assert abs(seen / n - (1 - p)) < 4 * math.sqrt(p * (1 - p) / n) + 300 / n  # 300 ticks
    assert age.max() > 2 / 400
    _, clean = _run()
    assert clean.arrays["force_age_s"].max() <= 1 / 400 + 1e-9


def test_latency_makes_every_reading_at_least_that_old():
    """With 20 ms latency the reading is never younger than 20 ms and at most 20 ms plus
    one sample period plus one tick old (a sample is seen at the first tick after it is
    due)."""
    _, log = _run("faults.force_latency_ms=20")
    age = log.arrays["force_age_s"][30:]  # after the first 20 ms the start sample is gone
    assert age.min() >= 0.020 - 1e-9
    assert age.max() <= 0.020 + 1 / 400 + 1 / 300 + 1e-9


def test_bias_and_drift_shift_the_reading_along_the_force_direction():
    """The reading is the true force plus bias + drift · t (noise aside): the integral law
    then holds the measured force at 20 N, so the true force sits ``bias`` below it."""
    _, log = _run("faults.force_bias_N=2.0")
    late = _late(log)
    gap = log.arrays["force_meas_N"][late] - log.arrays["force_true_N"][late]
    assert gap.mean() == pytest.approx(2.0, abs=0.02)  # 0.1 N noise over 300 ticks
    assert log.arrays["force_true_N"][late].mean() == pytest.approx(18.0, abs=0.05)
    _, log = _run("faults.force_bias_N=1.0", "faults.force_drift_N_per_s=3.0")
    late = _late(log)
    t = log.arrays["t_s"][late]
    gap = log.arrays["force_meas_N"][late] - log.arrays["force_true_N"][late]
    slope, offset = np.polyfit(t, gap, 1)
    assert slope == pytest.approx(3.0, abs=0.1) and offset == pytest.approx(1.0, abs=0.15)


def test_noise_scale_multiplies_the_noise(baseline):
    """The reading's scatter about the true force grows with the noise scale: 20 times the
    0.1 N noise is a 2 N standard deviation (the sample-and-hold lag adds little)."""
    _, log = _run("faults.force_noise_scale=20")
    late = _late(log)
    gap = log.arrays["force_meas_N"][late] - log.arrays["force_true_N"][late]
    assert gap.std() == pytest.approx(2.0, rel=0.12)
    base = baseline[1]
    b = base.arrays["force_meas_N"][_late(base)] - base.arrays["force_true_N"][_late(base)]
    assert b.std() < 0.2


def test_calibration_scales_the_reading(baseline):
    """The sensor reads ``c`` times the force it carries: the measured force less the
    compensated weight is c times the true force less it."""
    sim, log = _run("faults.force_calibration=1.25")
    w = float(sim.sensors.weight_compensation_N @ np.array([0.0, 0.0, -1.0]))
    late = _late(log)
    meas = log.arrays["force_meas_N"][late].mean() - w
    true = log.arrays["force_true_N"][late].mean() - w
    assert meas / true == pytest.approx(1.25, rel=0.01)


def test_resolver_bits_quantize_the_joints():
    """10-bit resolvers: every revolute reading is a multiple of 2π / 1024."""
    _, log = _run("faults.resolver_bits=10")
    q = log.arrays["q_meas"][:, 0]
    steps = q / (2 * math.pi / 2**10)
    assert np.allclose(steps, np.round(steps), atol=1e-6)
    assert len(np.unique(q)) < len(q)


def test_torque_ripple_is_the_stated_fraction_of_each_torque():
    """τ_delivered = τ (1 + a sin(2π θ / period)) on every motor, θ its joint coordinate (a
    revolute joint's period in rad, a prismatic one's in m)."""
    sim = loop.build(load_scenario("ch6_fig6_2_integral", [*HOLD, "faults.torque_ripple=0.2"]))
    plant = sim.plant
    faults = sim.plant_faults
    assert faults is not None and faults.active
    m = plant.model
    plant.data.ctrl[:] = np.arange(1.0, 7.0)
    theta = np.array([plant.data.qpos[m.jnt_qposadr[m.actuator_trnid[i, 0]]] for i in range(6)])
    slide = np.array([m.jnt_type[m.actuator_trnid[i, 0]] == 2 for i in range(6)])  # mjJNT_SLIDE
    period = np.where(slide, 0.005, 0.2618)
    faults.before_step(0.0)
    want = np.arange(1.0, 7.0) * (1 + 0.2 * np.sin(2 * np.pi * theta / period))
    assert np.allclose(plant.data.ctrl, want, rtol=1e-12)
    _, log = _run("faults.torque_ripple=0.2")
    _, clean = _run()
    assert not np.array_equal(log.arrays["qpos"], clean.arrays["qpos"])  # the loop applies it


def test_torque_saturation_clamps_at_the_stated_fraction():
    """The motors saturate at ``torque_limit_scale`` of their limits: no commanded torque
    exceeds it, and the run clamps."""
    sim, log = _run("faults.torque_limit_scale=0.02")
    limit = sim.plant.model.actuator_ctrlrange[:, 1] * 0.02
    tau = np.abs(log.arrays["tau_Nm"])
    assert (tau <= limit + 1e-12).all()
    assert log.metrics["torque_clamp_ticks"] > 0
    assert np.isclose(tau, limit).any()


def test_model_inertia_and_tool_mass_errors_change_the_controllers_model():
    """The controller's model (not the plant): its mass matrix is (1 + e) times the true
    model's, and extra tool mass m adds m·g to the gravity torque of the vertical joint."""
    q = np.array([0.3, 1.2, 0.05, 0.1, 0.2, 0.3])
    a, b = ArmModel(), ArmModel(inertia_scale=1.3)  # links and rotors alike
    assert np.allclose(b.mass_matrix(q), 1.3 * a.mass_matrix(q), rtol=1e-12, atol=1e-12)
    assert np.allclose(b.gravity(q), 1.3 * a.gravity(q), rtol=1e-12, atol=1e-12)
    sim, _ = _run("faults.model_inertia_error=0.3", "faults.model_tool_mass_error_kg=0.5")
    ref, _ = _run()
    # g: 1.3 times the links' weight; the tool masses (imperfection and fault) are unscaled
    g_ref, g_err = ref.arm.gravity(q), sim.arm.gravity(q)
    imperfection = 0.125  # plant.imperfections.model_tool_mass_error_kg
    links = g_ref[2] - imperfection * 9.81  # the prismatic z joint carries all below it
    assert g_err[2] == pytest.approx(1.3 * links + (imperfection + 0.5) * 9.81, abs=1e-6)
    assert sim.plant.model.body_mass.sum() == ref.plant.model.body_mass.sum()  # not the plant


def test_environment_stiffness_drifts_over_the_run_and_resets():
    """k(t) = k0 (1 + r (t − start)) after ``start``, at least 1 N/m; the plant's spring
    follows it tick by tick, and a reset restores k0."""
    sim = loop.build(
        load_scenario(
            "ch6_fig6_2_integral",
            [*HOLD, "faults.environment_stiffness_drift_per_s=2.0",
             "faults.environment_drift_start_s=0.5"],
        )
    )  # fmt: skip
    faults = sim.plant_faults
    assert faults is not None
    m, lay = sim.plant.model, sim.plant.layout
    j = int(m.dof_jntid[lay.env_dof])
    k0 = float(m.jnt_stiffness[j])
    assert faults.stiffness_at(0.3) == k0
    assert faults.stiffness_at(1.5) == pytest.approx(k0 * 3.0)
    sim.run()
    assert float(m.jnt_stiffness[j]) == pytest.approx(k0 * (1 + 2.0 * (2.0 - 1 / 300 - 0.5)))
    sim.reset()
    assert float(m.jnt_stiffness[j]) == k0
    sim2 = loop.build(load_scenario("press_soft", ["faults.environment_stiffness_drift_per_s=-1"]))
    assert sim2.plant_faults is not None and sim2.plant_faults.stiffness_at(5.0) == 1.0


def test_environment_drift_holds_after_its_end():
    """With ``environment_drift_end_s`` the stiffness ramps from start to end, then holds:
    13 000 → 100 000 N/m over one second; an end before the start is refused by name."""
    r = 87000 / 13000
    sim = loop.build(load_scenario("ch6_fig6_2_integral", [
        f"faults.environment_stiffness_drift_per_s={r}", "faults.environment_drift_start_s=2",
        "faults.environment_drift_end_s=3"]))  # fmt: skip
    f = sim.plant_faults
    assert f is not None
    assert f.stiffness_at(1.9) == 13000.0 and f.stiffness_at(2.5) == pytest.approx(56500.0)
    assert f.stiffness_at(3.0) == pytest.approx(1e5) and f.stiffness_at(9.0) == pytest.approx(1e5)
    with pytest.raises(ScenarioError, match="environment_drift_end_s"):
        load_scenario("ch6_fig6_2_integral", ["faults.environment_drift_start_s=2",
                                              "faults.environment_drift_end_s=1"])  # fmt: skip


def test_faulted_runs_are_deterministic_per_seed():
    """The same seed gives the same faulted run, bit for bit (dropout and noise drawn from
    it); another seed loses other samples."""
    faults = ["faults.force_dropout_p=0.4", "faults.force_noise_scale=5"]
    _, a = _run(*faults)
    _, b = _run(*faults)
    for key in a.arrays:
        assert np.array_equal(a.arrays[key], b.arrays[key]), key
    _, c = _run(*faults, "seed=7")
    assert not np.array_equal(a.arrays["force_age_s"], c.arrays["force_age_s"])


def test_force_faults_need_the_dd_arm_sensors_and_fault_keys_are_checked():
    with pytest.raises(ScenarioError, match=r"faults: force_bias_N: .*need sensors\.model"):
        load_scenario("press_soft", ["sensors.model=ideal", "faults.force_bias_N=1"])
    with pytest.raises(ScenarioError, match=r"faults\.force_dropout_p"):
        load_scenario("press_soft", ["faults.force_dropout_p=1.5"])
    with pytest.raises(ScenarioError, match=r"faults\.colour"):
        load_scenario("press_soft", ["faults.colour=1"])
    with pytest.raises(ScenarioError, match="needs a mounted environment"):
        loop.build(
            load_scenario(
                "press_soft",
                ["plant.environment=none", "faults.environment_stiffness_drift_per_s=1"],
            )
        )


def test_a_sweep_varies_a_fault(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(
        app,
        ["sweep", "ch6_fig6_2_integral", *SETS,
         "--grid", "faults.force_bias_N=0,2", "--json", "--no-figures", "--workers", "1"],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    rows = json.loads(r.stdout)
    true = [row["steady_force_true_N"] for row in rows]
    assert true[0] - true[1] == pytest.approx(2.0, abs=0.05)


def test_robustness_runs_the_suite_and_writes_its_table_and_plot(tmp_path, monkeypatch):
    """``ddarm robustness`` runs the baseline and every fault at two levels, writes the rows
    and the figure whole, and prints which runs stay stable; a fault that biases the sensor
    shows in the true-force error, not in the measured force."""
    from ddarm.batch import robustness as rb

    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(app, ["robustness", "ch6_fig6_2_integral", *SETS, "--workers", "2"])
    assert r.exit_code == 0, r.output
    assert "stable under" in r.output and "force bias 3 N" in r.output
    rows = json.loads((tmp_path / "out" / "robustness" / "robustness.json").read_text())
    assert len(rows) == 1 + 2 * len(rb.SUITE)
    assert rows[0]["fault"] == "none" and rows[0]["stable"]
    by = {row["label"]: row for row in rows}
    base, bias = rows[0], by["force bias 3 N"]
    assert bias["force_rms_error_true_N"] > base["force_rms_error_true_N"] + 1.0
    assert bias["steady_force_true_N"] == pytest.approx(base["steady_force_true_N"] - 3.0, abs=0.1)
    png = (tmp_path / "out" / "robustness" / "robustness.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 10_000
    bad = CliRunner().invoke(app, ["robustness", "ch6_fig6_2_integral", "--workers", "0"])
    assert bad.exit_code == 2
    # ddarm deletes only what it wrote (issue 25): a user's folder is refused before anything
    # runs; a user's file in ddarm's own folder survives the next suite's outputs
    (tmp_path / "paper").mkdir()
    (tmp_path / "paper" / "thesis.tex").write_text("mine")
    bad = CliRunner().invoke(app, ["robustness", "ch6_fig6_2_integral", "--out", "paper"])
    assert bad.exit_code == 2 and "did not write" in bad.output
    assert [p.name for p in (tmp_path / "paper").iterdir()] == ["thesis.tex"]
    (tmp_path / "out" / "robustness" / "notes.md").write_text("mine")
    monkeypatch.setattr(rb, "run", lambda *a, **k: rows)
    again = CliRunner().invoke(app, ["robustness", "ch6_fig6_2_integral", *SETS])
    assert again.exit_code == 0, again.output
    assert (tmp_path / "out" / "robustness" / "notes.md").read_text() == "mine"
    assert (tmp_path / "out" / "robustness" / "robustness.png").read_bytes().startswith(b"\x89PNG")
    bad = CliRunner().invoke(
        app, ["robustness", "ch6_fig6_2_integral", "--set", "faults.force_bias_N=1"]
    )  # the baseline would not be fault-free
    assert bad.exit_code == 2 and "sets the faults itself" in bad.output
