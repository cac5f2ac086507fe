"""Second-order impedance control with dynamics compensation (thesis eqs. 4.32, 6.7)."""

from __future__ import annotations

from dataclasses import field

import numpy as np

from ddarm.control.controller import Command, ReferenceSample
from ddarm.control.gains import check_positive, check_range, gains
from ddarm.control.hybrid import HybridController
from ddarm.control.impedance import impedance_error
from ddarm.control.position import PositionGains
from ddarm.dynamics import ArmModel
from ddarm.sensing import Observation


@gains
class ImpedanceDynamicsGains:
    """Target mass M [kg], stiffness K [N/m], damping C [N·s/m]."""

    target_mass_kg: float = 1.56
    stiffness_N_per_m: float = 150.0
    damping_Ns_per_m: float = 10.0
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        check_positive("target_mass_kg", self.target_mass_kg, 1e3)
        check_positive("stiffness_N_per_m", self.stiffness_N_per_m, 1e7)
        check_range("damping_Ns_per_m", self.damping_Ns_per_m, 0.0, 1e4)


class ImpedanceDynamicsController(HybridController):
    """Computed-torque impedance (eqs. 4.32, 6.7), on the force axes:

    ẍ_d = M⁻¹ [C (ẋ_c − ẋ) + K (x_c − x) − f_m],  f = Λ ẍ_d + f_m,  τ += C(q, q̇) q̇,

    with Λ the tool inertia the loop's force mapping drives (joints 1-3, wrist rigid) and the
    Coriolis torques from Pinocchio. J̇ q̇ is neglected (the tool moves slowly in contact).
    The thesis scales by M₃₃⁻¹ with λ_z ≈ 5 kg on the real arm; here λ_z = 1.56 kg, so a
    mass ratio Λ M⁻¹ = r is ``target_mass_kg = 1.56 / r``.
    """

    selects_any_direction = False  # its force law reads the world axes (force_axes)

    law = "impedance_dynamics"
    description = "impedance control with dynamics compensation (eq. 6.7)"
    Gains = ImpedanceDynamicsGains
    gains: ImpedanceDynamicsGains
    needs_arm = True

    def setup(self) -> None:
        assert self.arm is not None  # needs_arm: the base class built one if none was given
        self._arm: ArmModel = self.arm

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        cmd = super().compute(obs, ref)
        tau = cmd.tau_joint_Nm + self._arm.coriolis(obs.q, obs.qd)
        return Command(cmd.force_world_N, tau)

    def force_command(self, obs: Observation, ref: ReferenceSample, f_c: np.ndarray) -> np.ndarray:
        g = self.gains
        e = impedance_error(g.stiffness_N_per_m, g.damping_Ns_per_m, obs, ref, f_c)
        xdd = ref.force_axes * e / g.target_mass_kg  # S e, S = diag(force axes)
        return self._arm.arm_inertia(obs.q).dot(xdd) + obs.f_world_N
