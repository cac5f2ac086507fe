"""The controller's model of the arm (Pinocchio), built from the plant's own MJCF."""

from ddarm.dynamics.arm_model import ArmModel, Kinematics

__all__ = ["ArmModel", "Kinematics"]
