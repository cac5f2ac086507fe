"""Second-order low-pass explicit force control, the position-based form of §3.3.1
(thesis eq. 6.4)."""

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
class LowPassGains:
    """K_fp [1/s²] and the filter pole a [rad/s] of K_fp/(s(s+a)); K_v [N·s/m]."""

    k_fp: float = 1200.0
    filter_a_rad_s: float = 45.0
    kv_Ns_per_m: float = 10.0
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        check_range("k_fp", self.k_fp, 0.0, 1e6)
        check_positive("filter_a_rad_s", self.filter_a_rad_s, 1e4)
        check_range("kv_Ns_per_m", self.kv_Ns_per_m, 0.0, 1000.0)


class LowPassForceController(HybridController):
    """F = K_fp / (s (s + a)) (F_c − F_m) − K_v s X [N] (eq. 6.4), discretized with ZOH.

    Its poles are the integrator's and a filter pole at −a; they meet at −a/2 for
    K_fp = a²/4 per unit plant gain.
    """

    law = "low_pass"
    description = "second-order low-pass explicit force control K/(s(s+a)) (eq. 6.4)"
    Gains = LowPassGains
    gains: LowPassGains

    def setup(self) -> None:
        g = self.gains
        self._filter = DiscreteFilter([g.k_fp], [1.0, g.filter_a_rad_s, 0.0], self.period_s)

    def reset(self) -> None:
        self._filter.reset()

    def force_command(self, obs: Observation, ref: ReferenceSample, f_c: np.ndarray) -> np.ndarray:
        u = self._filter.step(f_c - obs.f_world_N)
        return u - self.gains.kv_Ns_per_m * obs.xd_tool_world_m_s
