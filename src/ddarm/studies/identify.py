"""Tap-test identification (thesis §2.7.4): frequency, decay, hysteresis skews K' and C',
and from them m_A + m_B and c3."""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
from scipy import signal
from scipy.optimize import brentq

from ddarm.analysis.sampled import SampledLoop, ring_of
from ddarm.errors import IdentificationError, InputError
from ddarm.results.ringdown import MIN_CYCLES, MIN_EXPLAINED, fit_ring
from ddarm.results.runlog import RunLog
from ddarm.scenario.schema import direction_vector

#: The thesis' values read off its tap test (§2.7.4).
THESIS_TAP = {
    "omega_rad_s": 90.0,
    "sigma_per_s": -11.3,
    "K_prime_N_per_m": 1e4,
    "C_prime_Ns_per_m": 66.0,
    "k_quasi_static_N_per_m": 9340.0,
    "mass_total_kg": 1.2,
    "c3_Ns_per_m": 17.0,
}

#: Where a quantity's convention differs from the thesis' (the identify table's note column).
IDENTIFY_NOTES = {
    "C_prime_Ns_per_m": "sign differs: here Δf = −K′x − C′ẋ (eq. 2.72), so C′ < 0; the "
    "thesis reports its magnitude (+66)",
}


@dataclass(frozen=True)
class TapIdentification:
    """What §2.7.4 reads off a tap test, with the thesis' values for comparison."""

    omega_rad_s: float  # oscillation frequency
    sigma_per_s: float  # decay rate of the fitted ring (negative: decay), eq. 2.59
    K_prime_N_per_m: float  # f_m = −K' x − C' ẋ (eq. 2.72), least squares
    C_prime_Ns_per_m: float  # this sign convention (guide: analysis): < 0, |C'| ≈ thesis' C'
    k_quasi_static_N_per_m: float  # Δf/Δx of the 20 N push (Fig. 2.20's k_e)
    mass_total_kg: float  # m_A + m_B = k_e / ω² (eq. 2.53), uncorrected
    c3_Ns_per_m: float  # c3 = −2 (m_A + m_B) σ − c1 (eqs. 2.59, 2.41)
    c1_Ns_per_m: float  # the arm's damping used: the law's K_v
    peaks_t_s: np.ndarray
    peaks_N: np.ndarray
    window: tuple[np.ndarray, np.ndarray, np.ndarray]  # (Δx, ẋ, Δf) of the analysis window
    #: m_A + m_B at which the sampled-data loop rings at ω (:func:`corrected_mass`), and its
    #: ratio to the uncorrected value; None without the loop's model (a saved run)
    mass_total_corrected_kg: float | None = None
    mass_correction: float | None = None

    def as_dict(self) -> dict[str, Any]:
        d = {k: v for k, v in asdict(self).items() if k != "window"}
        d["peaks_t_s"] = self.peaks_t_s.tolist()
        d["peaks_N"] = self.peaks_N.tolist()
        d["thesis"] = dict(THESIS_TAP)
        return d


