"""Pinocchio's model of the arm against MuJoCo's, and against finite differences."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin

from ddarm.dynamics import ArmModel


def _random_q(rng: np.random.Generator, m: mujoco.MjModel) -> np.ndarray:
    lo, hi = m.jnt_range[:, 0], m.jnt_range[:, 1]
    q = rng.uniform(lo, hi)
    sensor = [m.joint(n).id for n in ("sensor_x", "sensor_y", "sensor_z")]
    q[sensor] = rng.uniform(-1e-4, 1e-4, 3)
    return q


def test_full_model_matches_mujoco(arm_only_model, arm_model, rng):
    """Mass matrix, bias forces and tool Jacobian agree with MuJoCo to 1e-10 at random states."""
    m = arm_only_model
    d = mujoco.MjData(m)
    pm = arm_model.full_model
    pd = pm.createData()
    site = m.site("tool_tip").id
    frame = pm.getFrameId("tool_tip")
    for _ in range(10):
        q = _random_q(rng, m)
        v = rng.normal(0, 1, m.nv)
        d.qpos[:], d.qvel[:] = q, v
        mujoco.mj_forward(m, d)
        M_mj = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M_mj)
        M_pin = pin.crba(pm, pd, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        np.testing.assert_allclose(M_pin, M_mj, atol=1e-10)
        np.testing.assert_allclose(pin.rnea(pm, pd, q, v, np.zeros(m.nv)), d.qfrc_bias, atol=1e-10)
        jac = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jac, None, site)
        J_pin = pin.computeFrameJacobian(pm, pd, q, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(J_pin[:3], jac, atol=1e-10)


def test_reduced_model_is_arm_block_of_mujoco(arm_only_model, arm_model, rng):
    """With the sensor locked at zero, M and g are MuJoCo's restricted to joints 1-6."""
    m = arm_only_model
    d = mujoco.MjData(m)
    for _ in range(10):
        q = _random_q(rng, m)
        q[6:9] = 0.0
        d.qpos[:] = q
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        M_mj = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M_mj)
        np.testing.assert_allclose(arm_model.mass_matrix(q[:6]), M_mj[:6, :6], atol=1e-10)
        np.testing.assert_allclose(arm_model.gravity(q[:6]), d.qfrc_bias[:6], atol=1e-10)


def test_jacobian_matches_finite_differences(arm_model, rng):
    """The tool Jacobian's linear rows equal central differences of the tool position (1e-7)."""
    for _ in range(10):
        q = rng.uniform(-1.0, 1.0, 6)
        q[2] = rng.uniform(-0.3, 0.0)
        J = arm_model.jacobian(q)[:3]
        h = 1e-6
        J_fd = np.column_stack(
            [
                (arm_model.tool_position(q + h * e) - arm_model.tool_position(q - h * e)) / (2 * h)
                for e in np.eye(6)
            ]
        )
        np.testing.assert_allclose(J, J_fd, atol=1e-7)


def test_effective_masses_are_the_thesis_values(arm_only_model, arm_model):
    """At the experiment pose Λ_zz = m_A + m_tool = 1.56 kg; m_A = 1.46 kg up to the spring."""
    q = arm_model.inverse_kinematics(np.array([0.4, 0.35, 0.30]))
    lam = arm_model.cartesian_inertia(q)
    assert abs(lam[2, 2] - 1.56) < 1e-9
    assert abs(lam[2, 0]) < 1e-9 and abs(lam[2, 1]) < 1e-9  # z decoupled from x, y
    m = arm_only_model
    m_A = m.body_subtreemass[m.body("quill").id] - m.body_subtreemass[m.body("tool").id]
    assert abs(m_A - 1.46) < 1e-12
    assert abs(m.body_subtreemass[m.body("tool").id] - 0.10) < 1e-12


def test_tool_mass_error_changes_gravity_only_by_that_weight(arm_model):
    """A +0.125 kg tool error adds 0.125 g N to joint 3's gravity torque and nothing else here."""
    wrong = ArmModel("ddarm2", tool_mass_error_kg=0.125)
    q = arm_model.inverse_kinematics(np.array([0.4, 0.35, 0.30]))
    dg = wrong.gravity(q) - arm_model.gravity(q)
    np.testing.assert_allclose(dg, [0, 0, 0.125 * 9.81, 0, 0, 0], atol=1e-9)


def test_inverse_kinematics_reaches_target(arm_model):
    """IK puts the tool tip on the target to 1e-9 m."""
    target = np.array([0.5, 0.2, 0.33])
    q = arm_model.inverse_kinematics(target)
    np.testing.assert_allclose(arm_model.tool_position(q), target, atol=1e-9)


def test_kinematics_results_are_not_overwritten_by_the_next_call(arm_model):
    """A Kinematics result keeps its values after the model is evaluated elsewhere."""
    q = np.array([0.0, 1.5, -0.1, 0.0, 0.0, 0.0])
    k1 = arm_model.kinematics(q)
    saved = [a.copy() for a in (k1.x_tool_world_m, k1.R_tool_world, k1.J_tool_world, k1.gravity_Nm)]
    arm_model.kinematics(q + 0.3)
    for a, b in zip(
        saved, (k1.x_tool_world_m, k1.R_tool_world, k1.J_tool_world, k1.gravity_Nm), strict=True
    ):
        np.testing.assert_array_equal(a, b)
