"""Chapter 2: the simulated plant is the thesis' fourth-order plant (eq. 2.32, §2.7.4-2.7.5)."""

from __future__ import annotations

import numpy as np
import pytest

from ddarm.analysis import MODIFIED_2_7_5
from ddarm.run import loop
from ddarm.scenario import load_scenario
from ddarm.studies.convergence import study
from ddarm.studies.linearize import linearize_in_contact


def test_linearized_plant_poles_match_fourth_order_model():
    """Pressing 20 N on `soft` with K_v = 10 (ideal plant), the MuJoCo plant's environment pole
    pair is within 5 % and its slow sensor pole within 10 % of eq. 2.32's (§2.7.5 parameters)."""
    rs = load_scenario("ch2_tap_test", ["plant.ideal=true", "sensors.force_noise_N=0.0"])
    lin = linearize_in_contact(loop.build(rs))
    env_sim, env_model = lin.environment_pole(), MODIFIED_2_7_5.environment_pole()
    assert abs(env_sim - env_model) / abs(env_model) < 0.05, (env_sim, env_model)
    slow_sim, slow_model = lin.slow_sensor_pole(), MODIFIED_2_7_5.slow_sensor_pole()
    assert abs(slow_sim - slow_model) / abs(slow_model) < 0.10, (slow_sim, slow_model)
    # and it is the thesis' operating point: 20 N on the sensor plus the tool's weight
    assert abs(lin.equilibrium_force_N - (20.0 - 0.10 * 9.81)) < 0.01


def test_tap_test_oscillates_near_90_rad_s():
    """The tap test's decaying force oscillation is within 10 % of 90 rad/s (Fig. 2.22)."""
    log = loop.run(loop.build(load_scenario("ch2_tap_test")))
    assert log.ok
    w = log.metrics["oscillation_freq_rad_s"]
    assert abs(w - 90.0) / 90.0 < 0.10, w
    # the oscillation decays: the late envelope is far below the early one
    t, f = log.arrays["t_s"], log.arrays["force_true_N"]
    early = np.ptp(f[(t > 1.02) & (t < 1.2)])
    late = np.ptp(f[(t > 1.6) & (t < 1.8)])
    assert late < 0.2 * early
    assert log.metrics["contact_losses"] == 0  # struck softly: the tool stays on the surface


def test_open_loop_force_deficit():
    """Open-loop 20 N gives 18.6 ± 0.5 N on the default plant (§2.7.4) and 20 ± 0.1 N on the
    ideal plant (exact motors, exact model)."""
    real = loop.run(loop.build(load_scenario("press_soft")))
    ideal = loop.run(loop.build(load_scenario("press_soft", ["plant.ideal=true"])))
    assert abs(real.metrics["steady_force_meas_N"] - 18.6) <= 0.5, real.metrics
    assert abs(ideal.metrics["steady_force_meas_N"] - 20.0) <= 0.1, ideal.metrics


def test_time_step_convergence():
    """Peak and steady force of the press and of the tap test agree within 2 % at the default
    step (1/3000 s) and at half of it."""
    for row in study(1.0 / 3000.0):
        assert row.relative_difference < 0.02, row


def test_steel_time_step_convergence():
    """The steel press converges at 1/12000 s: peak and steady force agree with 1/24000 s
    within 2 %, and the stiff contact's chatter (seen at 1/3000 s) is gone."""
    from ddarm.studies.convergence import steel_study

    rows = {r.metric: r for r in steel_study(1.0 / 12000.0)}
    assert rows["peak_force_true_N"].relative_difference < 0.02
    assert rows["steady_force_true_N"].relative_difference < 0.02
    assert rows["late_ptp_force_N"].at_dt < 0.1 and rows["late_ptp_force_N"].at_half_dt < 0.1
    from ddarm.plant import CoarseTimestepWarning

    with pytest.warns(CoarseTimestepWarning, match="steel_z"):  # what the warning is about
        chatter = {r.metric: r for r in steel_study(1.0 / 3000.0)}["late_ptp_force_N"].at_dt
    assert chatter > 0.5  # why the steel environments recommend the smaller step
