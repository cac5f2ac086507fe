"""The arm a saved run was made with, as its exports need it: the joint names and kinds (a
column's unit), and the tool frame's orientation at each tick.

A run logs the true tool-tip position (``x_tool_world_m``) but not the tool frame's orientation.
It is computed here from the logged true joint angles ``q`` by the controller's model of the arm
(:class:`~ddarm.dynamics.ArmModel`, Pinocchio, built from the run's ``plant.model``): the force
sensor's slides translate the tool and never turn it, so the rigid arm's tool frame at ``q`` is
the true one. Building the model reads the arm file (no simulation is built); the orientation of
a tick costs a few microseconds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ddarm.dynamics import ArmModel
from ddarm.errors import InputError
from ddarm.results.runlog import RunLog

#: The frame the tool tip's pose is given in, and the tool frame's own name (the model's).
WORLD_FRAME = "world"
TOOL_FRAME = ArmModel.TOOL_FRAME


@dataclass(frozen=True)
class RunArm:
    """A run's arm, read off its model file: ``model`` as the run names it, the joints' names
    (the columns of ``q``, ``qd``, ``tau_Nm`` in order) and whether each is prismatic (a slide:
    metres and newtons) or revolute (radians and newton-metres)."""

    model: str
    joint_names: tuple[str, ...]
    prismatic: tuple[bool, ...]


def arm_model_of(log: RunLog, where: str) -> ArmModel:
    """The Pinocchio model of the arm ``log`` ran, from its resolved ``plant.model`` (a name,
    or a path as the run was invoked); :class:`InputError` naming ``where`` (the run) where
    the model is not found or does not have the run's joints."""
    name = str(log.scenario.get("plant", {}).get("model", "ddarm2"))
    try:
        arm = ArmModel(name)
    except InputError as exc:
        raise InputError(
            f"{where}: the run's arm model {name!r} is needed for its joint names and tool "
            f"orientation, and cannot be read: {exc}"
        ) from None
    joints = log.arrays["q"].shape[1]
    if arm.n_joints != joints:
        raise InputError(
            f"{where}: the run has {joints} joints, but its arm model {name!r} has "
            f"{arm.n_joints} (was the model file changed since the run?)"
        )
    return arm


def run_arm(log: RunLog, arm: ArmModel) -> RunArm:
    """The :class:`RunArm` of ``log``'s arm ``arm`` (:func:`arm_model_of`)."""
    kinds = [arm.model.joints[j].shortname() for j in range(1, arm.model.njoints)]
    return RunArm(
        model=str(log.scenario.get("plant", {}).get("model", "ddarm2")),
        joint_names=tuple(arm.joint_names),
        prismatic=tuple(kind.startswith("JointModelP") for kind in kinds),
    )


def tool_quaternions_xyzw(arm: ArmModel, q: np.ndarray) -> np.ndarray:
    """The tool frame's orientation in world at each row of ``q`` (n, joints), as unit
    quaternions (n, 4) in ROS's order (x, y, z, w). Of the two quaternions of a rotation each
    row takes the one nearer the previous row's, so that a plot of them is continuous."""
    out = np.empty((len(q), 4))
    for k, q_k in enumerate(q):
        _, R = arm.tool_pose(q_k)
        out[k] = pin.Quaternion(R).normalized().coeffs()  # (x, y, z, w)
    if len(out):
        flip = np.einsum("ij,ij->i", out[1:], out[:-1]) < 0  # a sign change from the last row
        signs = np.cumprod(np.where(flip, -1.0, 1.0))
        out[1:] *= signs[:, None]
    return out
