"""Position-based ⇔ force-based explicit force control (thesis §3.3.1).

A position-based controller with inner loop W = K_p + K_v s (3.15) and admittance 1/I,
I = m_f s² + c_f s + k_f (3.16), acts as the force-based controller H = W/I (3.17). Given W and
I, :func:`equivalent_force_law` names the force-based law of the thesis' table and its gains.
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct


@dataclass(frozen=True)
class ForceLaw:
    """A force-based law of the table: its name and gains (K_fp, K_fi, K_fd, a)."""

    name: str
    gains: dict[str, float]

    def tf(self) -> ct.TransferFunction:
        """The law's transfer function from force error to force command."""
        s = ct.tf("s")
        g = self.gains
        if self.name == "pd_filtered":
            return (g["k_fp"] + g["k_fd"] * s) / (s + g["a"])
        if self.name == "p_filtered":
            return g["k_fp"] / (s + g["a"])
        if self.name == "low_pass":
            return g["k_fp"] / (s * (s + g["a"]))
        if self.name == "lead_lag_integral":  # stiffness control's inner law (eq. 4.70)
            return g["k_fs"] * (s + g["a"]) / (s + g["b"]) + g["k_fi"] / s
        return g.get("k_fp", 0.0) + g.get("k_fi", 0.0) / s + g.get("k_fd", 0.0) * s


def h_of(Kp: float, Kv: float, mf: float, cf: float, kf: float) -> ct.TransferFunction:
    """H = (K_p + K_v s) / (m_f s² + c_f s + k_f) (eq. 3.17)."""
    return ct.tf([Kv, Kp], [mf, cf, kf])


def equivalent_force_law(Kp: float, Kv: float, mf: float, cf: float, kf: float) -> ForceLaw:
    """The force-based law the position-based controller (W, I) is (§3.3.1's table).

    Raises ValueError for combinations the table does not list.
    """
    z = {n: v == 0 for n, v in {"Kp": Kp, "Kv": Kv, "mf": mf, "cf": cf, "kf": kf}.items()}

    def zero(*names: str) -> bool:
        return all(z[n] for n in names)

    def nonzero(*names: str) -> bool:
        return not any(z[n] for n in names)

    if zero("Kv", "mf", "cf") and nonzero("Kp", "kf"):
        return ForceLaw("proportional", {"k_fp": Kp / kf})
    if zero("Kp", "mf", "kf") and nonzero("Kv", "cf"):
        return ForceLaw("proportional", {"k_fp": Kv / cf})
    if zero("Kv", "mf", "kf") and nonzero("Kp", "cf"):
        return ForceLaw("integral", {"k_fi": Kp / cf})
    if zero("Kp", "cf", "kf") and nonzero("Kv", "mf"):
        return ForceLaw("integral", {"k_fi": Kv / mf})
    if zero("Kp", "mf", "cf") and nonzero("Kv", "kf"):
        return ForceLaw("derivative", {"k_fd": Kv / kf})
    if zero("mf", "kf") and nonzero("Kp", "Kv", "cf"):
        return ForceLaw("proportional_integral", {"k_fp": Kv / cf, "k_fi": Kp / cf})
    if zero("mf", "cf") and nonzero("Kp", "Kv", "kf"):
        return ForceLaw("pd", {"k_fp": Kp / kf, "k_fd": Kv / kf})
    if zero("Kv", "mf") and nonzero("Kp", "cf", "kf"):
        return ForceLaw("p_filtered", {"k_fp": Kp / cf, "a": kf / cf})
    if zero("mf") and nonzero("Kp", "Kv", "cf", "kf"):
        return ForceLaw("pd_filtered", {"k_fp": Kp / cf, "k_fd": Kv / cf, "a": kf / cf})
    if zero("Kv", "kf") and nonzero("Kp", "mf", "cf"):
        return ForceLaw("low_pass", {"k_fp": Kp / mf, "a": cf / mf})
    raise ValueError(
        f"W = {Kp} + {Kv} s with I = {mf} s² + {cf} s + {kf} is not in the §3.3.1 table"
    )


@dataclass(frozen=True)
class Impedance:
    """An impedance controller read as §4.6-4.7 read them: the apparent mass M [kg] (None: the
    arm's own, not modified), damping C [N·s/m] and stiffness K [N/m] it gives the arm, and
    the explicit force law it carries inside."""

    mass_kg: float | None
    damping_Ns_per_m: float
    stiffness_N_per_m: float
    force_law: ForceLaw


def accommodation_impedance(
    k_fa_m_per_Ns: float, kx_N_per_m: float, kv_Ns_per_m: float, lam_kg: float
) -> Impedance:
    """Accommodation control (eqs. 4.60-4.66) as an impedance: M = (K_v K_fa)⁻¹ Λ (4.67),
    C = K_fa⁻¹ (4.68), K = 0 (4.69), around a PI force law K_fp = K_v K_fa, K_fi = K_x K_fa
    (eq. 4.66); ``lam_kg`` is the arm's Cartesian inertia Λ along the axis."""
    k_fp = kv_Ns_per_m * k_fa_m_per_Ns
    mass = lam_kg / k_fp if k_fp > 0 else float("inf")
    law = ForceLaw("proportional_integral", {"k_fp": k_fp, "k_fi": kx_N_per_m * k_fa_m_per_Ns})
    return Impedance(mass, 1.0 / k_fa_m_per_Ns, 0.0, law)


def stiffness_impedance(
    kx_N_per_m: float,
    kv_Ns_per_m: float,
    k_fs: float,
    lead_a_rad_s: float,
    lag_b_rad_s: float,
    k_fi: float,
) -> Impedance:
    """Stiffness control (eqs. 4.70-4.76) as an impedance: K = K_x; the damping K_v acts on
    the velocity, not through the force law; no proportional force gain, so M is the arm's own
    (None): "at best a first order impedance controller" (§4.7.2). Its force law is the
    lead-lag and integral K_fs (s + a)/(s + b) + K_fi/s."""
    law = ForceLaw(
        "lead_lag_integral", {"k_fs": k_fs, "a": lead_a_rad_s, "b": lag_b_rad_s, "k_fi": k_fi}
    )
    return Impedance(None, kv_Ns_per_m, kx_N_per_m, law)
