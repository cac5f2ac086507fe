"""Cartesian position control with gravity compensation; the wrist held in joint space."""

from __future__ import annotations

import numba
import numpy as np

from ddarm.control.controller import Command, Controller, Mode, ReferenceSample, vector3
from ddarm.control.gains import gains
from ddarm.sensing import Observation


@gains
class PositionGains:
    """Gains of the Cartesian PD law and of the wrist's joint PD law."""

    kp_N_per_m: tuple[float, float, float] = (2000.0, 2000.0, 2000.0)
    kd_Ns_per_m: tuple[float, float, float] = (80.0, 80.0, 80.0)
    wrist_kp_Nm_per_rad: tuple[float, float, float] = (50.0, 50.0, 50.0)
    wrist_kd_Nms_per_rad: tuple[float, float, float] = (1.5, 1.5, 1.5)

    def __post_init__(self) -> None:
        vector3(self.kp_N_per_m, "kp_N_per_m")
        vector3(self.kd_Ns_per_m, "kd_Ns_per_m")
        vector3(self.wrist_kp_Nm_per_rad, "wrist_kp_Nm_per_rad")
        vector3(self.wrist_kd_Nms_per_rad, "wrist_kd_Nms_per_rad")


@numba.njit(cache=True, inline="always")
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
    """The PD law's Cartesian force (3,) and wrist torques (one per joint), shared by hybrid
    laws.

    The gains are held as one block so the 300 Hz tick does no conversions and passes one
    array to :func:`pd_law`: rows K_p [N/m] and K_d [N·s/m] (x, y, z in the first three
    columns), K_w [N·m/rad] and D_w [N·m·s/rad] on the wrist, the last joints, as many as the
    reference's ``wrist_rad`` holds (the DD Arm II's 4-6; none on an arm whose every joint
    the Cartesian force drives, whose orientation and posture the loop holds,
    :mod:`ddarm.control.posture`). :attr:`gains` is the DD Arm II's block (4, 6).
    """

    def __init__(self, g: PositionGains) -> None:
        self._position_gains = g
        self.gains = self._block(6, 3)
        self._wrist_src: np.ndarray | None = None  # the reference the operands were made for
        self._n = 0
        self._block_n = self.gains
        self._kw_qw = np.zeros(6)  # K_w q_w,d, zero on the joints the force drives

    def _block(self, n: int, wrist: int) -> np.ndarray:
        g = self._position_gains
        block = np.zeros((4, n))
        block[0, :3] = g.kp_N_per_m
        block[1, :3] = g.kd_Ns_per_m
        if wrist:
            if wrist != 3 or n < 6:
                raise ValueError(
                    f"the wrist gains hold three joints; the reference holds {wrist} of {n}"
                )
            block[2, n - 3 :] = g.wrist_kp_Nm_per_rad
            block[3, n - 3 :] = g.wrist_kd_Nms_per_rad
        return block

    def operands(self, ref: ReferenceSample, n_joints: int = 6) -> tuple[np.ndarray, np.ndarray]:
        """The gains as :func:`pd_law` takes them for an arm of ``n_joints``: the block and
        K_w q_w,d."""
        if ref.wrist_rad is not self._wrist_src or n_joints != self._n:  # rarely changes
            self._wrist_src, self._n = ref.wrist_rad, n_joints
            wrist = len(ref.wrist_rad)
            self._block_n = self._block(n_joints, wrist)
            self._kw_qw = np.zeros(n_joints)
            if wrist:
                self._kw_qw[n_joints - wrist :] = self._block_n[2, n_joints - wrist :] * (
                    ref.wrist_rad
                )
        return self._block_n, self._kw_qw

    def __call__(self, obs: Observation, ref: ReferenceSample) -> tuple[np.ndarray, np.ndarray]:
        n = len(obs.q)
        f, tau = np.empty(3), np.empty(n)
        gains, kw_qw = self.operands(ref, n)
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

    def position_axes(self, mode: Mode, force_axes: np.ndarray) -> np.ndarray:
        # an axis without stiffness (K_p = 0) is under velocity control: it has no position
        return np.asarray(self.gains.kp_N_per_m) > 0

    def setup(self) -> None:
        self._law = PositionLaw(self.gains)

    def kernel_operands(self, ref: ReferenceSample, n_joints: int) -> tuple[np.ndarray, np.ndarray]:
        """What :func:`pd_law` takes of the law, for a tick compiled whole
        (:mod:`ddarm.run.compiled_tick`): the gain block and K_w q_w,d at ``ref``'s wrist."""
        return self._law.operands(ref, n_joints)

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        f, tau = self._law(obs, ref)
        return Command(f, tau)
