"""Integral explicit force control (thesis eqs. 3.2, 6.2)."""

from __future__ import annotations

from dataclasses import field

from ddarm.control.gains import check_positive, check_range, gains
from ddarm.control.hybrid import ExplicitForceController, ExplicitForceLaw
from ddarm.control.position import PositionGains


@gains
class IntegralGains:
    """K_fi [1/s], K_v [N·s/m]; ``anti_windup_N`` bounds K_fi ∫e (None: no bound)."""

    k_fi: float = 15.0
    kv_Ns_per_m: float = 10.0
    anti_windup_N: float | None = None
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        check_range("k_fi", self.k_fi, 0.0, 1000.0)
        check_range("kv_Ns_per_m", self.kv_Ns_per_m, 0.0, 1000.0)
        if self.anti_windup_N is not None:
            check_positive("anti_windup_N", self.anti_windup_N)


class IntegralForceController(ExplicitForceController):
    """f = K_fi ∫(f_c − f_m) dt − K_v ẋ [N] on the force axes (eqs. 3.2, 6.2).

    Type 1: no steady error on a step, a constant error on a ramp. The integral is the ZOH
    discretization of 1/s at the loop rate.
    """

    law = "integral"
    description = "integral explicit force control (eq. 6.2)"
    Gains = IntegralGains
    gains: IntegralGains

    def setup(self) -> None:
        g = self.gains
        self.core = ExplicitForceLaw(
            0.0, 0.0, g.k_fi, g.kv_Ns_per_m, self.period_s, g.anti_windup_N
        )
