"""Linearize the MuJoCo plant in contact under the ideal (continuous, noise-free) control law.

The loop's controller sees quantized, delayed, sampled signals; for comparison with the
thesis' continuous model the law is closed here on the true state at every physics step,
through the ideal sensor model (:class:`~ddarm.sensing.IdealSensors`) and the plant's own
torque mapping (:meth:`~ddarm.plant.Plant.torque`).
``mujoco.mjd_transitionFD`` gives the discrete open-loop (A, B); the law's state feedback K
comes from central differences; the continuous poles are log(eig(A + B K)) / dt.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ddarm.control.controller import ReferenceSample
from ddarm.errors import ScenarioError
from ddarm.run.loop import Simulation
from ddarm.sensing import IdealSensors, ideal_sensors


@dataclass(frozen=True)
class ContactLinearization:
    """Continuous poles of the closed loop and which of them belong to the force axis."""

    poles: np.ndarray  # (2 nv,) [1/s]
    axis_share: np.ndarray  # (2 nv,) fraction of each mode's eigenvector on the force-axis dofs
    equilibrium_force_N: float  # spring force along the force axis at the equilibrium

    def axis_poles(self, threshold: float = 0.9) -> np.ndarray:
        """Poles whose modes live on the force axis (arm joint 3, sensor z, environment)."""
        return self.poles[self.axis_share >= threshold]

    def environment_pole(self) -> complex:
        """The slowest complex force-axis pole (upper half plane)."""
        p = self.axis_poles()
        c = p[(np.abs(p.imag) > 1e-6) & (p.imag > 0)]
        return complex(c[np.argmin(np.abs(c))])

    def slow_sensor_pole(self) -> float:
        """The slowest real force-axis pole."""
        p = self.axis_poles()
        r = p[np.abs(p.imag) <= 1e-6].real
        return float(r[np.argmin(np.abs(r))])


def _ideal_torque(
    sim: Simulation, sensors: IdealSensors, ref: ReferenceSample, qpos: np.ndarray, qvel: np.ndarray
) -> np.ndarray:
    """The motor torques of ``sim``'s law closed on the true state (ideal sensors), mapped by
    the plant's own actuation."""
    lay = sim.plant.layout
    obs = sensors.read(qpos[lay.arm_qpos], qvel[lay.arm_dof], qpos[lay.sensor_qpos], ref.t_s)
    cmd = sim.controller.compute(obs, ref)
    kin = obs.kin
    tau = cmd.tau_joint_Nm
    if sim.posture is not None:  # the loop's hold of an arm whose force drives every joint
        tau = tau + sim.posture(obs.q, obs.qd, kin.R_tool_world, kin.J_tool_world)
    return sim.plant.torque(tau, cmd.force_world_N, kin.gravity_Nm, kin.J_tool_world)


def linearize_in_contact(
    sim: Simulation,
    settle_s: float = 2.0,
    axis_dofs: tuple[str, ...] = ("j3", "sensor_z", "env_normal"),
) -> ContactLinearization:
    """Settle ``sim``'s plant under the ideal law at its t = 0 references, then linearize.
    ``axis_dofs`` name the force axis' dofs (the DD Arm II's z slide j3, the sensor's z
    slide, the surface): an arm without a z slide is refused."""

    lay = sim.plant.layout
    if "j3" in axis_dofs and not lay.held_joints:
        raise ScenarioError(sim.resolved.source, [("plant.model", (
            "the contact linearization reads the force axis off the DD Arm II's z slide (j3); "
            "this arm's force drives every joint, and no one joint is its axis"))])  # fmt: skip
    m, d = sim.plant.model, sim.plant.data
    ref = sim.references.at(0.0)
    ideal = ideal_sensors(sim.sensor_setup())
    for _ in range(round(settle_s / m.opt.timestep)):
        d.ctrl[:] = _ideal_torque(sim, ideal, ref, d.qpos, d.qvel)
        mujoco.mj_step(m, d)
    if lay.env_body >= 0 and d.ncon == 0:
        raise ScenarioError(sim.resolved.source, [("reference.force", (
            f"the tool is not in contact after settling {settle_s:g} s under the references at "
            f"t = 0 (force {ref.force_N:g} N): a linearization in contact needs the force "
            "reference to press from the start (as ch2_tap_test does)"))])  # fmt: skip
    qpos0, qvel0 = d.qpos.copy(), d.qvel.copy()
    u0 = _ideal_torque(sim, ideal, ref, qpos0, qvel0)
    nv, nu = m.nv, m.nu
    # State feedback K = ∂τ/∂(dq, v) by central differences (all joints are hinges or slides).
    K = np.zeros((nu, 2 * nv))
    eps = 1e-6
    for i in range(2 * nv):
        dp, dm = qpos0.copy(), qpos0.copy()
        vp, vm = qvel0.copy(), qvel0.copy()
        if i < nv:
            dp[i] += eps
            dm[i] -= eps
        else:
            vp[i - nv] += eps
            vm[i - nv] -= eps
        tau_p = _ideal_torque(sim, ideal, ref, dp, vp)
        K[:, i] = (tau_p - _ideal_torque(sim, ideal, ref, dm, vm)) / (2 * eps)
    d.qpos[:], d.qvel[:], d.ctrl[:] = qpos0, qvel0, u0
    mujoco.mj_forward(m, d)
    A = np.zeros((2 * nv, 2 * nv))
    B = np.zeros((2 * nv, nu))
    mujoco.mjd_transitionFD(m, d, 1e-7, True, A, B, None, None)
    lam, vec = np.linalg.eig(A + B @ K)
    poles = np.log(lam.astype(complex)) / m.opt.timestep
    names = sim.plant.layout.dof_names
    idx = [i for i, n in enumerate(names) if n in axis_dofs]
    rows = idx + [nv + i for i in idx]
    share = np.sum(np.abs(vec[rows]) ** 2, axis=0) / np.sum(np.abs(vec) ** 2, axis=0)
    force = float(
        sim.plant.layout.sensor_stiffness_N_per_m * qpos0[sim.plant.layout.sensor_qpos][2]
    )
    return ContactLinearization(poles, share, force)