def identify_tap(
    log: RunLog,
    c1_Ns_per_m: float | None = None,
    window_s: float = 0.8,
    loop_model: SampledLoop | None = None,
) -> TapIdentification:
    """Identify the tap test in ``log`` from what the controller measured: the force along the
    reference direction, and the arm's position x_A and velocity against it from the
    resolvers through the rigid model (eq. 6.11 velocity), as the thesis' MezP.

    ω and σ come from a damped sinusoid fitted to the post-tap force (:func:`ddarm.results.ringdown.
    fit_ring`; the spectrum is only its starting value). ``c1_Ns_per_m`` is the arm's damping
    K_v: by default the scenario's law's ``kv_Ns_per_m`` (10 for a law without one). A window
    with no ring the fit can stand by, a ring that grows, or a non-physical mass raise
    :class:`~ddarm.errors.IdentificationError` (exit 1).

    Signs: Δf is the change of the force the tool applies, x points away from the surface.
    Then Δf = −K' x − C' ẋ gives K' > 0 and C' < 0: at the oscillation the sensor spring
    force leads x_A by more than 90°, f_m/x_A ≈ −m_A ω² + jω (c1 + m_A ω² c2/k2), so
    C' ≈ −(c1 + m_A ω² c2/k2). The thesis reports C' ≈ +66 with a convention in which both skews
    share a sign; its magnitude is what compares.

    The analysis window starts 20 ms after the last disturbance ends and lasts ``window_s``.
    With ``loop_model``, the run's sampled-data loop (:func:`ddarm.analysis.sampled.
    sampled_loop`), m_A + m_B is also corrected for the loop's sampling (:func:`corrected_mass`).
    """
    if log.error is not None:
        raise IdentificationError(
            f"{log.scenario_name}: the run failed ({log.error}); a tap test to identify must "
            "complete"
        )
    a = log.arrays
    dist = log.scenario.get("disturbances") or []
    if not dist:
        raise InputError(f"{log.scenario_name}: the run has no disturbance (tap) to identify")
    c1 = law_damping_Ns_per_m(log) if c1_Ns_per_m is None else c1_Ns_per_m
    direction = _direction(log)
    t = a["t_s"]
    f = a["force_meas_N"]
    x = a["x_tool_meas_world_m"] @ -direction  # displacement against the push [m]
    xd = a["xd_tool_meas_world_m_s"] @ -direction
    t_tap, before, w = tap_window(log, window_s)
    if np.count_nonzero(w) < 32 or not before.any():
        raise IdentificationError(
            f"{log.scenario_name}: the run ends too soon after the tap at {t_tap:g} s to "
            f"identify it (a {window_s:g} s window after it is needed)"
        )
    f_ss, x_ss = f[before].mean(), x[before].mean()
    df, dx, dxd = f[w] - f_ss, x[w] - x_ss, xd[w]
    tw = t[w]
    ring = fit_ring(tw, df)
    if ring is None:
        raise IdentificationError(
            f"{log.scenario_name}: no decaying ring in the {window_s:g} s after the tap that a "
            f"damped sinusoid explains (at least {MIN_CYCLES:g} cycles, {MIN_EXPLAINED:.0%} of "
            "the variance): nothing to identify (a loop too damped to ring, or an unstable one)"
        )
    omega, sigma = ring.omega_rad_s, ring.sigma_per_s
    if sigma >= 0:
        raise IdentificationError(
            f"{log.scenario_name}: the ring after the tap grows (σ = {sigma:.3g} 1/s): the loop "
            "is unstable, not a plant to identify"
        )
    # the peaks of |Δf| (Fig. 2.23), at least 0.7 of a half period apart, above the noise
    dt = float(t[1] - t[0])
    idx, _ = signal.find_peaks(np.abs(df), distance=max(1, int(0.7 * np.pi / omega / dt)))
    floor = max(0.05 * np.abs(df).max(), 5.0 * ring.residual_rms)
    idx = idx[np.abs(df[idx]) > floor]
    # hysteresis skews by least squares: Δf = −K' Δx − C' ẋ (eq. 2.72)
    A = np.column_stack([-dx, -dxd])
    (K_prime, C_prime), *_ = np.linalg.lstsq(A, df, rcond=None)
    # quasi-static stiffness of the push: unloaded contact at t = 0 to the steady 20 N
    k_e = float((f_ss - f[0]) / (x[0] - x_ss)) if x[0] != x_ss else float("nan")
    m_total = k_e / omega**2
    if not (np.isfinite(m_total) and 0 < m_total < 1e3):
        raise IdentificationError(
            f"{log.scenario_name}: the push's stiffness k_e = {k_e:.4g} N/m and ω = "
            f"{omega:.4g} rad/s give m_A + m_B = {m_total:.4g} kg, which no arm has"
        )
    c3 = -2.0 * m_total * sigma - c1
    corrected = None if loop_model is None else corrected_mass(loop_model, omega, k_e, m_total)
    return TapIdentification(
        omega_rad_s=omega,
        sigma_per_s=sigma,
        K_prime_N_per_m=float(K_prime),
        C_prime_Ns_per_m=float(C_prime),
        k_quasi_static_N_per_m=k_e,
        mass_total_kg=float(m_total),
        c3_Ns_per_m=float(c3),
        c1_Ns_per_m=float(c1),
        peaks_t_s=tw[idx],
        peaks_N=df[idx],
        window=(dx, dxd, df),
        mass_total_corrected_kg=corrected,
        mass_correction=None if corrected is None else corrected / float(m_total),
    )


def tap_window(log: RunLog, window_s: float = 0.8) -> tuple[float, np.ndarray, np.ndarray]:
    """When the tap ends (the last disturbance) [s], and the ticks before it (from 0.3 s to
    20 ms before: the steady push) and after it (from 20 ms after, for ``window_s``), as
    masks of ``t_s``."""
    t = log.arrays["t_s"]
    t_tap = max(d["start_s"] + d["duration_s"] for d in log.scenario["disturbances"])
    before = (t > t_tap - 0.3) & (t < t_tap - 0.02)
    return t_tap, before, (t >= t_tap + 0.02) & (t < t_tap + 0.02 + window_s)


def corrected_mass(
    model: SampledLoop, omega_rad_s: float, k_e_N_per_m: float, m_uncorrected_kg: float
) -> float | None:
    """m_A + m_B corrected for the loop's sampling: the total mass at which the sampled-data
    loop (the ZOH, the force sample's age, the n-cycle velocity K_v acts on) rings at the
    measured ω, instead of eq. 2.53's k_e / ω² (a continuous two-mass spring).

    The loop's plant takes what was measured and what the sensor is: the environment's k3
    from the push's k_e in series with the sensor's known k2 (1/k3 = 1/k_e − 1/k2), the
    masses in the model's ratio m_A : m_B scaled to the total sought, its dampings. None if
    k_e is not below k2 or no mass within a factor of 2 of the uncorrected one rings at ω."""

    p = model.plant
    if not 0.0 < k_e_N_per_m < p.k2:
        return None
    k3 = 1.0 / (1.0 / k_e_N_per_m - 1.0 / p.k2)
    share = p.mA / (p.mA + p.mB)

    def excess(total: float) -> float:
        plant = replace(p, k3=k3, mA=share * total, mB=(1.0 - share) * total)
        return abs(ring_of(replace(model, plant=plant)).imag) - omega_rad_s

    lo, hi = m_uncorrected_kg / 2.0, m_uncorrected_kg * 2.0
    try:
        if not excess(lo) > 0.0 > excess(hi):  # the ring slows as the mass grows
            return None
        return float(brentq(excess, lo, hi, xtol=1e-9))
    except ValueError:  # a ring lost on the way (nan)
        return None


def law_damping_Ns_per_m(log: RunLog) -> float:
    """The K_v of the law that ran (its ``kv_Ns_per_m``; a supervisor's contact phase's), 10
    where it has none (the thesis' tap test)."""
    gains = log.scenario.get("controller", {}).get("gains") or {}
    kv = gains.get("kv_Ns_per_m")
    if kv is None and isinstance(gains.get("contact"), dict):
        kv = (gains["contact"].get("gains") or {}).get("kv_Ns_per_m")
    return float(kv) if isinstance(kv, int | float) else 10.0


def _direction(log: RunLog) -> np.ndarray:
    ref = log.scenario["reference"].get("force") or {"direction": "-z"}
    return np.array(direction_vector(ref["direction"]))
