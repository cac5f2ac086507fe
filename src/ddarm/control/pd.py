"""Proportional-derivative explicit force control on the raw force signal, the derivative by
simple differencing (thesis eq. 3.4; §6.2.3's proposal for a soft sensor)."""

from __future__ import annotations

from dataclasses import field

import numpy as np

from ddarm.control.controller import ReferenceSample
from ddarm.control.gains import check_range, gains
from ddarm.control.hybrid import HybridController
from ddarm.control.position import PositionGains
from ddarm.sensing import Observation


@gains
class PDGains:
    """K_fp, K_fd [s], K_v [N·s/m]: the defaults are the soft sensor's (k2 = 2e4 N/m), where
    the sampled-data model puts them at about half of P's and PD's limits."""

    k_fp: float = 2.0
    k_fd: float = 0.005
    kv_Ns_per_m: float = 10.0
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        # wider than P's: a derivative lets K_fp go far higher (the stock sensor's limit is
        # about 45 at K_fd = 0.2 s)
        check_range("k_fp", self.k_fp, -1.0, 100.0)
        check_range("k_fd", self.k_fd, 0.0, 1.0)
        check_range("kv_Ns_per_m", self.kv_Ns_per_m, 0.0, 1000.0)


class PDForceController(HybridController):
    """f = f_c + K_fp e + K_fd (e_k − e_{k−1}) / T − K_v ẋ with e = f_c − f_m [N] (eq. 3.4).

    The derivative is the difference of this tick's error and the last one's, over the
    period: no filter. The thesis found that unusable on the stock sensor, whose force signal
    is too noisy and too fast (§6.2.3), and proposed it for a soft sensor, whose compliance
    filters without delay. The first tick after a reset has no derivative.
    """

    law = "pd"
    description = "PD explicit force control, the derivative by differencing (eq. 3.4)"
    Gains = PDGains
    gains: PDGains

    def setup(self) -> None:
        self._prev_error: np.ndarray | None = None

    def reset(self) -> None:
        self._prev_error = None

    @property
    def previous_error_N(self) -> np.ndarray | None:
        """Last tick's error f_c − f_m (3,), writable, None after a reset: the law's state
        (the sampled-data model probes the law through it)."""
        return self._prev_error

    @previous_error_N.setter
    def previous_error_N(self, value: np.ndarray | None) -> None:
        self._prev_error = value

    def force_command(self, obs: Observation, ref: ReferenceSample, f_c: np.ndarray) -> np.ndarray:
        g = self.gains
        e = f_c - obs.f_world_N
        de = np.zeros(3) if self._prev_error is None else (e - self._prev_error) / self.period_s
        self._prev_error = e
        return f_c + g.k_fp * e + g.k_fd * de - g.kv_Ns_per_m * obs.xd_tool_world_m_s
