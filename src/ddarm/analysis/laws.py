"""Chapter 3's explicit force controllers as transfer functions, their loops and closed
loops (eqs. 3.6-3.14), margins, root loci and the exact stability-limit gain."""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np
from scipy.optimize import brentq

#: Law names ``ddarm analyze --law`` accepts, with the gain that is varied.
LAW_GAINS = {
    "proportional": "k_fp",
    "integral": "k_fi",
    "proportional_integral": "k_fp",
    "pd": "k_fp",
    "pd_filtered": "k_fp",
    "low_pass": "k_fp",
}

#: The scenario key that holds each law's gain (to run the law in a scenario: ``analyze
#: --simulate``, the stability map).
SCENARIO_GAIN_KEYS = {
    "proportional": "controller.gains.k_fp",
    "integral": "controller.gains.k_fi",
    "low_pass": "controller.gains.k_fp",
}


@dataclass(frozen=True)
class LawParams:
    """The fixed parameters of a law while its main gain is varied."""

    k_fi: float = 10.0  # PI's integral gain when k_fp is varied
    k_fd: float = 0.01  # PD's derivative gain [s]
    filter_a_rad_s: float = 20.0  # filter pole a of a/(s+a) or K/(s(s+a))


def loop_shape(law: str, p: LawParams | None = None) -> ct.TransferFunction:
    """C(s) per unit of the varied gain: the loop is K · C(s) · G(s) (Fig. 3.1).

    proportional: 1 (3.6); integral: 1/s (3.11); proportional_integral: 1 + (K_fi/K)/s at the
    given K_fi is not a unit shape, so PI varies K_fp with K_fi fixed via :func:`loop`; pd:
    1 + K_fd s (3.13); pd_filtered:
    (1 + K_fd s) a/(s+a) (3.14); low_pass: 1/(s(s+a)) (§3.3.1).
    """
    p = p or LawParams()
    s = ct.tf("s")
    a = p.filter_a_rad_s
    shapes = {
        "proportional": ct.tf([1.0], [1.0]),
        "integral": 1 / s,
        "pd": 1 + p.k_fd * s,
        "pd_filtered": (1 + p.k_fd * s) * a / (s + a),
        "low_pass": 1 / (s * (s + a)),
    }
    if law not in shapes:
        raise KeyError(law)
    return shapes[law]


def loop(
    law: str, gain: float, G: ct.TransferFunction, p: LawParams | None = None
) -> ct.TransferFunction:
    """The open loop at ``gain``: K C(s) G(s); for PI (K_fp + K_fi/s) G (3.12)."""
    p = p or LawParams()
    if law == "proportional_integral":
        s = ct.tf("s")
        return (gain + p.k_fi / s) * G
    return gain * loop_shape(law, p) * G


def closed_loop(
    law: str, gain: float, G: ct.TransferFunction, p: LawParams | None = None
) -> ct.TransferFunction:
    """F_m / F_c for the law: (R + C) G / (1 + C G) with the feedforward R of eqs. 3.6-3.14
    (R = 1 for P, PD and filtered PD; R = 0 for I, PI and the low-pass)."""
    L = loop(law, gain, G, p)
    R = 1.0 if law in ("proportional", "pd", "pd_filtered") else 0.0
    return (R * G + L) / (1 + L)


@dataclass(frozen=True)
class Margins:
    gain_margin: float
    gain_margin_freq_rad_s: float
    phase_margin_deg: float
    phase_margin_freq_rad_s: float


def margins(L: ct.TransferFunction) -> Margins:
    """Gain and phase margins of the loop L and their frequencies (python-control)."""
    gm, pm, wg, wp = ct.margin(L)
    return Margins(float(gm), float(wg), float(pm), float(wp))


def closed_loop_poles(
    law: str, gain: float, G: ct.TransferFunction, p: LawParams | None = None
) -> np.ndarray:
    """Roots of 1 + L(s) at ``gain`` [1/s]."""
    L = loop(law, gain, G, p)
    num, den = L.num[0][0], L.den[0][0]
    return np.roots(np.polyadd(den, num))


def stability_limit_gain(
    law: str, G: ct.TransferFunction, p: LawParams | None = None, hi: float = 1e6
) -> float | None:
    """The smallest positive gain at which the locus crosses the imaginary axis (brentq on
    the largest real part of the closed-loop poles); None if stable up to ``hi``."""

    def worst(k: float) -> float:
        return float(np.max(closed_loop_poles(law, k, G, p).real))

    lo = 1e-9
    if worst(lo) >= 0:
        return 0.0
    grid = np.geomspace(1e-6, hi, 400)
    prev = lo
    for k in grid:
        if worst(k) >= 0:
            return float(brentq(worst, prev, k, xtol=1e-12, rtol=1e-12))
        prev = k
    return None


def root_locus(
    law: str, G: ct.TransferFunction, gains: np.ndarray, p: LawParams | None = None
) -> np.ndarray:
    """Closed-loop poles for each gain (len(gains), n) [1/s] (python-control's root_locus_map
    on the unit-gain loop; PI is traced by its own roots since K_fi is held fixed)."""
    if law == "proportional_integral":
        return np.array([np.sort_complex(closed_loop_poles(law, k, G, p)) for k in gains])
    data = ct.root_locus_map(loop(law, 1.0, G, p), gains=np.asarray(gains, dtype=float))
    return np.asarray(data.loci)
