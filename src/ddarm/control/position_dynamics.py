"""Position control with dynamics compensation: resolved acceleration (thesis eq. 4.22)."""

from __future__ import annotations

import numpy as np

from ddarm.control.controller import Command, Controller, Mode, ReferenceSample, vector3
from ddarm.control.gains import gains
from ddarm.control.position import PositionGains, PositionLaw
from ddarm.dynamics import ArmModel
from ddarm.sensing import Observation


@gains
class PositionDynamicsGains:
    """K_p [1/s²] and K_v [1/s] per axis of u = ẍ_c + K_v (ẋ_c − ẋ) + K_p (x_c − x); wrist PD."""

    kp_per_s2: tuple[float, float, float] = (900.0, 900.0, 900.0)
    kv_per_s: tuple[float, float, float] = (50.0, 50.0, 50.0)
    wrist_kp_Nm_per_rad: tuple[float, float, float] = (50.0, 50.0, 50.0)
    wrist_kd_Nms_per_rad: tuple[float, float, float] = (1.5, 1.5, 1.5)

    def __post_init__(self) -> None:
        vector3(self.kp_per_s2, "kp_per_s2")
        vector3(self.kv_per_s, "kv_per_s")
        vector3(self.wrist_kp_Nm_per_rad, "wrist_kp_Nm_per_rad")
        vector3(self.wrist_kd_Nms_per_rad, "wrist_kd_Nms_per_rad")


class PositionDynamicsController(Controller):
    """u = ẍ_c + K_v (ẋ_c − ẋ) + K_p (x_c − x) [m/s²] (eq. 4.22), f = Λ₁₋₃(q) u [N],
    τ += C(q, q̇) q̇: the arm's own inertia decouples the axes, so each follows
    s² + K_v s + K_p. ẍ_c is zero on the straight-line paths; J̇ q̇ is neglected."""

    law = "position_dynamics"
    description = "resolved-acceleration position control with dynamics compensation (4.22)"
    mode = Mode.POSITION
    Gains = PositionDynamicsGains
    gains: PositionDynamicsGains
    needs_arm = True

    def setup(self) -> None:
        assert self.arm is not None  # needs_arm: the base class built one if none was given
        self._arm: ArmModel = self.arm
        g = self.gains
        self._kp, self._kv = np.array(g.kp_per_s2), np.array(g.kv_per_s)
        # the wrist's joint PD, shared with the other laws (its Cartesian part is unused)
        self._wrist = PositionLaw(
            PositionGains(
                wrist_kp_Nm_per_rad=g.wrist_kp_Nm_per_rad,
                wrist_kd_Nms_per_rad=g.wrist_kd_Nms_per_rad,
            )
        )

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        u = self._kp * (ref.x_world_m - obs.x_tool_world_m) + self._kv * (
            ref.xd_world_m_s - obs.xd_tool_world_m_s
        )
        f = self._arm.arm_inertia(obs.q).dot(u)
        _, tau = self._wrist(obs, ref)
        tau += self._arm.coriolis(obs.q, obs.qd)
        return Command(f, tau)
