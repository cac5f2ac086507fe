"""The geared seven-joint arm in the loop (issue 16, part 5): the posture hold's mathematics
(ddarm.control.posture), the six-dimensional inverse kinematics of its start, its scenarios'
checks, and a run whose force, orientation and self-motion settle."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from ddarm.control.posture import (
    PostureGains,
    PostureHold,
    null_space_projection,
    orientation_error,
)
from ddarm.dynamics import ArmModel

READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])  # models/panda.xml's posture


@pytest.fixture(scope="module")
def panda() -> ArmModel:
    return ArmModel("panda")


def test_the_null_space_torque_applies_no_wrench_at_the_tool(rng, panda):
    """(I − Jᵀ J⁺ᵀ) τ is Moore-Penrose's projection, to the 1e-8 damping of J Jᵀ's inverse
    (about 1e-8 / σ_min² ≈ 1e-6 of τ here), and J⁺ᵀ of it (the static wrench at the tool)
    vanishes: J τ_n = 0 to the same order, for the arm's own Jacobians."""
    for _ in range(20):
        q = READY + rng.normal(0, 0.3, 7)
        J = panda.jacobian(q)
        tau = rng.normal(0, 10, 7)
        tau_n = null_space_projection(J, tau)
        scale = np.abs(tau).max()
        exact = tau - J.T @ np.linalg.pinv(J).T @ tau
        np.testing.assert_allclose(tau_n, exact, rtol=0, atol=1e-5 * scale)
        assert np.abs(J @ tau_n).max() < 1e-5 * scale


def test_the_orientation_term_is_a_pure_moment(rng, panda):
    """J⁺ᵀ J_ωᵀ m = (0, m): the orientation PD's torques push no force at the tool."""
    q = READY + rng.normal(0, 0.2, 7)
    J = panda.jacobian(q)
    m = rng.normal(0, 3, 3)
    wrench = np.linalg.pinv(J).T @ (J[3:].T @ m)
    np.testing.assert_allclose(wrench, np.concatenate([np.zeros(3), m]), atol=1e-9)


def test_the_orientation_error_is_the_small_rotation(rng):
    """For R_d = exp(δθ) R with |δθ| = 1 mrad, e_o = δθ to second order (1e-6 rad)."""
    for _ in range(20):
        R = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
        d = rng.normal(0, 1, 3)
        d *= 1e-3 / np.linalg.norm(d)
        Rd = Rotation.from_rotvec(d).as_matrix() @ R
        np.testing.assert_allclose(orientation_error(R, Rd), d, atol=2e-9)
        assert np.allclose(orientation_error(R, R), 0.0)


def test_the_hold_is_zero_at_its_reference_and_restoring_off_it(panda):
    """At the reference pose, at rest, the hold is zero; with the tool turned by 10 mrad about
    z, its moment (J⁺ᵀ τ's angular part) turns it back (opposite the error's sign)."""
    R0 = panda.tool_pose(READY)[1]
    hold = PostureHold(PostureGains(), R0, READY)
    J = panda.jacobian(READY)
    assert np.abs(hold(READY, np.zeros(7), R0, J)).max() < 1e-12
    turned = Rotation.from_rotvec([0, 0, 0.01]).as_matrix() @ R0
    wrench = np.linalg.pinv(J).T @ hold(READY, np.zeros(7), turned, J)
    assert wrench[5] == pytest.approx(-PostureGains().orientation_kp_Nm_per_rad * 0.01, rel=1e-3)
    assert np.abs(wrench[:3]).max() < 1e-9


def test_the_start_pose_is_reached_within_the_joint_ranges(panda):
    """The start's IK puts the tool at the target with the ready posture's orientation to
    1e-9, every joint inside its range; a target out of reach, or one that needs a joint past
    its range, is refused with the reason."""
    R0 = panda.tool_pose(READY)[1]
    target = np.array([0.4, 0.35, 0.30])
    q = panda.inverse_kinematics_pose(target, R0, READY)
    x, R = panda.tool_pose(q)
    assert np.linalg.norm(x - target) < 1e-9 and np.linalg.norm(R - R0) < 1e-8
    lo, hi = panda.model.lowerPositionLimit, panda.model.upperPositionLimit
    assert np.all(lo <= q) and np.all(q <= hi)
    with pytest.raises(ValueError, match="out of the arm's reach"):
        panda.inverse_kinematics_pose(np.array([1.5, 0.0, 0.3]), R0, READY)
    with pytest.raises(ValueError, match=r"j4 .* outside"):
        panda.inverse_kinematics_pose(panda.tool_pose(np.zeros(7))[0], R0, np.zeros(7))


