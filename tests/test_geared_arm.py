"""The geared seven-joint arm (issue 16, part 5, a first step): models/panda.xml,
written from published parameters, against its own definition. Its kinematics are the
manufacturer's modified Denavit-Hartenberg table; MuJoCo and Pinocchio, both built from the
file, agree on its mass matrix (reflected rotor inertia included) and gravity torques."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

ARM = Path(__file__).resolve().parents[1] / "models" / "panda.xml"
#: (a [m], d [m], alpha [rad]) per joint, then the flange: Craig's modified DH convention
DH = [(0, 0.333, 0), (0, 0, -np.pi / 2), (0, 0.316, np.pi / 2), (0.0825, 0, np.pi / 2),
      (-0.0825, 0.384, -np.pi / 2), (0, 0, np.pi / 2), (0.088, 0, np.pi / 2)]  # fmt: skip
FLANGE_D_M = 0.107


def _dh_flange(q: np.ndarray) -> np.ndarray:
    """The flange's pose (4, 4) from the table: Rx(α) Tx(a) Rz(θ) Tz(d) per joint."""

    def rx(a: float) -> np.ndarray:
        c, s = np.cos(a), np.sin(a)
        return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])

    def rz(t: float) -> np.ndarray:
        c, s = np.cos(t), np.sin(t)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])

    def tr(x: float, z: float) -> np.ndarray:
        T = np.eye(4)
        T[0, 3], T[2, 3] = x, z
        return T

    H = np.eye(4)
    for (a, d, alpha), theta in zip(DH, q, strict=True):
        H = H @ rx(alpha) @ tr(a, 0) @ rz(theta) @ tr(0, d)
    return H @ tr(0, FLANGE_D_M)


def _random_q(rng: np.random.Generator, m: mujoco.MjModel) -> np.ndarray:
    lo, hi = m.jnt_range[:, 0], m.jnt_range[:, 1]
    return lo + (hi - lo) * rng.uniform(0.05, 0.95, m.nq)


def test_the_flange_is_where_the_dh_table_puts_it():
    """At q = 0 the flange sits at (0.088, 0, 0.926) m facing down; at random joint angles
    within the limits MuJoCo's flange pose is the table's to 1e-12 (the site is the table's
    flange frame turned half a turn about x: the tool extends along its −z)."""
    m = mujoco.MjModel.from_xml_path(str(ARM))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    s = m.site("flange").id
    assert d.site_xpos[s] == pytest.approx([0.088, 0.0, 0.926], abs=1e-12)
    assert d.site_xmat[s].reshape(3, 3)[:, 2] == pytest.approx([0, 0, 1], abs=1e-12)
    half_turn = np.diag([1.0, -1.0, -1.0])  # Rx(π)
    rng = np.random.default_rng(16)
    for _ in range(5):
        q = _random_q(rng, m)
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        H = _dh_flange(q)
        assert np.abs(d.site_xpos[s] - H[:3, 3]).max() < 1e-12
        assert np.abs(d.site_xmat[s].reshape(3, 3) - H[:3, :3] @ half_turn).max() < 1e-12


