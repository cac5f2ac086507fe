"""ArmModel: forward kinematics, tool Jacobian, mass matrix, gravity, bias forces, Λ.

Built with ``pinocchio.buildModelFromMJCF`` from the same MJCF file as the plant, reduced to the
arm's six joints: the sensor slides are locked at zero (the tool becomes rigid) and the
environment, a second body tree, is not read at all.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ddarm.core import paths
from ddarm.dynamics.pose import orientation_error
from ddarm.errors import ModelFileError

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class Kinematics(NamedTuple):
    """The arm's kinematics at one configuration, as the controller computes it.

    Immutable, and its arrays are its own: later evaluations of the model never change them.
    """

    x_tool_world_m: np.ndarray  # (3,) tool-tip position [m]
    R_tool_world: np.ndarray  # (3, 3) tool frame orientation in world
    J_tool_world: np.ndarray  # (6, joints) [linear m/rad or m/m; angular rad/rad] world-aligned
    gravity_Nm: np.ndarray  # (joints,) joint torques that hold the arm against gravity [N·m or N]


class ArmModel:
    """Pinocchio model of the six-joint arm with a rigid tool.

    ``tool_mass_error_kg`` adds a point mass at the tool (positive: the model believes the
    tool heavier than it is), one of the modelling errors of the default plant;
    ``inertia_scale`` scales every link's mass and inertia and every rotor's inertia (the
    model-mismatch fault).
    """

    TOOL_FRAME = "tool_tip"

    def __init__(
        self,
        model_name: str = "ddarm2",
        *,
        tool_mass_error_kg: float = 0.0,
        inertia_scale: float = 1.0,
    ) -> None:
        from ddarm.plant.compose import arm_structure, composed_arm_file  # lazy: defers mujoco

        path = paths.find("model", model_name)
        self.path = Path(path)
        try:  # the arm as the plant composes it, its force sensor and tool on its flange
            full = pin.buildModelFromMJCF(str(composed_arm_file(str(path))))
        except ModelFileError:
            raise
        except Exception as exc:
            raise ModelFileError(str(path), str(exc)) from exc
        lock = [
            j
            for j in range(1, full.njoints)
            if full.names[j].startswith(("sensor", "Composite_sensor"))
        ]
        if not lock:
            raise ModelFileError(str(path), "no sensor joints found to lock")
        self.full_model = full
        self.model = pin.buildReducedModel(full, lock, pin.neutral(full))
        #: the leading joints the Cartesian force drives (the DD Arm II's 1-3; all on the Panda)
        self.force_joints = arm_structure(str(path)).layout.force_joints
        self.tool_frame_id = self.model.getFrameId(self.TOOL_FRAME)
        if not 0 < inertia_scale < np.inf:
            raise ValueError(f"inertia_scale must be > 0, got {inertia_scale}")
        if inertia_scale != 1.0:  # a model-mismatch fault: every link's and rotor's inertia
            for i in range(1, self.model.njoints):
                body = self.model.inertias[i]
                self.model.inertias[i] = pin.Inertia(
                    body.mass * inertia_scale, body.lever.copy(), body.inertia * inertia_scale
                )
            self.model.armature = self.model.armature * inertia_scale
        if tool_mass_error_kg != 0.0:
            tool = self.model.frames[self.model.getFrameId("tool")]
            extra = pin.Inertia(tool_mass_error_kg, np.zeros(3), np.zeros((3, 3)))
            self.model.inertias[tool.parentJoint] += tool.placement.act(extra)
        self.data = self.model.createData()
        self.joint_names = tuple(self.model.names[1:])
        # A reference into data.oMf (Boost.Python keeps data alive): it follows every update
        # of the frame, and reading it is cheaper than indexing oMf each tick.
        self._tool_placement = self.data.oMf[self.tool_frame_id]

    # -- per-tick quantities ---------------------------------------------------------------------
    def kinematics(self, q: np.ndarray) -> Kinematics:
        """Tool pose, Jacobian and gravity torques at ``q`` (joints,)."""
        J, g, H = self.evaluate(q)
        return Kinematics(H[:3, 3], H[:3, :3], J, g.copy())

    def evaluate(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The loop's three Pinocchio calls at ``q`` (joints,): the tool Jacobian J (6, joints), the
        gravity torques g (joints,) and the tool pose H (4, 4) in world. J and H are new arrays;
        g is a view into the model's data, overwritten by the next evaluation."""
        m, d = self.model, self.data
        J = pin.computeFrameJacobian(m, d, q, self.tool_frame_id, _LWA)  # also places the frame
        g = pin.computeGeneralizedGravity(m, d, q)
        return J, g, self._tool_placement.homogeneous

    # -- dynamics --------------------------------------------------------------------------
    def tool_position(self, q: np.ndarray) -> np.ndarray:
        """Tool-tip position (3,) [m] at ``q``."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.tool_frame_id].translation.copy()

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """Tool Jacobian (6, joints) in the world-aligned frame at the tool tip."""
        return pin.computeFrameJacobian(self.model, self.data, q, self.tool_frame_id, _LWA).copy()

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space mass matrix M(q) (joints, joints) [kg, kg·m, kg·m²]."""
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torques g(q) (joints,)."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Bias torques C(q, q̇) q̇ + g(q) (joints,)."""
        return pin.nonLinearEffects(self.model, self.data, q, qd).copy()

    def cartesian_inertia(self, q: np.ndarray) -> np.ndarray:
        """Translational Cartesian inertia at the tool tip, Λ = (J_v M⁻¹ J_vᵀ)⁻¹ (3, 3) [kg].

        Only the linear rows J_v of the Jacobian are used: with the tool hanging straight down
        the roll-pitch-roll wrist is at its singularity (joints 4 and 6 share an axis, and both
        are parallel to joints 1 and 2), so the full 6x6 Λ does not exist there.
        """
        Jv = self.jacobian(q)[:3]
        M = self.mass_matrix(q)
        return np.linalg.inv(Jv @ np.linalg.solve(M, Jv.T))

    def arm_inertia(self, q: np.ndarray) -> np.ndarray:
        """Cartesian inertia of the tool tip driven by the joints the force drives, the others
        held rigid, Λ_f = (J_f M_f⁻¹ J_fᵀ)⁻¹ (3, 3) [kg]: the mass the loop's force mapping
        moves (the DD Arm II: joints 1-3, the wrist rigid; the Panda: all seven joints)."""
        f = self.force_joints
        J = self.jacobian(q)[:3, :f]
        M = self.mass_matrix(q)[:f, :f]
        return np.linalg.inv(J @ np.linalg.solve(M, J.T))

    def coriolis(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Coriolis and centrifugal torques C(q, q̇) q̇ (joints,) (bias without gravity)."""
        return self.bias(q, qd) - self.gravity(q)

    @property
    def n_joints(self) -> int:
        """The arm's joints (6 on the DD Arm II, 7 on the Panda)."""
        return int(self.model.nq)

    def tool_pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The tool tip's position (3,) [m] and frame (3, 3) in world at ``q``."""
        pin.framesForwardKinematics(self.model, self.data, q)
        H = self.data.oMf[self.tool_frame_id]
        return H.translation.copy(), H.rotation.copy()

    def inverse_kinematics_pose(
        self,
        x_tool_world_m: np.ndarray,
        R_tool_world: np.ndarray,
        q_rest: np.ndarray,
    ) -> np.ndarray:
        """Joints (n,) that put the tool tip at ``x_tool_world_m`` with the tool frame
        ``R_tool_world`` (3, 3), nearest the posture ``q_rest`` (n,): damped least squares on
        the six-dimensional pose error from ``q_rest``, the self-motion pulled toward it in the
        Jacobian's null space (the posture law's rest point). Raises ValueError when the pose
        is out of reach or its joints out of their ranges (naming them)."""
        q = np.array(q_rest, dtype=float)
        target = np.asarray(x_tool_world_m, dtype=float)
        for _ in range(500):
            x, R = self.tool_pose(q)
            err = np.concatenate([target - x, orientation_error(R, R_tool_world)])
            if np.linalg.norm(err) < 1e-13:
                break
            J = self.jacobian(q)
            J_pinv = np.linalg.pinv(J, rcond=1e-6)
            pull = 0.2 * (q_rest - q)  # toward the posture, in the null space (exactly)
            q += J_pinv @ err + pull - J_pinv @ (J @ pull)
        x, R = self.tool_pose(q)
        miss = max(np.linalg.norm(target - x), np.linalg.norm(orientation_error(R, R_tool_world)))
        if miss > 1e-6:
            raise ValueError(
                f"tool position {target.tolist()} with the start's orientation is out of the "
                "arm's reach"
            )
        self._check_ranges(q, target, "move the start, or start.posture_rad")
        return q

    def inverse_kinematics(
        self,
        x_tool_world_m: np.ndarray,
        wrist_rad: np.ndarray | None = None,
        q_guess: np.ndarray | None = None,
    ) -> np.ndarray:
        """Joints (6,) of a six-joint arm with a held wrist (the DD Arm II) that put the tool
        tip at ``x_tool_world_m`` with the wrist at ``wrist_rad`` (3,), by damped least squares
        on joints 1-3 from ``q_guess``."""
        q = np.array(q_guess if q_guess is not None else [0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.0])
        q[3:] = wrist_rad if wrist_rad is not None else 0.0
        target = np.asarray(x_tool_world_m, dtype=float)
        for _ in range(100):
            err = target - self.tool_position(q)
            if np.linalg.norm(err) < 1e-12:
                break
            J = self.jacobian(q)[:3, :3]
            q[:3] += np.linalg.solve(J.T @ J + 1e-9 * np.eye(3), J.T @ err)
        if np.linalg.norm(target - self.tool_position(q)) > 1e-6:
            raise ValueError(f"tool position {target.tolist()} is out of the arm's reach")
        self._check_ranges(q, target, "move the start into the arm's workspace")
        return q

    def _check_ranges(self, q: np.ndarray, target: np.ndarray, hint: str) -> None:
        """Raise ValueError, naming them, where joints ``q`` (n,) that reach ``target`` [m]
        are out of their ranges."""
        lo, hi = self.model.lowerPositionLimit, self.model.upperPositionLimit
        units = ["m" if "P" in j.shortname() else "rad" for j in list(self.model.joints)[1:]]
        outside = [
            f"{name} {v:.4g} {unit} outside [{a:.4g}, {b:.4g}]"
            for name, v, a, b, unit in zip(self.joint_names, q, lo, hi, units, strict=True)
            if not a <= v <= b
        ]
        if outside:
            raise ValueError(
                f"tool position {target.tolist()} needs joints out of their ranges: "
                f"{'; '.join(outside)} ({hint})"
            )