@pytest.mark.parametrize(
    ("sets", "key"),
    [
        (["start.wrist_rad=[0.0,0.0,0.3]"], "start.wrist_rad"),
        (["sensors.velocity_cycles=[5,5,5,3,3,3]"], "sensors.velocity_cycles"),
        (["start.posture_rad=[0.0,0.0]"], "start.posture_rad"),
        (["start.tool_world_m=[1.5,0.0,0.3]"], "start.tool_world_m"),
        (["start.posture_rad=[0,0,0,0,0,0,0]"], "start.posture_rad"),  # j4's range: < -0.07
        (
            ["controller.gains.position.wrist_kp_Nm_per_rad=[10.0,10.0,10.0]"],
            "controller.gains.position.wrist_kp_Nm_per_rad",
        ),
    ],
)
def test_a_scenario_the_arm_cannot_run_is_refused_by_key(sets, key):
    """What fits the DD Arm II but not the seven-joint arm: a wrist angle or wrist gains (it
    holds no wrist), six velocity windows, a posture of the wrong length or outside the joints'
    ranges, a start out of reach."""
    from ddarm.errors import ScenarioError
    from ddarm.run import loop
    from ddarm.scenario import load_scenario

    with pytest.raises(ScenarioError) as err:
        loop.build(load_scenario("ch8_panda_tracking", sets))
    assert key in str(err.value)


@pytest.mark.parametrize(
    ("override", "key"),
    [("start.posture_rad=[0,0,0,0,0,0]", "start.posture_rad"),
     ("posture.null_kp_Nm_per_rad=5.0", "posture")],
)  # fmt: skip
def test_a_posture_on_the_dd_arm_is_refused_when_the_scenario_loads(override, key):
    """The DD Arm II holds its wrist: a posture is no start of it, and the [posture] hold no
    hold of it; both refused at load, naming the key."""
    from ddarm.errors import ScenarioError
    from ddarm.scenario import load_scenario

    with pytest.raises(ScenarioError) as err:
        load_scenario("ch6_fig6_2_integral", [override])
    assert [k for k, _ in err.value.problems] == [key]


def test_the_mass_along_the_force_is_the_arms_own(panda):
    """The sampled model's m_A on the geared arm: 1 / (nᵀ J_v M⁻¹ J_vᵀ n) − m_tool, from
    MuJoCo's plant, equals Pinocchio's on the ideal plant (no modelling error) to 1e-9
    relative, and the arm is 2.4 times the DD Arm II's m_A + m_tool."""
    from ddarm.run import loop
    from ddarm.run.plant_params import arm_mass_along_force, fourth_order_of
    from ddarm.scenario import load_scenario

    sim = loop.build(load_scenario("ch8_panda_tracking", ["plant.ideal=true"]))
    Jv = sim.arm.jacobian(sim.q0)[:3]
    n = np.array([0.0, 0.0, -1.0])
    pin_mass = 1.0 / (n @ Jv @ np.linalg.solve(sim.arm.mass_matrix(sim.q0), Jv.T) @ n)
    assert arm_mass_along_force(sim) == pytest.approx(pin_mass, rel=1e-9)
    # the laws' own Λ (arm_inertia: the joints the force drives, all seven here) agrees
    Lam = sim.arm.arm_inertia(sim.q0)
    assert 1.0 / (n @ np.linalg.solve(Lam, n)) == pytest.approx(pin_mass, rel=1e-9)
    dd = fourth_order_of(loop.build(load_scenario("ch6_fig6_2_integral", [])))
    ratio = arm_mass_along_force(sim) / (dd.mA + 0.1)
    assert 2.2 < ratio < 2.6


