"""Impact control analysis (chapter 5): where negative proportional gain best damps the
environment's oscillation."""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from ddarm.analysis.fourth_order import FourthOrderParams


def second_order_double_root(p: FourthOrderParams) -> tuple[float, float]:
    """The gain K'_f (and K_fp = K'_f − 1) at which eq. 5.2's roots are a real double root,
    from eq. 5.4 solved exactly (not its approximation 5.8):

    (c_e² − 4 m_e k_e) K'² + (2 c_e K_v − 4 m_r k_e) K' + K_v² = 0,

    with m_r = m_A, m_e = m_B, k_e = k3, c_e = c3, K_v = c1; the small positive root."""
    a = p.c3**2 - 4 * p.mB * p.k3
    b = 2 * p.c3 * p.c1 - 4 * p.mA * p.k3
    c = p.c1**2
    roots = np.roots([a, b, c]).real
    k_prime = float(min(r for r in roots if r > 0))
    return k_prime, k_prime - 1.0


def environment_pole_at(p: FourthOrderParams, k_fp: float) -> complex:
    """The environment pole (upper half plane) of P control with feedforward at ``k_fp``:
    the root of den + K_fp·num nearest the open-loop environment pole."""
    poles = np.roots(np.polyadd(p.denominator(), k_fp * p.numerator()))
    ref = p.environment_pole()
    upper = poles[poles.imag >= 0]
    return complex(upper[np.argmin(np.abs(upper - ref))])


def fourth_order_closest_approach(p: FourthOrderParams) -> tuple[float, float]:
    """The K_fp in (−1, 0) where the environment poles come closest to the real axis, and
    their imaginary part there [rad/s] (Fig. 5.7)."""
    res = minimize_scalar(
        lambda k: abs(environment_pole_at(p, k).imag),
        bounds=(-0.999, 0.0),
        method="bounded",
        options={"xatol": 1e-6},
    )
    return float(res.x), float(abs(environment_pole_at(p, float(res.x)).imag))
