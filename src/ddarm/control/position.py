"""Cartesian position control with gravity compensation; the wrist held in joint space."""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from pydantic import ConfigDict

from ddarm.control.controller import Command, Controller, Mode, vector3
from ddarm.dynamics import ArmModel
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


@numba.njit(cache=True)
def pd_law(
    gains: np.ndarray,
    kw_qw_ref: np.ndarray,
    x_ref: np.ndarray,
    x: np.ndarray,
    xd_ref: np.ndarray,
    xd: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    f_out: np.ndarray,
    tau_out: np.ndarray,
) -> None:
    """f = K_p (x_d − x) + K_d (ẋ_d − ẋ) (3,) and τ = K_w q_w,d − K_w q − D_w q̇ (6,), compiled
    (one call instead of nine numpy operations). ``gains`` (4, 6) holds the rows K_p, K_d
    (first three columns), K_w and D_w (see :class:`PositionLaw`); ``kw_qw_ref`` is K_w q_w,d."""
    for i in range(3):
        f = gains[0, i] * (x_ref[i] - x[i])
        f_out[i] = f + gains[1, i] * (xd_ref[i] - xd[i])
    for j in range(tau_out.shape[0]):
        tau = kw_qw_ref[j] - gains[2, j] * q[j]
        tau_out[j] = tau - gains[3, j] * qd[j]


class PositionLaw:
    """The PD law's Cartesian force (3,) and wrist torques (6,), shared by hybrid laws.

    The gains are held as one block so the 300 Hz tick does no conversions and passes one
    array to :func:`pd_law`: rows K_p [N/m] and K_d [N·s/m] (x, y, z in the first three
    columns), K_w [N·m/rad] and D_w [N·m·s/rad] (zero on joints 1-3).
    """

    def __init__(self, g: PositionGains) -> None:
        self.gains = np.zeros((4, 6))
        self.gains[0, :3] = g.kp_N_per_m
        self.gains[1, :3] = g.kd_Ns_per_m
        self.gains[2, 3:] = g.wrist_kp_Nm_per_rad
        self.gains[3, 3:] = g.wrist_kd_Nms_per_rad
        self._wrist_src: np.ndarray | None = None
        self._kw_qw = np.zeros(6)  # K_w q_w,d, zero on joints 1-3

    def operands(self, ref: ReferenceSample) -> tuple[np.ndarray, np.ndarray]:
        """The gains as :func:`pd_law` takes them: the block and K_w q_w,d."""
        if ref.wrist_rad is not self._wrist_src:  # the wrist reference rarely changes
            self._wrist_src = ref.wrist_rad
            self._kw_qw[3:] = self.gains[2, 3:] * ref.wrist_rad
        return self.gains, self._kw_qw

    def __call__(self, obs: Observation, ref: ReferenceSample) -> tuple[np.ndarray, np.ndarray]:
        f, tau = np.empty(3), np.empty(6)
        gains, kw_qw = self.operands(ref)
        pd_law(
            gains, kw_qw, ref.x_world_m, obs.x_tool_world_m, ref.xd_world_m_s,
            obs.xd_tool_world_m_s, obs.q, obs.qd, f, tau,
        )  # fmt: skip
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
    gains: PositionGains

    def __init__(
        self,
        gains: PositionGains | None = None,
        period_s: float = 1 / 300,
        arm: ArmModel | None = None,
    ) -> None:
        super().__init__(gains, period_s, arm)
        self._law = PositionLaw(self.gains)

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        f, tau = self._law(obs, ref)
        return Command(f, tau)
