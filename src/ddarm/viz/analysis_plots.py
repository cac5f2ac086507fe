"""Figures of the LTI analysis: root loci (full and enlarged, as Figs. 3.2/3.3), Bode plots
(as Fig. 3.4) and the model's stability limit beside the simulated one."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import control as ct
import matplotlib.pyplot as plt
import numpy as np

from ddarm.viz.plots import save_figure


def root_locus_figures(
    loci: np.ndarray,
    gains: np.ndarray,
    open_poles: np.ndarray,
    zeros: np.ndarray,
    title: str,
    out_dir: Path,
    enlarge_rad_s: float = 300.0,
) -> list[Path]:
    """root_locus.png (all poles) and root_locus_enlarged.png (|s| < ``enlarge_rad_s``)."""
    paths = []
    for name, lim in (("root_locus.png", None), ("root_locus_enlarged.png", enlarge_rad_s)):
        fig, ax = plt.subplots(figsize=(6.5, 5))
        for j in range(loci.shape[1]):
            ax.plot(loci[:, j].real, loci[:, j].imag, "b-", lw=1.0)
        ax.plot(open_poles.real, open_poles.imag, "kx", ms=8, label="open-loop poles")
        if len(zeros):
            ax.plot(zeros.real, zeros.imag, "ko", mfc="none", ms=7, label="zeros")
        ax.axvline(0, color="0.5", lw=0.8)
        ax.axhline(0, color="0.5", lw=0.8)
        if lim:
            ax.set_xlim(-lim, 0.3 * lim)
            ax.set_ylim(-lim, lim)
        ax.set_xlabel("real [1/s]")
        ax.set_ylabel("imaginary [rad/s]")
        ax.set_title(
            title + (" (enlarged)" if lim else "") + f", gain {gains[0]:g} … {gains[-1]:g}"
        )
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        paths.append(save_figure(fig, out_dir / name, dpi=100))
    return paths


def bode_figure(L: ct.TransferFunction, title: str, path: Path) -> Path:
    """Magnitude and phase of the loop L over 1-10⁴ rad/s."""
    w = np.logspace(0, 4, 800)
    resp = ct.frequency_response(L, w)
    mag, phase = np.abs(resp.complex).ravel(), np.unwrap(np.angle(resp.complex).ravel())
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    a1.semilogx(w, 20 * np.log10(mag), "b-")
    a1.axhline(0, color="0.5", lw=0.8)
    a1.set_ylabel("magnitude [dB]")
    a2.semilogx(w, np.degrees(phase), "b-")
    a2.axhline(-180, color="0.5", lw=0.8)
    a2.set_ylabel("phase [deg]")
    a2.set_xlabel("frequency [rad/s]")
    a1.set_title(title)
    for a in (a1, a2):
        a.grid(alpha=0.3, which="both")
    return save_figure(fig, path, dpi=100)


def prediction_figure(
    gains: np.ndarray,
    max_real: np.ndarray,
    model_limit: float | None,
    simulated: dict[str, Any] | None,
    title: str,
    path: Path,
    sampled: tuple[np.ndarray, float | None] | None = None,
) -> Path:
    """Side by side against gain: the continuous model's largest closed-loop Re(s) and its
    limit; the sampled-data model's growth rate ln ρ / (P T) and its limit (``sampled``: the
    curve on ``gains`` and the limit); the simulated runs (``simulated``: analyze's
    ``--simulate`` result) as their holds' fitted growth rates, green stable and red
    unstable, with the growth rate's zero crossing and the first unstable gain."""
    fig, ax = plt.subplots(figsize=(8.0, 4.6))
    ax.plot(gains, max_real, "b-", label="continuous model (eq. 2.32): max Re(s)")
    if model_limit is not None:
        ax.axvline(model_limit, color="b", ls="--", lw=1.0,
                   label=f"continuous limit {model_limit:.3g}")  # fmt: skip
    if sampled is not None:
        curve, limit = sampled
        ax.plot(gains, curve, color="darkorange", label="sampled-data model: ln ρ / (P T)")
        if limit is not None:
            ax.axvline(limit, color="darkorange", ls="--", lw=1.0,
                       label=f"sampled-data limit {limit:.3g}")  # fmt: skip
    ax.axhline(0, color="0.5", lw=0.8)
    if simulated is not None:
        growth = simulated.get("growth_rate_per_s") or [None] * len(simulated["gains"])
        for g, r, ok in zip(simulated["gains"], growth, simulated["stable"], strict=True):
            if r is None:  # no ring to fit: shown on the axis, hollow
                ax.plot(g, 0.0, "o", mfc="none", color="g" if ok else "r", ms=7)
            else:
                ax.plot(g, r, "o", color="g" if ok else "r", ms=7)
        ax.plot([], [], "go", label="simulated hold: growth rate, stable")
        ax.plot([], [], "ro", label="simulated hold: growth rate, unstable")
        if any(r is None for r in growth):
            ax.plot([], [], "o", mfc="none", color="0.3", label="simulated: no ring to fit")
        zero = simulated.get("growth_rate_zero_gain")
        if zero is not None:
            ax.axvline(zero, color="g", ls="--", lw=1.0, label=f"simulated limit {zero:.3g}")
        first = simulated.get("first_unstable_gain")
        if first is not None:
            ax.axvline(first, color="r", ls=":", lw=1.0,
                       label=f"first unstable run {first:.3g}")  # fmt: skip
    curves = np.concatenate([max_real, sampled[0] if sampled else []])
    finite = curves[np.isfinite(curves)]
    if finite.size:  # the curves, not a far-off pole of a large gain, set the scale
        lo, hi = np.percentile(finite, [2, 98])
        pad = 0.15 * (hi - lo or 1.0)
        ax.set_ylim(lo - pad, hi + pad)
    ax.set_xlabel("gain")
    ax.set_ylabel("growth rate [1/s]")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    return save_figure(fig, path, dpi=100)


def hysteresis_figures(
    x_m: np.ndarray, xd_m_s: np.ndarray, f_N: np.ndarray, K: float, C: float, out_dir: Path
) -> list[Path]:
    """Force against position and against velocity after the tap (Figs. 2.24-2.25), with the
    identified skew lines f = −K' x and f = −C' ẋ."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, u, slope, xlabel, scale in (
        ("hysteresis_position.png", x_m, K, "position change [mm]", 1e3),
        ("hysteresis_velocity.png", xd_m_s, C, "velocity [mm/s]", 1e3),
    ):
        fig, ax = plt.subplots(figsize=(5.5, 4.5))
        ax.plot(u * scale, f_N, "b-", lw=0.8)
        line = np.linspace(u.min(), u.max(), 2)
        ax.plot(line * scale, -slope * line, "k--", lw=1.0, label=f"slope {-slope:.4g}")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("force change [N]")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        paths.append(save_figure(fig, out_dir / name, dpi=100))
    return paths
