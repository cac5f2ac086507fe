"""Proportional explicit force control with feedforward (thesis eqs. 3.1, 6.1); with a negative
gain it is the impact controller of chapter 5."""

from __future__ import annotations

from dataclasses import field

from ddarm.control.gains import check_range, gains
from ddarm.control.hybrid import ExplicitForceController, ExplicitForceLaw
from ddarm.control.position import PositionGains


@gains
class ProportionalGains:
    """K_ff (feedforward), K_fp (proportional), K_v [N·s/m] (active damping)."""

    k_ff: float = 1.0
    k_fp: float = 0.0
    kv_Ns_per_m: float = 10.0
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        check_range("k_ff", self.k_ff, 0.0, 5.0)
        check_range("k_fp", self.k_fp, -1.0, 20.0)
        check_range("kv_Ns_per_m", self.kv_Ns_per_m, 0.0, 1000.0)


class ProportionalForceController(ExplicitForceController):
    """f = K_ff f_c + K_fp (f_c − f_m) − K_v ẋ [N] on the force axes (eqs. 3.1, 6.1).

    Type 0: a finite steady error on a step, a growing error on a ramp. K_fp in (−1, 0)
    trades response for stability; K_fp ≈ −0.75 is impact control (chapter 5).
    """

    law = "proportional"
    description = "proportional explicit force control with feedforward (eq. 6.1)"
    Gains = ProportionalGains
    gains: ProportionalGains

    def setup(self) -> None:
        g = self.gains
        self.core = ExplicitForceLaw(g.k_ff, g.k_fp, 0.0, g.kv_Ns_per_m, self.period_s)
