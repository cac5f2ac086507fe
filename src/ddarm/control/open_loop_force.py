"""Open-loop force command (feedforward only) on the force axes, position control elsewhere."""

from __future__ import annotations

from dataclasses import field

import numpy as np

from ddarm.control.gains import gains
from ddarm.control.hybrid import ExplicitForceController, ExplicitForceLaw
from ddarm.control.position import PositionGains


@gains
class OpenLoopForceGains:
    """Feedforward gain, active damping along the force axis, and the other axes' PD gains."""

    k_ff: float = 1.0
    kv_Ns_per_m: float = 10.0
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        if not np.isfinite(self.k_ff) or not 0.0 <= self.k_ff <= 5.0:
            raise ValueError(f"k_ff must be in [0, 5], got {self.k_ff}")
        if not np.isfinite(self.kv_Ns_per_m) or not 0.0 <= self.kv_Ns_per_m <= 1000.0:
            raise ValueError(f"kv_Ns_per_m must be in [0, 1000], got {self.kv_Ns_per_m}")


class OpenLoopForceController(ExplicitForceController):
    """Open-loop force with active damping (thesis §2.7.4): the explicit force law with
    K_fp = K_fi = 0 on the scenario's force axes,

    f = K_ff f_c − K_v ẋ on the selected axes, the position PD f_pos on the others [N],

    where f_c = f_c n [N] is the commanded force along the reference direction n and K_v
    [N·s/m] the active damping that is the fourth-order model's c1 (eq. 2.32). No force
    feedback: this is the tap test's and the open-loop deficit's law.
    """

    law = "open_loop_force"
    description = "feedforward force on the force axes with active damping K_v; PD elsewhere"
    Gains = OpenLoopForceGains
    gains: OpenLoopForceGains

    def setup(self) -> None:
        g = self.gains
        self.core = ExplicitForceLaw(g.k_ff, 0.0, 0.0, g.kv_Ns_per_m, self.period_s)
