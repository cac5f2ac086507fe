"""Proportional-integral explicit force control (thesis eq. 3.3)."""

from __future__ import annotations

from dataclasses import field

from ddarm.control.gains import check_positive, check_range, gains
from ddarm.control.hybrid import ExplicitForceController, ExplicitForceLaw
from ddarm.control.position import PositionGains


@gains
class ProportionalIntegralGains:
    """K_ff, K_fp, K_fi [1/s], K_v [N·s/m], optional anti-windup bound [N]."""

    k_ff: float = 0.0
    k_fp: float = 0.5
    k_fi: float = 10.0
    kv_Ns_per_m: float = 10.0
    anti_windup_N: float | None = None
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        check_range("k_ff", self.k_ff, 0.0, 5.0)
        check_range("k_fp", self.k_fp, -1.0, 20.0)
        check_range("k_fi", self.k_fi, 0.0, 1000.0)
        check_range("kv_Ns_per_m", self.kv_Ns_per_m, 0.0, 1000.0)
        if self.anti_windup_N is not None:
            check_positive("anti_windup_N", self.anti_windup_N)


class ProportionalIntegralForceController(ExplicitForceController):
    """f = K_ff f_c + K_fp (f_c − f_m) + K_fi ∫(f_c − f_m) dt − K_v ẋ [N] (eq. 3.3; the thesis'
    form has K_ff = 0)."""

    law = "proportional_integral"
    description = "proportional-integral explicit force control (eq. 3.3)"
    Gains = ProportionalIntegralGains
    gains: ProportionalIntegralGains

    def setup(self) -> None:
        g = self.gains
        self.core = ExplicitForceLaw(
            g.k_ff, g.k_fp, g.k_fi, g.kv_Ns_per_m, self.period_s, g.anti_windup_N
        )
