"""The plant's reliability: torque clamps, non-finite torques, instability, determinism."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys

import numpy as np
import pytest

from ddarm.errors import ModelFileError, NonFiniteTorqueError, SimulationUnstableError
from ddarm.plant import EnvironmentSpec, Plant, compose_model
from ddarm.run import loop
from ddarm.scenario import load_scenario


def test_non_finite_torque_never_reaches_ctrl():
    """A NaN torque raises a typed error naming the joint, and data.ctrl keeps its values."""
    plant = Plant(compose_model("ddarm2", EnvironmentSpec("none")))
    plant.set_torque(np.ones(6))
    bad = np.ones(6)
    bad[4] = np.nan
    with pytest.raises(NonFiniteTorqueError) as exc:
        plant.set_torque(bad)
    assert exc.value.joint == "m5"
    np.testing.assert_array_equal(plant.data.ctrl, np.ones(6))


def test_a_controller_nan_stops_the_loop_before_the_motors():
    """A NaN in the commanded force at tick 100 stops the run with a typed error naming a
    motor of joints 1-3 (the force acts through J_vᵀ) and the time; data.ctrl keeps the last
    finite torques, and the log holds exactly the 100 ticks before."""
    sim = loop.build(load_scenario("press_soft", ["duration_s=1"]))
    law = sim.controller.compute
    calls = 0

    def poisoned(obs, ref):
        nonlocal calls
        cmd = law(obs, ref)
        calls += 1
        if calls > 100:
            f = cmd.force_world_N.copy()
            f[2] = np.nan
            return type(cmd)(f, cmd.tau_joint_Nm)
        return cmd

    sim.controller.compute = poisoned  # type: ignore[method-assign]
    log = loop.run(sim)
    assert isinstance(log.error, NonFiniteTorqueError)
    assert log.error.joint in ("m1", "m2", "m3")
    assert log.error.sim_time_s == pytest.approx(100 / 300)
    assert len(log.arrays["t_s"]) == 100
    assert np.isfinite(sim.plant.data.ctrl).all()
    np.testing.assert_array_equal(sim.plant.data.ctrl, log.arrays["tau_Nm"][-1])


def test_torques_are_clamped_and_counted():
    """Torques beyond the motor limits are clamped to them, and each clamped tick counted."""
    plant = Plant(compose_model("ddarm2", EnvironmentSpec("none")))
    out = plant.set_torque(np.array([500.0, -500.0, 0.0, 0.0, 0.0, 0.0]))
    np.testing.assert_array_equal(out[:2], [200.0, -100.0])
    assert plant.clamp_count == 1


def test_the_loop_clamps_a_saturating_press_and_counts_its_ticks():
    """A 400 N press asks joint 3 for about 385 N against its 150 N limit: every tick is
    clamped to exactly −150 N, the summary counts them, and the run is not a failure."""
    sim = loop.build(
        load_scenario(
            "press_soft",
            ["duration_s=0.3", "reference.force.segments=[{start_s=0.0, force_N=400.0}]"],
        )
    )
    log = loop.run(sim)
    tau = log.arrays["tau_Nm"]
    limit = sim.plant.torque_limit_Nm
    assert log.ok
    assert np.all(np.abs(tau) <= limit)
    np.testing.assert_array_equal(tau[:, 2], -limit[2])
    assert log.metrics["torque_clamp_ticks"] == len(tau) == 90


def test_rk4_diverges_and_is_reported_with_partial_log():
    """RK4 at 1/3000 s diverges on the sensor's damping; the run stops with a typed error
    naming the time and a dof, and the log keeps every tick before it."""
    rs = load_scenario("press_soft", ['plant.integrator="RK4"'])
    log = loop.run(loop.build(rs))
    assert isinstance(log.error, SimulationUnstableError)
    assert log.error.dof in loop.build(rs).plant.layout.dof_names
    n = len(log.arrays["t_s"])
    assert 0 < n < 900
    assert abs(log.error.sim_time_s - log.arrays["t_s"][-1]) < 1e-12
    assert np.isfinite(log.arrays["qpos"]).all()


def _digest(arrays: dict[str, np.ndarray]) -> str:
    h = hashlib.sha256()
    for k in sorted(arrays):
        h.update(k.encode())
        h.update(np.ascontiguousarray(arrays[k]).tobytes())
    return h.hexdigest()


_CHILD = """
import hashlib, sys, numpy as np
from ddarm.run import loop
from ddarm.scenario import load_scenario
log = loop.run(loop.build(load_scenario("ch2_tap_test", ["duration_s=1.2"])))
h = hashlib.sha256()
for k in sorted(log.arrays):
    h.update(k.encode()); h.update(np.ascontiguousarray(log.arrays[k]).tobytes())
