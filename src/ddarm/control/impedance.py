"""Second-order impedance control without dynamics compensation, the steady-state form
(thesis eqs. 4.40, 6.5)."""

from __future__ import annotations

from dataclasses import field

import numpy as np

from ddarm.control.controller import ReferenceSample
from ddarm.control.gains import check_positive, check_range, gains
from ddarm.control.hybrid import HybridController
from ddarm.control.position import PositionGains
from ddarm.sensing import Observation


@gains
class ImpedanceGains:
    """Mass ratio Λ M⁻¹, stiffness K [N/m], damping C [N·s/m] (thesis: K = 150, C = 10)."""

    mass_ratio: float = 1.0
    stiffness_N_per_m: float = 150.0
    damping_Ns_per_m: float = 10.0
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        check_range("mass_ratio", self.mass_ratio, 0.0, 20.0)
        check_positive("stiffness_N_per_m", self.stiffness_N_per_m, 1e7)
        check_range("damping_Ns_per_m", self.damping_Ns_per_m, 0.0, 1e4)


class ImpedanceController(HybridController):
    """f = Λ M⁻¹ [C (ẋ_c − ẋ) + K (x_c − x) − f_m] + f_m [N] on the force axes (eqs. 4.40, 6.5).

    The position reference is offset so that K Δx = f_c at the reference point,
    x_c = x_ref + f_c / K, as in the thesis' experiments. With x at x_ref this is
    f = f_c + (Λ M⁻¹ − 1)(f_c − f_m) − Λ M⁻¹ C ẋ: proportional control with
    K_fp = Λ M⁻¹ − 1 (eq. 6.6).
    """

    law = "impedance"
    description = "second-order impedance control without dynamics compensation (eq. 6.5)"
    Gains = ImpedanceGains
    gains: ImpedanceGains

    def force_command(self, obs: Observation, ref: ReferenceSample, f_c: np.ndarray) -> np.ndarray:
        g = self.gains
        e = impedance_error(g.stiffness_N_per_m, g.damping_Ns_per_m, obs, ref, f_c)
        return g.mass_ratio * e + obs.f_world_N


def impedance_error(
    K: float, C: float, obs: Observation, ref: ReferenceSample, f_c: np.ndarray
) -> np.ndarray:
    """C (ẋ_c − ẋ) + K (x_c − x) − f_m (3,) [N], with x_c = x_ref + f_c / K."""
    x_c = ref.x_world_m + f_c / K
    e = C * (ref.xd_world_m_s - obs.xd_tool_world_m_s) + K * (x_c - obs.x_tool_world_m)
    return e - obs.f_world_N
