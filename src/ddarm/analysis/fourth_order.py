"""The thesis' plant models: the fourth-order arm / sensor / environment model (eq. 2.32),
the arm / sensor / environment model (eq. 2.31) and the second-order model (eq. 2.18)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import control as ct


@dataclass(frozen=True)
class FourthOrderParams:
    """Masses [kg], stiffnesses [N/m] and dampings [N·s/m] of Fig. 2.15 (k1 = 0)."""

    mA: float
    mB: float
    k2: float
    k3: float
    c1: float
    c2: float
    c3: float

    def denominator(self) -> np.ndarray:
        """Characteristic polynomial of eq. 2.32, highest power first:
        (m_B s² + (c2+c3) s + k2+k3)(m_A s² + c1 s) + (m_B s² + c3 s + k3)(c2 s + k2)."""
        a = np.polymul([self.mB, self.c2 + self.c3, self.k2 + self.k3], [self.mA, self.c1, 0.0])
        b = np.polymul([self.mB, self.c3, self.k3], [self.c2, self.k2])
        return np.polyadd(a, b)

    def numerator(self) -> np.ndarray:
        """Numerator of eq. 2.32: k2 (m_B s² + c3 s + k3)."""
        return self.k2 * np.array([self.mB, self.c3, self.k3])

    def tf_fourth_order(self) -> ct.TransferFunction:
        """F_m / F of eq. 2.32 (measured force over actuator force)."""
        import control as ct  # lazy: python-control (and scipy, matplotlib) for the TF alone

        return ct.tf(self.numerator(), self.denominator())

    def tf_arm_sensor_environment(self) -> ct.TransferFunction:
        """F_m / F of eq. 2.31, reading m_r = m_A, c_r = c1, k_s = k2, c_s = c2, m_e = m_B,
        c_e = c3, k_e = k3 (the same characteristic equation; the sensor measures k_s Δx)."""
        return self.tf_fourth_order()

    def tf_second_order(self) -> ct.TransferFunction:
        """F_m / F of eq. 2.18, the model without sensor dynamics:
        (m_e s² + c_e s + k_e) / ((m_r + m_e) s² + (K_v + c_e) s + k_e)."""
        import control as ct  # lazy: python-control (and scipy, matplotlib) for the TF alone

        return ct.tf([self.mB, self.c3, self.k3], [self.mA + self.mB, self.c1 + self.c3, self.k3])

    def poles(self) -> np.ndarray:
        """The four poles [1/s], sorted by magnitude."""
        p = np.roots(self.denominator())
        return p[np.argsort(np.abs(p))]

    def environment_pole(self) -> complex:
        """The lightly damped complex pole (upper half plane): the environment pair."""
        p = self.poles()
        return complex(p[np.iscomplex(p) & (p.imag > 0)][0])

    def slow_sensor_pole(self) -> float:
        """The slower of the two real (sensor) poles."""
        p = self.poles()
        real = np.sort(p[~np.iscomplex(p)].real)[::-1]
        return float(real[0])


#: The modified parameter set of §2.7.5, used for all later analysis in the thesis.
MODIFIED_2_7_5 = FourthOrderParams(
    mA=1.46, mB=0.14, k2=5e5, k3=13000.0, c1=10.0, c2=3651.0, c3=26.3
)
#: The first estimate of §2.7.4.
FIRST_ESTIMATE_2_7_4 = FourthOrderParams(
    mA=1.1, mB=0.1, k2=5e5, k3=1e4, c1=10.0, c2=4235.0, c3=17.0
)