def test_mujoco_and_pinocchio_agree_on_the_dynamics():
    """M(q) (with the reflected rotor inertia on the diagonal, 0.1 and 0.03 kg·m²) and g(q)
    from MuJoCo and from Pinocchio, each reading the file: the same to 1e-10."""
    m = mujoco.MjModel.from_xml_path(str(ARM))
    d = mujoco.MjData(m)
    pm = pin.buildModelFromMJCF(str(ARM))
    pd = pm.createData()
    assert pm.nq == m.nq == 7
    assert list(pm.armature) == [0.1] * 4 + [0.03] * 3 == list(m.dof_armature)
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = _random_q(rng, m)
        d.qpos[:], d.qvel[:] = q, 0.0
        mujoco.mj_forward(m, d)
        M = np.zeros((7, 7))
        mujoco.mj_fullM(m, d, M)
        Mp = pin.crba(pm, pd, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        assert np.abs(M - Mp).max() < 1e-10
        assert np.abs(d.qfrc_bias - pin.computeGeneralizedGravity(pm, pd, q)).max() < 1e-10


def test_the_published_parameters_are_physical():
    """The links weigh 16.06 kg (the arm without its base and hand); every inertia is
    positive definite and meets the triangle inequality; the torque limits are 87 N·m on
    joints 1-4 and 12 N·m on 5-7, the Coulomb friction 0.15-0.64 N·m."""
    m = mujoco.MjModel.from_xml_path(str(ARM))
    assert float(m.body_subtreemass[m.body("link1").id]) == pytest.approx(16.062132, abs=1e-6)
    for b in range(1, m.nbody):
        principal = np.sort(m.body_inertia[b])
        assert principal[0] > 0 and principal[0] + principal[1] >= principal[2]
    assert list(m.actuator_ctrlrange[:, 1]) == [87.0] * 4 + [12.0] * 3
    assert m.dof_frictionloss.min() > 0.15 and m.dof_frictionloss.max() < 0.65


def test_the_force_sensor_composes_onto_the_geared_arm_too():
    """The same part as on the DD Arm II: the sensor's slides and the tool on link 7's flange,
    the tool tip 0.12 m beyond it, 0.806 m high at q = 0; Pinocchio, built from the composed
    file, has the seven arm joints and the three slides (one composite joint of three)."""
    import mujoco as mj

    from ddarm.plant.compose import SENSOR_JOINTS, arm_spec, composed_arm_file

    m = arm_spec(str(ARM)).compile()
    d = mj.MjData(m)
    mj.mj_kinematics(m, d)
    assert m.body(int(m.body("tool").parentid[0])).name == "link7"
    assert d.site_xpos[m.site("tool_tip").id] == pytest.approx([0.088, 0.0, 0.806], abs=1e-12)
    pm = pin.buildModelFromMJCF(str(composed_arm_file(str(ARM))))
    names = [pm.names[i] for i in range(1, pm.njoints)]
    assert names == [f"j{i}" for i in range(1, 8)] + [f"Composite_{SENSOR_JOINTS[0]}"]
    assert pm.nq == 10


def test_the_dd_arm_only_settings_are_refused_on_the_geared_arm():
    """The z slide's damping (plant.z_joint_damping_Ns_per_m, N·s/m on the DD Arm II's j3)
    would land on the geared arm's revolute j3: refused, naming the joint. (The fourth-order
    model's m_A, the DD Arm II's body 'quill', is refused likewise where there is none.)"""
    from ddarm.errors import ModelFileError
    from ddarm.plant import compose_model

    with pytest.raises(ModelFileError, match="'j3' is not a slide"):
        compose_model(str(ARM), z_joint_damping_Ns_per_m=4.0)


def test_the_layout_finds_all_seven_joints_and_whom_the_force_drives():
    """The plant's layout takes the arm's joints as far as j1, j2, … go (seven here, with
    one motor each in order), where it once took j1..j6 and would have left j7 unpowered.
    The Panda's file declares no ``ddarm_force_joints``: the force drives all seven and none
    is held in joint space; the DD Arm II's declares 3 (its wrist, 4-6, held). The
    controller's model has the seven joints."""
    from ddarm.dynamics import ArmModel
    from ddarm.plant import compose_model
    from ddarm.plant.compose import ArmLayout

    lay = ArmLayout.of(compose_model(str(ARM)))
    assert lay.n_arm == 7 and lay.dof_names[:7] == tuple(f"j{i}" for i in range(1, 8))
    assert (lay.force_joints, lay.held_joints) == (7, 0)
    dd = ArmLayout.of(compose_model("ddarm2"))
    assert (dd.force_joints, dd.held_joints) == (3, 3)
    assert ArmModel(str(ARM)).n_joints == 7


@pytest.mark.parametrize(("data", "match"), [("2", r"in \[3, 7\]"), ("5", "leaves 2 of 7 joints"),
                                             ("3 3", "one whole number")])  # fmt: skip
def test_a_bad_force_joint_count_is_refused_by_name(tmp_path, data, match):
    """``ddarm_force_joints`` must leave the laws a three-joint wrist or nothing to hold."""
    from ddarm.errors import ModelFileError
    from ddarm.plant import compose_model
    from ddarm.plant.compose import ArmLayout

    bad = tmp_path / "bad.xml"
    bad.write_text(ARM.read_text().replace(
        "<worldbody>", f'<custom><numeric name="ddarm_force_joints" data="{data}"/></custom>'
        "<worldbody>", 1))  # fmt: skip
    with pytest.raises(ModelFileError, match=match):
        ArmLayout.of(compose_model(str(bad)))


def test_motors_out_of_order_are_refused(tmp_path):
    """The loop writes joint k's torque to motor k: a file whose motors drive the joints in
    another order is refused, naming both orders."""
    from ddarm.errors import ModelFileError
    from ddarm.plant import compose_model
    from ddarm.plant.compose import ArmLayout

    text = ARM.read_text()
    swapped = text.replace('joint="j1"', 'joint="jX"').replace('joint="j2"', 'joint="j1"')
    bad = tmp_path / "swapped.xml"
    bad.write_text(swapped.replace('joint="jX"', 'joint="j2"'))
    with pytest.raises(ModelFileError, match="in order j1, j2"):
        ArmLayout.of(compose_model(str(bad)))


def test_pinocchio_of_the_composed_arm_is_the_plants_dynamics():
    """Pinocchio built from the composed file (which MuJoCo writes at six significant
    digits; the arm's own numbers are put back) against the plant's compiled model, the
    sensor and tool composed on: M(q) and g(q) the same to 1e-10."""
    import mujoco as mj

    from ddarm.plant.compose import arm_spec, composed_arm_file

    m = arm_spec(str(ARM)).compile()
    d = mj.MjData(m)
    pm = pin.buildModelFromMJCF(str(composed_arm_file(str(ARM))))
    pd = pm.createData()
    rng = np.random.default_rng(3)
    for _ in range(4):
        q = np.zeros(m.nq)
        q[:7] = _random_q(rng, mj.MjModel.from_xml_path(str(ARM)))
        d.qpos[:] = q
        mj.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mj.mj_fullM(m, d, M)
        Mp = pin.crba(pm, pd, q)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        assert np.abs(M - Mp).max() < 1e-10
        assert np.abs(d.qfrc_bias - pin.computeGeneralizedGravity(pm, pd, q)).max() < 1e-10