print(h.hexdigest())
"""


def test_same_seed_is_bitwise_identical_in_and_across_processes():
    """The same scenario and seed give bitwise-identical arrays, here and in a new process;
    another seed gives different noise."""
    rs = load_scenario("ch2_tap_test", ["duration_s=1.2"])
    a = _digest(loop.run(loop.build(rs)).arrays)
    b = _digest(loop.run(loop.build(rs)).arrays)
    assert a == b
    child = subprocess.run(
        [sys.executable, "-c", _CHILD], capture_output=True, text=True, check=True
    )
    assert child.stdout.strip() == a
    other = load_scenario("ch2_tap_test", ["duration_s=1.2", "seed=2"])
    assert _digest(loop.run(loop.build(other)).arrays) != a
    json.dumps(rs.as_dict())  # the resolved scenario is plain data


def test_position_control_follows_a_straight_line():
    """Position control follows the 0.1 m/s line within 10 mm and settles on the last waypoint;
    its only steady error is the Type-0 offset of the gravity-model error along z,
    Δz = (η m_model − m) g / (η k_p), and it vanishes on the ideal plant."""
    for ideal in (False, True):
        rs = load_scenario("position_path", ["duration_s=6", f"plant.ideal={str(ideal).lower()}"])
        log = loop.run(loop.build(rs))
        assert log.ok and log.metrics["torque_clamp_ticks"] == 0
        e = log.arrays["x_ref_world_m"] - log.arrays["x_tool_world_m"]
        assert np.linalg.norm(e, axis=1).max() < 0.010
        assert np.abs(e[-1, :2]).max() < 1e-4
        eta, m_true, dm, kp = 0.97, 1.56, 0.125, 2000.0
        dz = 0.0 if ideal else (eta * (m_true + dm) - m_true) * 9.81 / (eta * kp)
        assert abs(-e[-1, 2] - dz) < 0.02 * 3.765e-4, (e[-1, 2], dz)


def test_a_run_that_ends_before_its_disturbance_keeps_its_metrics():
    """The tap test stopped at 0.5 s, before its 1 s strike: the metrics are written, with no
    disturbance peak or oscillation frequency."""
    log = loop.run(loop.build(load_scenario("ch2_tap_test", ["duration_s=0.5"])))
    assert log.ok and len(log.arrays["t_s"]) == 150
    assert log.metrics["disturbance_peak_force_true_N"] is None
    assert log.metrics["oscillation_freq_rad_s"] is None


def test_a_soft_sensor_cover_sets_k2_and_the_sensor_reads_at_it():
    """``plant.sensor_stiffness_N_per_m`` (a soft cover on the sensor, §8.3) sets k2 on the
    three slides; the analysis reads that k2, and the sensor reads its deflection at it, so an
    open-loop 20 N press measures what it did on the stiff sensor (the 18.6 N of §2.7.4)."""
    from ddarm.run.models import params_from_scenario

    sets = ["plant.sensor_stiffness_N_per_m=5e4", "duration_s=2.0"]
    sim = loop.build(load_scenario("press_soft", sets))
    m = sim.plant.model
    slides = [m.jnt_stiffness[j] for j in range(m.njnt) if m.joint(j).name.startswith("sensor")]
    assert len(slides) == 3 and all(k == 5e4 for k in slides)
    assert params_from_scenario("press_soft", sets).k2 == 5e4
    soft = loop.run(sim).metrics["steady_force_meas_N"]
    stiff = loop.run(loop.build(load_scenario("press_soft", ["duration_s=2.0"])))
    assert abs(soft - stiff.metrics["steady_force_meas_N"]) < 0.05


def test_the_force_sensor_is_composed_onto_the_arms_flange():
    """The DD Arm II's file ends at its flange site; composition attaches the force sensor's
    slides and the tool there (models/sensors/force_sensor.xml), with k2 = 5e5 N/m and
    c2 = 3651 N·s/m, the tool 0.034 m below the flange body. Pinocchio, built from the same
    composed file, has the same tool tip as MuJoCo at a random pose."""
    import mujoco
    import pinocchio as pin

    from ddarm.plant.compose import SENSOR_JOINTS, arm_spec, composed_arm_file, model_path

    raw = mujoco.MjSpec.from_file(str(model_path("ddarm2")))
    assert raw.joint("sensor_z") is None and raw.site("flange") is not None
    m = arm_spec("ddarm2").compile()
    for name in SENSOR_JOINTS:
        j = m.joint(name)
        assert j.stiffness[0] == 5e5 and m.dof_damping[j.dofadr[0]] == 3651.0
    tool = m.body("tool")
    assert m.body(int(tool.parentid[0])).name == "wrist_flange"
    assert tool.pos == pytest.approx([0.0, 0.0, -0.034])
    d = mujoco.MjData(m)
    q = np.array([0.4, -0.9, -0.1, 0.3, 0.2, -0.5])
    d.qpos[:6] = q
    mujoco.mj_kinematics(m, d)
    pm = pin.buildModelFromMJCF(str(composed_arm_file("ddarm2")))
    pd = pm.createData()
    pin.framesForwardKinematics(pm, pd, np.concatenate([q, np.zeros(3)]))
    tip = pd.oMf[pm.getFrameId("tool_tip")].translation
    assert np.abs(tip - d.site_xpos[m.site("tool_tip").id]).max() < 1e-12


def test_an_arm_without_a_flange_is_refused_by_name(tmp_path):
    """An arm file with neither sensor slides nor a flange site: the error names the site."""
    from ddarm.plant.compose import arm_spec

    bare = tmp_path / "bare.xml"
    bare.write_text('<mujoco><worldbody><body name="b"><joint name="j1"/>'
                    '<geom size="0.1"/></body></worldbody></mujoco>')  # fmt: skip
    with pytest.raises(ModelFileError, match="flange"):
        arm_spec(str(bare))


def test_nested_frames_fold_into_their_bodies():
    """A body inside two frames (each turned and moved): folded into the body's own
    placement, MuJoCo puts it where it was, to 1e-12."""
    import mujoco

    from ddarm.plant.compose import _flatten_frames

    outer = '<frame pos="0.1 0.2 0.3" quat="0.9238795 0.3826834 0 0">'
    inner = '<frame pos="0 0.5 0" quat="0.7071068 0 0 0.7071068">'
    body = '<body name="b" pos="0.1 0 0"><joint name="j1"/><geom size="0.1"/></body>'
    xml = f"<mujoco><worldbody>{outer}{inner}{body}</frame></frame></worldbody></mujoco>"
    flat = _flatten_frames(xml)
    assert "<frame" not in flat
    poses = []
    for text in (xml, flat):
        m = mujoco.MjModel.from_xml_string(text)
        d = mujoco.MjData(m)
        mujoco.mj_kinematics(m, d)
        poses.append((d.xpos[1].copy(), d.xquat[1].copy()))
    assert np.abs(poses[0][0] - poses[1][0]).max() < 1e-12
    assert np.abs(poses[0][1] - poses[1][1]).max() < 1e-12


def test_an_arm_with_the_sensors_names_or_relative_assets(tmp_path):
    """An arm that already has a body named 'tool' is refused, naming it; an arm whose
    compiler reads meshes from a folder of its own gets that folder absolute in the composed
    file (which lives elsewhere)."""
    from ddarm.plant.compose import arm_spec, composed_arm_file

    body = '<body name="{b}"><joint name="j1"/><geom size="0.1"/><site name="flange"/></body>'
    clash = tmp_path / "clash.xml"
    clash.write_text(f"<mujoco><worldbody>{body.format(b='tool')}</worldbody></mujoco>")
    with pytest.raises(ModelFileError, match="tool"):
        arm_spec(str(clash))
    meshes = tmp_path / "meshy.xml"
    meshes.write_text('<mujoco><compiler meshdir="meshes"/><worldbody>'
                      f"{body.format(b='link1')}</worldbody></mujoco>")  # fmt: skip
    text = composed_arm_file(str(meshes)).read_text()
    assert f'meshdir="{(tmp_path / "meshes").resolve()}' in text