def test_a_hold_settles_its_force_orientation_and_posture():
    """3 s of the tracking scenario (10 N, then 20 N at 2 s): the force settles within
    0.1 N of each step, the tool's frame stays within 5 mrad of its start, and the
    self-motion (the joints' motion the tool does not see) stays within 0.05 rad of the
    start posture: the null-space law holds it."""
    from ddarm.control.posture import orientation_error as err
    from ddarm.run import loop
    from ddarm.scenario import load_scenario

    sim = loop.build(load_scenario("ch8_panda_tracking", ["duration_s=3.0"]))
    log = loop.run(sim)
    m = log.metrics
    assert m["stable"] and m["contact_losses"] == 0
    assert [abs(s["steady_error_N"]) < 0.1 for s in m["segments"]] == [True, True]
    arm = sim.arm
    R0 = arm.tool_pose(sim.q0)[1]
    q = log.arrays["q"]
    worst = max(np.linalg.norm(err(arm.tool_pose(qk)[1], R0)) for qk in q[::30])
    assert worst < 5e-3
    J0 = arm.jacobian(sim.q0)
    drift = null_space_projection(J0, q[-1] - sim.q0)
    assert np.abs(drift).max() < 0.05


def test_the_gym_environment_runs_the_seven_joint_arm():
    """The agent's observation holds seven joint readings and velocities (31 values), and
    its force on z with the loop's posture hold keeps the arm on the surface: a constant
    10 N action gives 10 N ± 1 after 1 s (the action is the force the arm applies); the
    wrench action has no wrist part (every joint is the force's)."""
    pytest.importorskip("gymnasium")
    from ddarm.integrations.gym import DdarmForceEnv

    env = DdarmForceEnv("ch8_panda_tracking", ["duration_s=1.5"])
    obs, _ = env.reset(seed=3)
    assert obs.shape == (31,) == env.observation_space.shape
    assert [f[1] for f in env.observation_fields[:2]] == [7, 7]
    for _ in range(300):
        obs, *_ = env.step(np.array([0.0, 0.0, -10.0 / env.max_force_N]))
    f_z = obs[14 + 6 + 2]  # q, qd (14), x, ẋ (6), then f_world_N's z
    assert f_z == pytest.approx(-10.0, abs=1.0)
    assert DdarmForceEnv("ch8_panda_tracking", action="wrench").action_space.shape == (3,)


def test_the_arm_files_posture_is_the_default_start():
    """Without start.posture_rad the start takes the arm file's ``ddarm_posture`` (the
    ready posture) and its orientation; a posture set in the scenario wins, and an unset
    velocity window is 5 cycles on each of the seven joints the force drives."""
    from ddarm.plant.compose import arm_posture
    from ddarm.run import loop
    from ddarm.scenario import load_scenario

    sim = loop.build(load_scenario("ch8_panda_tracking", []))
    np.testing.assert_array_equal(arm_posture(sim.plant.model, 7), READY)
    R_ready = sim.arm.tool_pose(READY)[1]
    np.testing.assert_allclose(sim.arm.tool_pose(sim.q0)[1], R_ready, atol=1e-9)
    assert list(sim.sensors.velocity.cycles) == [5] * 7
    turned = READY + np.array([0.3, 0, 0, 0, 0, 0, 0])
    other = loop.build(load_scenario("ch8_panda_tracking", [
        "start.posture_rad=[" + ",".join(f"{v}" for v in turned) + "]"]))  # fmt: skip
    np.testing.assert_allclose(
        other.arm.tool_pose(other.q0)[1], other.arm.tool_pose(turned)[1], atol=1e-9
    )


def test_the_analysis_says_the_one_axis_model_is_conservative_on_this_arm():
    """``ddarm analyze --plant`` on the Panda's scenario carries a caveat (the CLI prints it):
    its limit from the one-axis model is below the simulated one; the DD Arm II's has none."""
    from ddarm.studies.analyze import analyze

    assert "caveat" in analyze("ch8_panda_tracking", "integral", 15.0)
    assert "caveat" not in analyze("ch6_fig6_2_integral", "integral", 15.0)
