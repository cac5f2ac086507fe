"""The plant: one MuJoCo model and its data, stepped under zero-order-hold torques."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial

import mujoco
import numpy as np

from ddarm.core.toollogs import first_bad_state
from ddarm.errors import NonFiniteTorqueError, SimulationUnstableError
from ddarm.plant.actuation import CLAMPED, command_torque
from ddarm.plant.compose import ArmLayout

_ZERO3 = np.zeros(3)
_count_nonzero = np.count_nonzero

_BAD_STATE_WARNINGS = (
    (int(mujoco.mjtWarning.mjWARN_BADQPOS), "bad qpos"),
    (int(mujoco.mjtWarning.mjWARN_BADQVEL), "bad qvel"),
    (int(mujoco.mjtWarning.mjWARN_BADQACC), "bad qacc"),
    (int(mujoco.mjtWarning.mjWARN_BADCTRL), "bad ctrl"),
)


class Plant:
    """A compiled model, its state, and the motors' torque limits.

    The controller never reads this object: the loop hands its state to the sensors only.
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.layout = ArmLayout.of(model)
        self.dt_s = float(model.opt.timestep)
        self.torque_limit_Nm = model.actuator_ctrlrange[:, 1].copy()  # (joints,) [N·m or N]
        self._force_joints = self.layout.force_joints
        n = self.layout.n_arm
        self._zero_gravity, self._zero_jacobian = np.zeros(n), np.zeros((6, n))
        self.clamp_count = 0
        self._warn_counts = np.zeros(len(_BAD_STATE_WARNINGS), dtype=np.int64)
        self._bind_warnings()
        self._ctrl = self.data.ctrl  # a view of MjData's memory, made once

    def _bind_warnings(self) -> None:
        # A view of MjData's warning counters from the first bad-state code to the last (they
        # are contiguous in mjtWarning): checking it after each tick is one numpy call, and
        # check_stable's slow path looks at each code itself.
        codes = [code for code, _ in _BAD_STATE_WARNINGS]
        #: MuJoCo's counts of its bad-state warnings (a view: nonzero once one was raised)
        self.bad_state_counts = self.data.warning.number[min(codes) : max(codes) + 1]

    # -- state ------------------------------------------------------------------------------
    def set_arm(self, q_arm: np.ndarray) -> None:
        """Place the arm at joint angles ``q_arm`` (one per joint), at rest, with every spring
        at its static equilibrium under gravity (sensor sag, environment sag)."""
        m, d, lay = self.model, self.data, self.layout
        mujoco.mj_resetData(m, d)
        d.qpos[lay.arm_qpos] = q_arm
        g = -float(m.opt.gravity[2])
        mujoco.mj_kinematics(m, d)
        # The sensor slides carry the tool weight; their axes are the tool frame's.
        R = d.xmat[lay.tool_body].reshape(3, 3)
        weight_tool = R.T @ np.array([0.0, 0.0, -lay.tool_mass_kg * g])
        d.qpos[lay.sensor_qpos] = weight_tool / lay.sensor_stiffness_N_per_m
        if lay.env_qpos >= 0:
            k = float(m.jnt_stiffness[m.dof_jntid[lay.env_dof]])
            w = float(m.body_subtreemass[lay.env_body]) * g
            d.qpos[lay.env_qpos] = -w * float(lay.env_axis_world[2]) / k
        mujoco.mj_forward(m, d)
        self._warn_counts[:] = 0

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def sensor_deflection_m(self) -> np.ndarray:
        """Deflection of the sensor slides in the tool frame, (3,) [m] (a copy)."""
        return self.data.qpos[self.layout.sensor_qpos].copy()

    # -- actuation and stepping: the one path of the loop, the linearization and the tests --
    def actuate(
        self,
        tau_joint_Nm: np.ndarray,
        force_world_N: np.ndarray,
        gravity_Nm: np.ndarray,
        J_tool_world: np.ndarray,
        k: int,
        tau_rows: np.ndarray,
        force_rows: np.ndarray,
    ) -> None:
        """Send a command to the motors: τ = τ_joint + g + J_vᵀ f (the force through the
        layout's ``force_joints``: joints 1-3 on the DD Arm II), clamped to the motor limits,
        written to ``data.ctrl`` and to row ``k`` of ``tau_rows`` (n, joints); the force is
        recorded in row ``k`` of ``force_rows`` (n, 3).

        One compiled call (:func:`~ddarm.plant.actuation.command_torque`). A clamp is counted
        (:attr:`clamp_count`); a NaN or infinite torque raises
        :class:`NonFiniteTorqueError` naming the motor, and nothing reaches the motors.
        """
        status = command_torque(
            tau_joint_Nm, gravity_Nm, force_world_N, J_tool_world, self.torque_limit_Nm,
            self._force_joints, self._ctrl, k, tau_rows, force_rows,
        )  # fmt: skip
        if status == CLAMPED:
            self.clamp_count += 1
        elif status < 0:
            self.refuse(status, tau_rows[k])

    def torque(
        self,
        tau_joint_Nm: np.ndarray,
        force_world_N: np.ndarray,
        gravity_Nm: np.ndarray,
        J_tool_world: np.ndarray,
    ) -> np.ndarray:
        """The clamped motor torques (one per motor) :meth:`actuate` would send for this
        command, without sending them (for the linearization)."""
        tau, f = np.zeros((1, len(self._ctrl))), np.zeros((1, 3))
        status = command_torque(
            tau_joint_Nm, gravity_Nm, force_world_N, J_tool_world, self.torque_limit_Nm,
            self._force_joints, np.zeros(len(self._ctrl)), 0, tau, f,
        )  # fmt: skip
        if status < 0:
            self.refuse(status, tau[0])
        return tau[0]

    def refuse(self, status: int, tau_row: np.ndarray) -> None:
        """The error for :func:`~ddarm.plant.actuation.command_torque`'s status −1 − j: motor
        j's torque (left in ``tau_row``) is NaN or infinite."""
        j = -1 - status
        raise NonFiniteTorqueError(self.time_s, self.model.actuator(j).name, float(tau_row[j]))

    def set_torque(self, tau_Nm: np.ndarray) -> np.ndarray:
        """Send joint torques (one per motor) to the motors, clamped to their limits (no gravity
        compensation, no Cartesian force); returns the torque actually commanded."""
        out = np.zeros((1, len(self._ctrl)))
        self.actuate(
            np.asarray(tau_Nm, dtype=float),
            _ZERO3,
            self._zero_gravity,
            self._zero_jacobian,
            0,
            out,
            np.zeros((1, 3)),
        )
        return out[0]

    def apply_force(self, body: int, force_world_N: np.ndarray) -> None:
        """Hold an external force (3,) [N] on ``body`` (a disturbance) until changed."""
        self.data.xfrc_applied[body, :3] = force_world_N

    def stepper(self) -> Callable[[int], None]:
        """The physics under the held torques: ``stepper()(n)`` advances ``n`` > 0 substeps
        (``mj_step`` with this model and data bound, so the 300 Hz path pays no Python frame
        per call)."""
        return partial(mujoco.mj_step, self.model, self.data)

    def check_stable(self, last_good_time_s: float) -> None:
        """Raise :class:`SimulationUnstableError` if MuJoCo flagged a bad state (a non-finite or
        huge qpos, qvel, qacc or ctrl)."""
        if not _count_nonzero(self.bad_state_counts):
            return
        w = self.data.warning
        first = first_bad_state()  # MuJoCo's own first report, where a run collects them
        if first is not None:
            for i, (code, _) in enumerate(_BAD_STATE_WARNINGS):
                self._warn_counts[i] = w[code].number
            dof = (
                self.layout.dof_names[first.dof]
                if first.field != "CTRL" and 0 <= first.dof < len(self.layout.dof_names)
                else str(first.dof)
            )
            raise SimulationUnstableError(
                last_good_time_s, dof, f"bad {first.field.lower()}", first.time_s, first.dof
            )
        for i, (code, label) in enumerate(_BAD_STATE_WARNINGS):
            n = w[code].number
            if n != self._warn_counts[i]:
                self._warn_counts[i] = n
                info = int(w[code].lastinfo)
                dof = (
                    self.layout.dof_names[info]
                    if label != "bad ctrl" and 0 <= info < len(self.layout.dof_names)
                    else str(info)
                )
                raise SimulationUnstableError(last_good_time_s, dof, label)
