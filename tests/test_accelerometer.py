"""The accelerometer sensor and impedance control with acceleration feedback (issue 16,
part 4). The comparisons with force feedback are the ch8 claims (tests/reproductions)."""

from __future__ import annotations

import numpy as np
import pytest

from ddarm.control.controller import ReferenceSample
from ddarm.control.impedance import ImpedanceController, ImpedanceGains
from ddarm.control.impedance_acceleration import (
    AccelerationImpedanceController,
    AccelerationImpedanceGains,
)
from ddarm.dynamics import ArmModel
from ddarm.run import loop
from ddarm.scenario import load_scenario
from ddarm.sensing import Observation

SHORT = ["duration_s=0.5"]


def _exact(log, arm: ArmModel) -> np.ndarray:
    """The tool point's mean acceleration over each tick from the logged true joint state,
    through the model: (J(q_k) q̇_k − J(q_{k−1}) q̇_{k−1}) / T."""
    q, qd = log.arrays["q"], log.arrays["qd"]
    v = np.array([arm.evaluate(q[k])[0][:3] @ qd[k] for k in range(len(q))])
    a = np.zeros_like(v)
    a[1:] = np.diff(v, axis=0) * 300.0
    return a


def test_the_accelerometer_reads_the_arms_mean_acceleration_over_the_tick():
    """Noise-free, its readings are the tool point's mean acceleration over each tick from
    the true joint state (to 1e-9 m/s²); with noise, they scatter about it with the noise's
    standard deviation (within 10 % over the run's ticks)."""
    rs = load_scenario("ch8_acceleration_tracking",
                       [*SHORT, "sensors.accelerometer_noise_m_s2=0"])  # fmt: skip
    sim = loop.build(rs)
    seen: list[np.ndarray] = []
    law = sim.controller
    compute = law.compute

    def spy(obs: Observation, ref: ReferenceSample):
        assert obs.xdd_tool_world_m_s2 is not None
        seen.append(np.array(obs.xdd_tool_world_m_s2))
        return compute(obs, ref)

    law.compute = spy  # type: ignore[method-assign]
    log = sim.run()
    exact = _exact(log, ArmModel())
    assert np.max(np.abs(np.array(seen) - exact[: len(seen)])) < 1e-9
    noisy = loop.build(load_scenario("ch8_acceleration_tracking",
                                     [*SHORT, "sensors.accelerometer_noise_m_s2=0.5"]))  # fmt: skip
    got = []
    noisy_compute = noisy.controller.compute

    def spy2(obs, ref):
        got.append(np.array(obs.xdd_tool_world_m_s2))
        return noisy_compute(obs, ref)

    noisy.controller.compute = spy2  # type: ignore[method-assign]
    nlog = noisy.run()
    resid = np.array(got)[1:] - _exact(nlog, ArmModel())[1 : len(got)]
    assert resid.std() == pytest.approx(0.5, rel=0.1)


def test_without_an_accelerometer_the_law_says_what_to_set():
    """The law reading an accelerometer on sensors without one: refused when the scenario
    loads (an input error, exit 2), naming the key and the two ways out; the differenced
    velocity needs none."""
    from ddarm.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"sensors\.accelerometer") as err:
        load_scenario("ch8_acceleration_tracking", [*SHORT, "sensors.accelerometer=false"])
    assert "differenced" in str(err.value)
    differenced = 'controller.gains.acceleration="differenced"'
    load_scenario("ch8_acceleration_tracking", [*SHORT, "sensors.accelerometer=false", differenced])


def test_the_supervisors_contact_phase_is_checked_too():
    """An acceleration-feedback contact phase without an accelerometer: the same refusal."""
    from ddarm.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"sensors\.accelerometer"):
        load_scenario("ch8_acceleration_impact", ["sensors.accelerometer=false"])


def test_an_accelerometer_does_not_change_the_other_sensors():
    """Its noise has its own stream: the force samples and resolver readings of a run are the
    same, bit for bit, with it and without it."""
    on = loop.run(loop.build(load_scenario("press_soft", [*SHORT, "sensors.accelerometer=true"])))
    off = loop.run(loop.build(load_scenario("press_soft", SHORT)))
    for key in ("force_meas_N", "q_meas", "qd_meas"):
        assert np.array_equal(on.arrays[key], off.arrays[key]), key


