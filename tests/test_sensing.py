"""Resolvers, averaged velocity (eq. 6.11) and the force sensor's sampling, noise and
weight compensation (§6.7)."""

from __future__ import annotations

import numpy as np

from ddarm.run import loop
from ddarm.scenario import load_scenario
from ddarm.sensing import AveragedVelocity, ForceSensor, ForceSensorParams, Resolvers


def test_resolver_quantization_step_and_error(rng):
    """16 bits over a turn is 2π/65536 rad; readings are multiples of it within half a step."""
    res = Resolvers(np.array([2 * np.pi] * 5 + [0.4]), bits=16)
    q = rng.uniform(-3, 3, (1000, 6))
    r = np.array([res.read(x) for x in q])
    step = res.resolution
    assert abs(step[0] - 2 * np.pi / 65536) < 1e-15
    assert np.all(np.abs(r - q) <= step / 2 + 1e-15)
    np.testing.assert_allclose(np.round(r / step), r / step, atol=1e-6)


def test_averaged_velocity_is_n_cycle_difference():
    """v = (p(t) − p(t − nT)) / nT exactly (eq. 6.11), per joint n, after a ramp starts."""
    T = 1 / 300
    vel = AveragedVelocity((5, 5, 5, 3, 3, 3), T)
    vel.reset(np.zeros(6))
    rate = np.arange(1, 7, dtype=float)
    history = [np.zeros(6)]
    for k in range(1, 20):
        p = rate * (k * T) ** 2  # accelerating: the n-cycle average lags the true velocity
        history.append(p)
        v = vel.update(p)
    for j, n in enumerate((5, 5, 5, 3, 3, 3)):
        expected = (history[-1][j] - history[-1 - n][j]) / (n * T)
        assert abs(v[j] - expected) < 1e-12


def test_force_sample_times_and_hold():
    """Samples fall every 2.5 ms from the phase; the last in (t0, t1] is the one held."""
    p = ForceSensorParams(stiffness_N_per_m=5e5, rate_hz=400.0, phase_s=0.001, noise_N=0.0)
    fs = ForceSensor(p, np.zeros((10, 3)))
    assert abs(fs.last_sample_time(0.0, 1 / 300) - 0.001) < 1e-15
    assert abs(fs.last_sample_time(1 / 300, 2 / 300) - 0.006) < 1e-15  # 0.0035 superseded
    assert fs.last_sample_time(0.0036, 0.0059) is None
    fs.sample(np.array([0.0, 0.0, 4e-5]), 0.0035)
    np.testing.assert_allclose(fs.held_N, [0, 0, -20.0])


def _free_space_run(**over: str):
    args = ['plant.environment="none"', "duration_s=1.0"] + [f"{k}={v}" for k, v in over.items()]
    rs = load_scenario("position_path", [*args, "reference.path.waypoints_world_m=[]"])
    return loop.run(loop.build(rs))


def test_force_samples_are_at_most_one_period_old():
    """The held sample the controller reads is never older than 1/400 s (2.5 ms)."""
    log = _free_space_run()
    age = log.arrays["force_age_s"]
    assert age.max() < 1 / 400 + 1e-12
    assert age.min() >= 0.0


def test_noise_and_weight_compensation_in_free_space():
    """At rest in free space the weight-compensated reading has zero mean and 0.1 N std."""
    log = _free_space_run(**{"sensors.force_noise_N": "0.1"})
    f = log.arrays["force_meas_world_N"][30:]
    assert np.all(np.abs(f.mean(axis=0)) < 0.03)  # 270 samples: 3σ of the mean is 0.018 N
    assert np.all(np.abs(f.std(axis=0) - 0.1) < 0.02)
    true = log.arrays["force_true_world_N"][30:]
    assert np.all(np.abs(true) < 0.02)  # the weight itself is compensated


