"""Cartesian position control with gravity compensation; the wrist held in joint space."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import ConfigDict

from ddarm.control.controller import Command, Controller, Mode, vector3
from ddarm.reference import ReferenceSample
from ddarm.sensing import Observation


@dataclass(frozen=True)
class PositionGains:
    """Gains of the Cartesian PD law and of the wrist's joint PD law."""

    __pydantic_config__ = ConfigDict(extra="forbid")

    kp_N_per_m: tuple[float, float, float] = (2000.0, 2000.0, 2000.0)
    kd_Ns_per_m: tuple[float, float, float] = (80.0, 80.0, 80.0)
    wrist_kp_Nm_per_rad: tuple[float, float, float] = (50.0, 50.0, 50.0)
    wrist_kd_Nms_per_rad: tuple[float, float, float] = (1.5, 1.5, 1.5)

    def __post_init__(self) -> None:
        vector3(self.kp_N_per_m, "kp_N_per_m")
        vector3(self.kd_Ns_per_m, "kd_Ns_per_m")
        vector3(self.wrist_kp_Nm_per_rad, "wrist_kp_Nm_per_rad")
        vector3(self.wrist_kd_Nms_per_rad, "wrist_kd_Nms_per_rad")


class PositionLaw:
    """The PD law's Cartesian force (3,) and wrist torques (6,), shared by hybrid laws.

    Gains are held as arrays so the 300 Hz tick does no conversions.
    """

    def __init__(self, g: PositionGains) -> None:
        self.kp = np.array(g.kp_N_per_m)  # (3,) [N/m]
        self.kd = np.array(g.kd_Ns_per_m)  # (3,) [N·s/m]
        self.kw = np.concatenate([np.zeros(3), g.wrist_kp_Nm_per_rad])  # (6,) [N·m/rad]
        self.dw = np.concatenate([np.zeros(3), g.wrist_kd_Nms_per_rad])  # (6,) [N·m·s/rad]
        self._wrist_src: np.ndarray | None = None
        self._kw_qw = np.zeros(6)  # K_w q_w,d, zero on joints 1-3

    def __call__(self, obs: Observation, ref: ReferenceSample) -> tuple[np.ndarray, np.ndarray]:
        if ref.wrist_rad is not self._wrist_src:  # the wrist reference rarely changes
            self._wrist_src = ref.wrist_rad
            self._kw_qw[3:] = self.kw[3:] * ref.wrist_rad
        f = self.kp * (ref.x_world_m - obs.x_tool_world_m)
        f += self.kd * (ref.xd_world_m_s - obs.xd_tool_world_m_s)
        tau = self._kw_qw - self.kw * obs.q
        tau -= self.dw * obs.qd
        return f, tau


class PositionController(Controller):
    """Cartesian PD with gravity compensation through Jᵀ; wrist joints held by joint PD.

    f = K_p (x_d − x) + K_d (ẋ_d − ẋ) [N], τ = J_vᵀ f + τ_wrist + g(q), with
    τ_wrist = K_w (q_w,d − q_w) − D_w q̇_w on joints 4-6. x and ẋ are the tool position and
    velocity the sensors report (resolvers through the model, eq. 6.11 velocity).
    """

    law = "position"
    description = "Cartesian PD position control with gravity compensation"
    mode = Mode.POSITION
    Gains = PositionGains

    def __init__(self, gains: PositionGains | None = None, period_s: float = 1 / 300) -> None:
        self.gains = gains or PositionGains()
        self._law = PositionLaw(self.gains)

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        f, tau = self._law(obs, ref)
        return Command(f, tau)