def test_ideal_sensors_read_the_acceleration_without_noise():
    sim = loop.build(load_scenario("ch8_acceleration_tracking",
                                   [*SHORT, 'sensors.model="ideal"']))  # fmt: skip
    log = sim.run()
    assert log.metrics["stable"]
    xdd = log.arrays["law_acceleration_world_z_m_s2"]
    assert np.max(np.abs(xdd[1:] - _exact(log, ArmModel())[1:, 2])) < 1e-9


#: A pose of the arm, and a tick pressing at it: 20 N commanded along −z, 17 N measured, the
#: tool a millimetre below its reference, moving at 1 cm/s, accelerating (0.5, −0.2, 3) m/s².
Q_PRESS = np.array([0.3, 1.2, 0.1, 0.0, 0.0, 0.0])


def _pressing(q: np.ndarray) -> tuple[ReferenceSample, Observation, np.ndarray]:
    axes = np.array([0.0, 0.0, 1.0])
    ref = ReferenceSample(0.0, 20.0, np.array([0.0, 0.0, -1.0]), axes, np.array([0.4, 0.3, 0.1]),
                          np.zeros(3), np.zeros(3))  # fmt: skip
    obs = Observation(0.0, q, np.zeros(6), np.array([0.4, 0.3, 0.099]), np.array([0, 0, 0.01]),
                      np.array([0.0, 0.0, 17.0]), 0.0, None,  # type: ignore[arg-type]
                      np.array([0.5, -0.2, 3.0]))  # fmt: skip
    return ref, obs, ref.force_N * ref.force_direction_world


def test_at_the_arms_own_inertia_the_two_impedance_laws_are_one():
    """With M = Λ_zz (and the force axis z alone) the acceleration term vanishes and the law
    is the force-feedback one at mass ratio 1: f = C Δẋ + K Δx, whatever the acceleration or
    the force measured."""
    arm = ArmModel()
    q = Q_PRESS
    lam = float(arm.arm_inertia(q)[2, 2])
    acc = AccelerationImpedanceController(AccelerationImpedanceGains(target_mass_kg=lam), arm=arm)
    imp = ImpedanceController(ImpedanceGains(mass_ratio=1.0))
    ref, obs, f_c = _pressing(q)
    a = acc.force_command(obs, ref, f_c)
    b = imp.force_command(obs, ref, f_c)
    assert a[2] == pytest.approx(b[2], abs=1e-12)


def test_the_acceleration_term_adds_the_difference_of_the_inertias():
    """Away from M = Λ the law adds (Λ − M) ẍ on the force axis: with M = 4 kg and an
    acceleration of 3 m/s² along z, f_z = the spring's + (Λ_zz − 4) × 3 (the off-axis
    accelerations are not selected), so a sign slip in the term fails here."""
    arm = ArmModel()
    q = Q_PRESS
    lam = arm.arm_inertia(q)
    acc = AccelerationImpedanceController(AccelerationImpedanceGains(target_mass_kg=4.0), arm=arm)
    same = AccelerationImpedanceController(
        AccelerationImpedanceGains(target_mass_kg=float(lam[2, 2])), arm=arm
    )
    ref, obs, f_c = _pressing(q)
    spring = same.force_command(obs, ref, f_c)[2]  # M = Λ_zz: the spring and damper alone
    assert acc.force_command(obs, ref, f_c)[2] == pytest.approx(
        spring + (lam[2, 2] - 4.0) * 3.0, abs=1e-12
    )


def test_a_scheduling_law_cannot_be_a_supervisor_phase():
    """adaptive_integral reads its simulation and owns its K_fi: as a supervisor's contact
    phase it is refused when the scenario loads, naming the key."""
    from ddarm.errors import ScenarioError

    with pytest.raises(ScenarioError, match="scenario's law") as err:
        load_scenario("ch6_fig6_10_integral_impact",
                      ['controller.gains.contact="adaptive_integral"'])  # fmt: skip
    assert "controller.gains.contact" in str(err.value)