def test_force_schedule_is_last_sample_time_at_every_tick(rng):
    """The run's vectorized sample schedule equals last_sample_time tick by tick, at random
    rates and phases: the substep nearest the last sample of each tick, or -1 for none."""
    T, dt, n = 1 / 300, 1 / 3000, 900
    for _ in range(20):
        rate = float(rng.uniform(100.0, 1000.0))
        p = ForceSensorParams(5e5, rate, float(rng.uniform(0, 1 / rate)), 0.0)
        fs = ForceSensor(p, np.zeros((2, 3)))
        steps, times = fs.schedule(n, T, dt)
        for k in range(n):
            ts = fs.last_sample_time(k * T, k * T + T)
            if ts is None:
                assert steps[k] == -1
            else:
                assert steps[k] == min(10, max(0, round((ts - k * T) / dt)))
                assert times[k] == ts
        assert -1 in steps if rate < 300 else -1 not in steps


def test_unchanged_readings_reuse_the_model_bit_for_bit():
    """On a steady press most ticks read the same quantized joints as the tick before; they
    reuse Pinocchio's J, g and pose instead of calling it, and the run is bitwise the run that
    calls Pinocchio every tick."""

    def run(reuse: bool):
        sim = loop.build(load_scenario("press_soft", ["duration_s=2"]))
        sim.sensors.reuse_unchanged = reuse
        calls = 0
        evaluate = sim.arm.evaluate

        def counted(q):
            nonlocal calls
            calls += 1
            return evaluate(q)

        sim.arm.evaluate = counted  # type: ignore[method-assign]
        return loop.run(sim).arrays, calls

    memo, memo_calls = run(True)
    every, every_calls = run(False)
    n = len(memo["t_s"])
    assert every_calls == n
    unchanged = np.all(memo["q_meas"][1:] == memo["q_meas"][:-1], axis=1).sum()
    assert memo_calls == n - unchanged and unchanged > n / 2
    for key in memo:
        np.testing.assert_array_equal(memo[key], every[key], err_msg=key)


def test_every_sensor_parameter_is_settable_and_takes_effect():
    """sensors.* from the scenario reach the sensors: resolver bits set the quantum, cycle
    counts the differencing span, rate and phase the sample times, stiffness the gain from
    deflection to force, the tool mass the weight compensation, noise its spread."""
    T = 1 / 300
    a = _free_space_run(
        **{"sensors.resolver_bits": "10", "sensors.velocity_cycles": "[2,2,2,4,4,4]"}
    ).arrays
    q, qd = a["q_meas"], a["qd_meas"]
    quantum = np.array([2 * np.pi, 2 * np.pi, 0.4, 2 * np.pi, 2 * np.pi, 2 * np.pi]) / 1024
    np.testing.assert_allclose(np.round(q / quantum) * quantum, q, atol=1e-12)
    n = np.array([2, 2, 2, 4, 4, 4])
    k = np.arange(10, len(q))
    for j in range(6):
        expected = (q[k, j] - q[k - n[j], j]) / (n[j] * T)
        np.testing.assert_allclose(qd[k, j], expected, atol=1e-9)
    force = {
        "sensors.force_rate_hz": "200.0",
        "sensors.force_phase_s": "0.001",
        "sensors.force_noise_N": "0.0",
        "sensors.tool_mass_kg": "0.0",
    }
    a = _free_space_run(**force, **{"sensors.force_stiffness_N_per_m": "2.5e5"}).arrays
    k = np.arange(1, len(a["t_s"]))  # tick 0 holds the sample taken at the start
    held_at = (k * T - a["force_age_s"][1:] - 0.001) * 200.0
    np.testing.assert_allclose(held_at, np.round(held_at), atol=1e-6)  # at 1 ms + j / 200 s
    assert 1 / 400 < a["force_age_s"].max() < 1 / 200 + 1e-12
    # no noise, no weight compensation: the spring holding the tool up, read at the gain
    # k_s; position control does not feed back force, so halving k_s halves every reading
    lay = loop.build(load_scenario("press_soft", [])).plant.layout
    full = _free_space_run(**force).arrays["force_meas_world_N"]  # k_s = k_2 = 5e5 N/m
    np.testing.assert_array_equal(a["force_meas_world_N"], full * (2.5e5 / 5e5))
    weight = lay.tool_mass_kg * 9.81 * 2.5e5 / lay.sensor_stiffness_N_per_m
    assert abs(a["force_meas_world_N"][30:, 2].mean() - weight) < 1e-3 * weight
