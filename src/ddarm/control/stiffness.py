"""Stiffness control (thesis §4.7.2, eqs. 4.70-4.76): a Cartesian stiffness K_x, whose force
is held by an inner force loop with lead-lag and integral compensation."""

from __future__ import annotations

from dataclasses import field

import numpy as np

from ddarm.control.controller import ReferenceSample
from ddarm.control.filters import DiscreteFilter
from ddarm.control.gains import check_positive, check_range, gains
from ddarm.control.hybrid import HybridController
from ddarm.control.position import PositionGains
from ddarm.sensing import Observation


@gains
class StiffnessGains:
    """Stiffness K_x [N/m], damping K_v [N·s/m], the lead-lag K_fs (s + a)/(s + b) and the
    integral K_fi/s of the inner force loop (K_fs, a, b [rad/s], K_fi [1/s])."""

    kx_N_per_m: float = 500.0
    kv_Ns_per_m: float = 10.0
    k_fs: float = 0.3
    lead_a_rad_s: float = 20.0
    lag_b_rad_s: float = 60.0
    k_fi: float = 10.0
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        check_range("kx_N_per_m", self.kx_N_per_m, 0.0, 1e6)
        check_range("kv_Ns_per_m", self.kv_Ns_per_m, 0.0, 1000.0)
        check_range("k_fs", self.k_fs, 0.0, 20.0)
        check_positive("lead_a_rad_s", self.lead_a_rad_s, 1e4)
        check_positive("lag_b_rad_s", self.lag_b_rad_s, 1e4)
        check_range("k_fi", self.k_fi, 0.0, 1000.0)
        if self.lead_a_rad_s > self.lag_b_rad_s:
            raise ValueError(
                f"lead_a_rad_s ({self.lead_a_rad_s:g}) must not exceed lag_b_rad_s "
                f"({self.lag_b_rad_s:g}): (s + a)/(s + b) is a lead only for a ≤ b"
            )


class StiffnessController(HybridController):
    """Stiffness control on the force axes (eq. 4.76, Cartesian):

        f_d = f_c + K_x Δx,   Δx = x_c − x,
        f = f_d + K_v (ẋ_c − ẋ) + [K_fs (s + a)/(s + b) + K_fi/s] (f_d − f_m)  [N].

    The commanded force is the bias force of eqs. 4.71-4.74 (T_b = J^T F_b). The desired force
    is the stiffness's, K_x Δx, on top of it, and the inner loop holds it: in contact the arm
    settles where f_m = f_c + K_x Δx, so it holds a stiffness, not a force (a surface that
    gives way by δ costs K_x δ). The damping acts on the velocity directly, not through the
    force loop, and there is no proportional force gain, so the arm's inertia is not
    modified: as an impedance it is K = K_x, C = K_v and M unmodified, "at best a first order
    impedance controller" (§4.7.2). Eq. 4.70 gives the lead-lag and the integral one gain
    K_fs; here they have one each. Both filters are ZOH discretizations at the loop rate.
    """

    law = "stiffness"
    description = "stiffness control: K_x held by a lead-lag + integral force loop (eq. 4.76)"
    Gains = StiffnessGains
    gains: StiffnessGains

    def setup(self) -> None:
        g = self.gains
        self._lead_lag = DiscreteFilter(
            [g.k_fs, g.k_fs * g.lead_a_rad_s], [1.0, g.lag_b_rad_s], self.period_s
        )
        self._integral = DiscreteFilter([g.k_fi], [1.0, 0.0], self.period_s)

    def reset(self) -> None:
        self._lead_lag.reset()
        self._integral.reset()

    def force_command(self, obs: Observation, ref: ReferenceSample, f_c: np.ndarray) -> np.ndarray:
        g = self.gains
        f_d = f_c + g.kx_N_per_m * (ref.x_world_m - obs.x_tool_world_m)
        e = f_d - obs.f_world_N
        damping = g.kv_Ns_per_m * (ref.xd_world_m_s - obs.xd_tool_world_m_s)
        return f_d + damping + self._lead_lag.step(e) + self._integral.step(e)
