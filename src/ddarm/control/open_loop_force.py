"""Open-loop force command (feedforward only) along one axis, position control elsewhere."""

from __future__ import annotations

from dataclasses import dataclass, field

import numba
import numpy as np
from pydantic import ConfigDict

from ddarm.control.controller import Command, Controller, Mode
from ddarm.control.position import PositionGains, PositionLaw, pd_law
from ddarm.dynamics import ArmModel
from ddarm.reference import ReferenceSample
from ddarm.sensing import Observation


@dataclass(frozen=True)
class OpenLoopForceGains:
    """Feedforward gain, active damping along the force axis, and the other axes' PD gains."""

    __pydantic_config__ = ConfigDict(extra="forbid")

    k_ff: float = 1.0
    kv_Ns_per_m: float = 10.0
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        if not np.isfinite(self.k_ff) or not 0.0 <= self.k_ff <= 5.0:
            raise ValueError(f"k_ff must be in [0, 5], got {self.k_ff}")
        if not np.isfinite(self.kv_Ns_per_m) or not 0.0 <= self.kv_Ns_per_m <= 1000.0:
            raise ValueError(f"kv_Ns_per_m must be in [0, 1000], got {self.kv_Ns_per_m}")


@numba.njit(cache=True)
def open_loop_law(
    gains: np.ndarray,
    kw_qw_ref: np.ndarray,
    x_ref: np.ndarray,
    x: np.ndarray,
    xd_ref: np.ndarray,
    xd: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    free: np.ndarray,
    n: np.ndarray,
    f_ff_N: float,
    kv_Ns_per_m: float,
    f_out: np.ndarray,
    tau_out: np.ndarray,
) -> None:
    """f = (I − n nᵀ) f_pos + (f_ff − K_v n·ẋ) n (3,) with f_pos the PD force, and the wrist
    torques τ (6,), compiled: :func:`~ddarm.control.position.pd_law` then the projection
    (``free`` is I − n nᵀ)."""
    f_pos = np.empty(3)
    pd_law(gains, kw_qw_ref, x_ref, x, xd_ref, xd, q, qd, f_pos, tau_out)
    along = f_ff_N - kv_Ns_per_m * (n[0] * xd[0] + n[1] * xd[1] + n[2] * xd[2])
    for i in range(3):
        f = free[i, 0] * f_pos[0] + free[i, 1] * f_pos[1] + free[i, 2] * f_pos[2]
        f_out[i] = f + along * n[i]


class OpenLoopForceController(Controller):
    """Open-loop force with active damping along the force direction n (thesis §2.7.4):

    f = n (K_ff f_c − K_v n·ẋ) + (I − n nᵀ) f_pos [N],

    where f_c [N] is the commanded force magnitude, K_v [N·s/m] the active damping that is the
    fourth-order model's c1 (eq. 2.32), and f_pos the position PD force on the other axes.
    No force feedback: this is the tap test's and the open-loop deficit's law.
    """

    law = "open_loop_force"
    description = "feedforward force along one axis with active damping K_v; PD elsewhere"
    mode = Mode.FORCE
    Gains = OpenLoopForceGains
    gains: OpenLoopForceGains

    def __init__(
        self,
        gains: OpenLoopForceGains | None = None,
        period_s: float = 1 / 300,
        arm: ArmModel | None = None,
    ) -> None:
        super().__init__(gains, period_s, arm)
        self._position = PositionLaw(self.gains.position)
        self._k_ff = float(self.gains.k_ff)
        self._kv = float(self.gains.kv_Ns_per_m)
        self._n: np.ndarray | None = None
        self._free = np.eye(3)  # I − n nᵀ: the position-controlled subspace

    def _direction(self, n: np.ndarray) -> None:
        if n is not self._n:
            self._n = n
            self._free = np.eye(3) - np.outer(n, n)

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        n = ref.force_direction_world
        self._direction(n)
        f, tau = np.empty(3), np.empty(6)
        gains, kw_qw = self._position.operands(ref)
        open_loop_law(
            gains, kw_qw, ref.x_world_m, obs.x_tool_world_m, ref.xd_world_m_s,
            obs.xd_tool_world_m_s, obs.q, obs.qd, self._free, n, self._k_ff * ref.force_N,
            self._kv, f, tau,
        )  # fmt: skip
        return Command(f, tau)
