"""Proportional-derivative explicit force control with the feedback filter L = a/(s + a)
(thesis eqs. 3.5, 6.3)."""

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
class PDFilteredGains:
    """K_fp, K_fd [s], filter pole a [rad/s], K_v [N·s/m] (Fig. 6.3: 0.5, 0.01, 10)."""

    k_fp: float = 0.5
    k_fd: float = 0.01
    filter_a_rad_s: float = 10.0
    kv_Ns_per_m: float = 10.0
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        check_range("k_fp", self.k_fp, -1.0, 20.0)
        check_range("k_fd", self.k_fd, 0.0, 1.0)
        check_positive("filter_a_rad_s", self.filter_a_rad_s, 1e4)
        check_range("kv_Ns_per_m", self.kv_Ns_per_m, 0.0, 1000.0)


class PDFilteredForceController(HybridController):
    """F = F_c + (K_fp + K_fd s)[F_c − (a/(s+a)) F_m] − K_v s X [N] (eqs. 3.5, 6.3).

    The reference is not filtered; the measured force is, by a/(s+a) discretized with ZOH.
    The derivative of the filtered force is exact: d/dt (L f_m) = a (f_m − L f_m); the
    reference's derivative is its difference over one period.
    """

    law = "pd_filtered"
    description = "PD explicit force control with a first-order feedback filter (eq. 6.3)"
    Gains = PDFilteredGains
    gains: PDFilteredGains

    def setup(self) -> None:
        a = self.gains.filter_a_rad_s
        self._filter = DiscreteFilter([a], [1.0, a], self.period_s)
        self._prev_fc: np.ndarray | None = None

    @property
    def feedback_filter(self) -> DiscreteFilter:
        """The feedback filter L = a/(s + a) on the measured force; its ``state`` is the law's
        (the sampled-data model probes the law through it)."""
        return self._filter

    def reset(self) -> None:
        self._filter.reset()
        self._prev_fc = None

    def force_command(self, obs: Observation, ref: ReferenceSample, f_c: np.ndarray) -> np.ndarray:
        g = self.gains
        f_m = obs.f_world_N
        y = self._filter.step(f_m)  # L f_m
        dfc = np.zeros(3) if self._prev_fc is None else (f_c - self._prev_fc) / self.period_s
        self._prev_fc = f_c
        de = dfc - g.filter_a_rad_s * (f_m - y)  # d/dt (f_c − L f_m)
        return f_c + g.k_fp * (f_c - y) + g.k_fd * de - g.kv_Ns_per_m * obs.xd_tool_world_m_s
