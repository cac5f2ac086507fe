"""Second-order impedance control with acceleration feedback instead of force feedback
(§8.3; the alternative §4.4 sets aside).

The target is the impedance of eq. 4.30 along the force axes, M ẍ + C (ẋ − ẋ_c) + K (x −
x_c) = −f_m. The arm obeys Λ ẍ = f − f_m. The thesis realizes the target by measuring f_m and
solving for ẍ (eq. 4.40: f = Λ M⁻¹ [C Δẋ + K Δx − f_m] + f_m). Eliminating f_m with the
arm's own equation instead gives

    f = C (ẋ_c − ẋ) + K (x_c − x) + (Λ − M) ẍ,

which needs the arm's acceleration and not the force: "the value of active inertia is the
acceleration feedback gain" (§4.4). At M = Λ both laws are the same spring and damper.
"""

from __future__ import annotations

from dataclasses import field
from typing import Any, Literal

import numpy as np

from ddarm.control.controller import ReferenceSample
from ddarm.control.gains import check_positive, check_range, gains
from ddarm.control.hybrid import HybridController
from ddarm.control.position import PositionGains
from ddarm.dynamics import ArmModel
from ddarm.errors import InputError
from ddarm.sensing import Observation


@gains
class AccelerationImpedanceGains:
    """Target mass M [kg], stiffness K [N/m], damping C [N·s/m], and where ẍ comes from:
    ``"accelerometer"`` (``sensors.accelerometer = true``) or ``"differenced"`` (the averaged
    velocity differenced over one period, what the thesis had)."""

    target_mass_kg: float = 1.685  # Λ_zz at the chapter-6 start: mass ratio 1
    stiffness_N_per_m: float = 150.0
    damping_Ns_per_m: float = 10.0
    acceleration: Literal["accelerometer", "differenced"] = "accelerometer"
    position: PositionGains = field(default_factory=PositionGains)

    def __post_init__(self) -> None:
        check_positive("target_mass_kg", self.target_mass_kg, 1e3)
        check_positive("stiffness_N_per_m", self.stiffness_N_per_m, 1e7)
        check_range("damping_Ns_per_m", self.damping_Ns_per_m, 0.0, 1e4)


class AccelerationImpedanceController(HybridController):
    """f = C (ẋ_c − ẋ) + K (x_c − x) + (Λ(q) − M) S ẍ [N] on the force axes, x_c = x_ref +
    f_c / K (as :class:`~ddarm.control.impedance.ImpedanceController`), Λ the tool inertia
    the loop's force mapping drives and S the force axes' selection. The mass ratio Λ M⁻¹ = r
    of the force-feedback law is ``target_mass_kg = Λ_zz / r``, Λ_zz = 1.685 kg at the
    chapter-6 start (``ArmModel.arm_inertia``)."""

    selects_any_direction = False  # its force law reads the world axes (force_axes)

    law = "impedance_acceleration"
    description = "impedance control with acceleration feedback instead of force feedback (§8.3)"
    Gains = AccelerationImpedanceGains
    gains: AccelerationImpedanceGains
    needs_arm = True
    telemetry = ("acceleration_world_z_m_s2",)

    def setup(self) -> None:
        assert self.arm is not None  # needs_arm: the base class built one if none was given
        self._arm: ArmModel = self.arm
        self._prev_xd: np.ndarray | None = None
        self._xdd = np.zeros(3)

    @classmethod
    def check_scenario(cls, gains: Any, scenario: Any) -> list[tuple[str, str]]:
        if gains.acceleration == "accelerometer" and not scenario.sensors.accelerometer:
            return [("sensors.accelerometer", "impedance_acceleration reads an accelerometer: "
                     'set it true, or controller.gains.acceleration = "differenced"')]  # fmt: skip
        return []

    def reset(self) -> None:
        self._prev_xd = None
        self._xdd = np.zeros(3)

    def acceleration(self, obs: Observation) -> np.ndarray:
        """This tick's ẍ (3,) [m/s²] from the configured source."""
        if self.gains.acceleration == "accelerometer":
            if obs.xdd_tool_world_m_s2 is None:
                raise InputError(
                    "impedance_acceleration reads an accelerometer: set sensors.accelerometer = "
                    'true, or controller.gains.acceleration = "differenced"'
                )
            return np.asarray(obs.xdd_tool_world_m_s2)
        xd = obs.xd_tool_world_m_s
        a = np.zeros(3) if self._prev_xd is None else (xd - self._prev_xd) / self.period_s
        self._prev_xd = xd.copy()
        return a

    def force_command(self, obs: Observation, ref: ReferenceSample, f_c: np.ndarray) -> np.ndarray:
        g = self.gains
        K, C = g.stiffness_N_per_m, g.damping_Ns_per_m
        x_c = ref.x_world_m + f_c / K
        spring = C * (ref.xd_world_m_s - obs.xd_tool_world_m_s) + K * (x_c - obs.x_tool_world_m)
        a = ref.force_axes * self.acceleration(obs)
        self._xdd = a
        return spring + self._arm.arm_inertia(obs.q).dot(a) - g.target_mass_kg * a

    def telemetry_values(self) -> tuple[float]:
        return (float(self._xdd[2]),)
