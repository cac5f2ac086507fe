"""§4.7's other impedance controllers as ddarm runs them: accommodation control (eqs. 4.60-4.69)
and stiffness control (eqs. 4.70-4.76). Their impedance correspondence (M, C, K and the force law
inside) is tested as the §3.3.1 table is, and each controller's tick is checked against the law
the correspondence names."""

from __future__ import annotations

from types import SimpleNamespace

import control as ct
import numpy as np
import pytest

from ddarm.analysis.correspondence import accommodation_impedance, stiffness_impedance
from ddarm.control import (
    AccommodationController,
    AccommodationGains,
    ExplicitForceLaw,
    StiffnessController,
    StiffnessGains,
)
from ddarm.control.filters import DiscreteFilter

T = 1 / 300


@pytest.mark.parametrize(
    ("k_fa", "kx", "kv", "lam", "mass", "damping", "k_fp", "k_fi"),
    [
        (0.02, 750.0, 10.0, 1.56, 1.56 / 0.2, 50.0, 0.2, 15.0),
        (0.01, 2000.0, 50.0, 1.56, 1.56 / 0.5, 100.0, 0.5, 20.0),
        (0.1, 100.0, 5.0, 3.0, 3.0 / 0.5, 10.0, 0.5, 10.0),
    ],
)
def test_accommodation_is_eqs_4_67_to_4_69(k_fa, kx, kv, lam, mass, damping, k_fp, k_fi):
    """M = (K_v K_fa)⁻¹ Λ, C = K_fa⁻¹, K = 0, around PI with K_fp = K_v K_fa, K_fi = K_x K_fa;
    the inner law's transfer function is eq. 4.66's bracket."""
    imp = accommodation_impedance(k_fa, kx, kv, lam)
    assert imp.mass_kg == pytest.approx(mass)
    assert imp.damping_Ns_per_m == pytest.approx(damping)
    assert imp.stiffness_N_per_m == 0.0
    assert imp.force_law.name == "proportional_integral"
    assert imp.force_law.gains == pytest.approx({"k_fp": k_fp, "k_fi": k_fi})
    s = ct.tf("s")
    bracket = kx * k_fa / s + kv * k_fa  # eq. 4.66
    w = 1j * np.logspace(-1, 4, 25)
    assert np.allclose(imp.force_law.tf()(w), bracket(w), rtol=1e-12)


def test_stiffness_is_k_x_with_no_inertia_term():
    """K = K_x, the damping outside the force law, the arm's own mass (None), and the inner
    law K_fs (s + a)/(s + b) + K_fi/s (eq. 4.70)."""
    imp = stiffness_impedance(500.0, 10.0, 0.3, 20.0, 60.0, 10.0)
    assert (imp.mass_kg, imp.damping_Ns_per_m, imp.stiffness_N_per_m) == (None, 10.0, 500.0)
    s = ct.tf("s")
    w = 1j * np.logspace(-1, 4, 25)
    expected = 0.3 * (s + 20.0) / (s + 60.0) + 10.0 / s
    assert np.allclose(imp.force_law.tf()(w), expected(w), rtol=1e-12)


def _obs(f_m, xd=(0.0, 0.0, 0.0), x=(0.4, 0.35, 0.3)):
    return SimpleNamespace(
        f_world_N=np.asarray(f_m, float), xd_tool_world_m_s=np.asarray(xd, float),
        x_tool_world_m=np.asarray(x, float),
    )  # fmt: skip


def _ref(x=(0.4, 0.35, 0.3)):
    return SimpleNamespace(x_world_m=np.asarray(x, float), xd_world_m_s=np.zeros(3))


def test_the_accommodation_tick_is_its_pi_law_plus_a_position_term():
    """On 200 random ticks the controller's force equals the PI explicit law the
    correspondence names (ExplicitForceLaw, K_fp = K_v K_fa, K_fi = K_x K_fa) less
    K_x ∫ẋ dt, the position term of K_x ∫(ẋ_c − ẋ): to 1e-9 N."""
    g = AccommodationGains()
    law = AccommodationController(g, T)
    imp = accommodation_impedance(g.k_fa_m_per_Ns, g.kx_N_per_m, g.kv_Ns_per_m, 1.56)
    pi = ExplicitForceLaw(
        0.0, imp.force_law.gains["k_fp"], imp.force_law.gains["k_fi"], g.kv_Ns_per_m, T
    )
    position = DiscreteFilter([1.0], [1.0, 0.0], T)
    rng = np.random.default_rng(4)
    for _ in range(200):
        f_c, f_m, xd = rng.normal(0, 10, 3), rng.normal(0, 10, 3), rng.normal(0, 0.05, 3)
        got = law.force_command(_obs(f_m, xd), _ref(), f_c)  # type: ignore[arg-type]
        want = pi(f_c, f_m, xd) - g.kx_N_per_m * position.step(xd)
        assert np.allclose(got, want, atol=1e-9, rtol=0)


def test_the_stiffness_tick_holds_f_c_plus_k_x_dx():
    """A constant force error e after a step: the controller's force is
    f_c + K_x Δx + K_fs [a/b + (1 − a/b) e^(−b t)] e + K_fi t e at each tick, the continuous
    step response of its inner law (exact at the samples for a held input), to 1e-9 N."""
    g = StiffnessGains()
    law = StiffnessController(g, T)
    x_ref, x = np.array([0.4, 0.35, 0.3]), np.array([0.4, 0.35, 0.2985])
    f_c = np.array([0.0, 0.0, -20.0])
    f_d = f_c + g.kx_N_per_m * (x_ref - x)
    e = np.array([0.0, 0.0, -1.5])
    a, b = g.lead_a_rad_s, g.lag_b_rad_s
    for k in range(60):
        t = k * T
        got = law.force_command(_obs(f_d - e, x=x), _ref(x_ref), f_c)  # type: ignore[arg-type]
        inner = g.k_fs * (a / b + (1 - a / b) * np.exp(-b * t)) + g.k_fi * t
        assert np.allclose(got, f_d + inner * e, atol=1e-9, rtol=0), k


def test_gains_out_of_range_are_refused():
    with pytest.raises(ValueError, match="k_fa_m_per_Ns"):
        AccommodationGains(k_fa_m_per_Ns=0.0)
    with pytest.raises(ValueError, match="lead_a_rad_s"):
        StiffnessGains(lead_a_rad_s=80.0, lag_b_rad_s=60.0)
