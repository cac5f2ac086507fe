"""Accommodation control (thesis §4.7.1, eqs. 4.60-4.69): a velocity reference that gives way
to the measured force, followed by a PI loop on the velocity error."""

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
class AccommodationGains:
    """Accommodation gain K_fa [m/(N·s)], the loop's K_x [N/m] and K_v [N·s/m].

    The defaults make its inner force law the thesis' integral gain with a small proportional
    one: K_fp = K_v K_fa = 0.2, K_fi = K_x K_fa = 15 1/s (eq. 4.66), and its impedance
    C = 1/K_fa = 50 N·s/m, M = Λ / 0.2, K = 0 (eqs. 4.67-4.69)."""

    k_fa_m_per_Ns: float = 0.02
    kx_N_per_m: float = 750.0
    kv_Ns_per_m: float = 10.0
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        check_positive("k_fa_m_per_Ns", self.k_fa_m_per_Ns, 10.0)
        check_range("kx_N_per_m", self.kx_N_per_m, 0.0, 1e6)
        check_range("kv_Ns_per_m", self.kv_Ns_per_m, 0.0, 1000.0)


class AccommodationController(HybridController):
    """Accommodation control on the force axes (eqs. 4.60-4.61, in the Cartesian form of
    eq. 4.66):

        v_r = ẋ_c + K_fa (f_c − f_m),   e_v = v_r − ẋ,   f = K_x ∫ e_v dt + K_v e_v  [N].

    The reference velocity gives way to the force the arm meets (eq. 4.61, with the commanded
    force f_c as the force it is to meet: f_c = 0 is the thesis' pure accommodation). Written
    in force terms it is impedance control without dynamics compensation around a PI explicit
    force law: f = (K_x K_fa/s + K_v K_fa)(K_fa⁻¹ s Δx + f_c − f_m), so K_fp = K_v K_fa and
    K_fi = K_x K_fa, and as an impedance M = (K_v K_fa)⁻¹ Λ, C = K_fa⁻¹ and K = 0: the arm
    gets no stiffness (eqs. 4.67-4.69). The gains are Cartesian and diagonal, the form the
    thesis recommends for decoupled Cartesian behaviour (its K_θ, K_ω were joint-space). The
    integral is the ZOH discretization of 1/s at the loop rate.
    """

    law = "accommodation"
    description = "accommodation control: PI on a force-yielding velocity (eqs. 4.60-4.69)"
    Gains = AccommodationGains
    gains: AccommodationGains

    def setup(self) -> None:
        self._integral = DiscreteFilter([1.0], [1.0, 0.0], self.period_s)

    def reset(self) -> None:
        self._integral.reset()

    def force_command(self, obs: Observation, ref: ReferenceSample, f_c: np.ndarray) -> np.ndarray:
        g = self.gains
        e_v = ref.xd_world_m_s + g.k_fa_m_per_Ns * (f_c - obs.f_world_N) - obs.xd_tool_world_m_s
        return g.kx_N_per_m * self._integral.step(e_v) + g.kv_Ns_per_m * e_v
