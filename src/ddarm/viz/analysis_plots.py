"""Figures of the LTI analysis: root loci (full and enlarged, as Figs. 3.2/3.3), Bode plots
(as Fig. 3.4) and the model's stability limit beside the simulated one."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import ddarm.viz.backend  # noqa: F401  (Agg, unless in a notebook), before pyplot

# isort: split
import control as ct
import matplotlib.pyplot as plt
import numpy as np

from ddarm.viz.plots import save_figure


def _nice_gains(lo: float, hi: float) -> np.ndarray:
    """1-2-5 gains between ``lo`` and ``hi`` (the marks along a locus)."""
    out = []
    for e in range(int(np.floor(np.log10(lo))), int(np.ceil(np.log10(hi))) + 1):
        out += [m * 10.0**e for m in (1, 2, 5)]
    return np.array([g for g in out if lo <= g <= hi])


def locus_marks(gains: np.ndarray) -> np.ndarray:
    """The gains marked along a locus drawn over ``gains``: 1-2-5 values on each side of zero
    it covers, down to a thousandth of its far end (the caller adds them to the gains it
    solves, so each mark sits at its own gain)."""
    sides = ((-1.0, -float(gains.min())), (1.0, float(gains.max())))
    return np.concatenate([sign * _nice_gains(1e-3 * top, top) for sign, top in sides if top > 0])


def enlarged_radius(open_poles: np.ndarray, zeros: np.ndarray, marks: list[np.ndarray]) -> float:
    """The half-width [1/s] of the enlarged view: everything but the far-off poles (those more
    than ten times faster than the open-loop poles' median, as the sensor's −28 600 1/s pole
    of the fourth-order model), with the ``marks`` (the crossing, the poles at the chosen gain)
    that are not far off either, and a margin."""
    speeds = np.abs(open_poles) if len(open_poles) else np.array([1.0])
    far = 10.0 * float(np.median(speeds)) if np.median(speeds) > 0 else np.inf
    pts = np.concatenate([open_poles, zeros, *marks]) if marks else np.r_[open_poles, zeros]
    near = [abs(z) for z in pts if abs(z) <= far]
    return 1.3 * max(near) if near and max(near) > 0 else float(speeds.max())


def root_locus_figures(
    loci: np.ndarray,
    gains: np.ndarray,
    open_poles: np.ndarray,
    zeros: np.ndarray,
    title: str,
    out_dir: Path,
    chosen: tuple[float, np.ndarray] | None = None,
    crossing: tuple[float, np.ndarray] | None = None,
    gain_name: str = "gain",
) -> list[Path]:
    """root_locus.png (every pole) and root_locus_enlarged.png (the region near the imaginary
    axis, where the branches that decide stability run): the branches over ``gains``, marks at
    1-2-5 gains along them, the closed-loop poles at the ``chosen`` (gain, poles), and the
    ``crossing`` (limit gain, poles on the imaginary axis), as Figs. 3.2 and 3.3 draw them."""
    paths = []
    marks_at = locus_marks(gains)
    mark_rows = [int(np.argmin(np.abs(gains - g))) for g in marks_at]  # exact: gains hold them
    radius = enlarged_radius(open_poles, zeros, [m[1] for m in (chosen, crossing) if m is not None])
    for name, lim in (("root_locus.png", None), ("root_locus_enlarged.png", radius)):
        fig, ax = plt.subplots(figsize=(7.0, 5.4))
        for j in range(loci.shape[1]):
            ax.plot(loci[:, j].real, loci[:, j].imag, "b-", lw=1.0,
                    label="branches" if j == 0 else None)  # fmt: skip
        span = (
            2 * lim
            if lim
            else float(np.ptp(np.concatenate([loci.real.ravel(), loci.imag.ravel()])))
        )
        last: dict[int, complex] = {}  # per branch, the last labelled mark: labels do not pile up
        for g, row in zip(marks_at, mark_rows, strict=True):
            pts = loci[row]
            ax.plot(pts.real, pts.imag, "o", color="tab:blue", ms=3)
            for j, z in enumerate(pts):
                inside = lim is None or (abs(z.real) < lim and abs(z.imag) < lim)
                apart = j not in last or abs(z - last[j]) > 0.05 * span
                if z.imag >= 0 and inside and apart:
                    last[j] = z
                    ax.annotate(f"{g:g}", (z.real, z.imag), fontsize=6, color="tab:blue",
                                xytext=(3, 3), textcoords="offset points")  # fmt: skip
        ax.plot(open_poles.real, open_poles.imag, "kx", ms=8, label="open-loop poles")
        if len(zeros):
            ax.plot(zeros.real, zeros.imag, "ko", mfc="none", ms=7, label="zeros")
        if chosen is not None:
            k, poles = chosen
            ax.plot(poles.real, poles.imag, "s", color="tab:green", ms=7, mfc="none", mew=1.6,
                    label=f"closed-loop poles at {gain_name} = {k:g}")  # fmt: skip
        if crossing is not None:
            k, poles = crossing
            on_axis = poles[np.abs(poles.real) < 1e-6 * max(1.0, float(np.abs(poles).max()))]
            w = float(np.max(np.abs(on_axis.imag))) if len(on_axis) else float("nan")
            ax.plot(on_axis.real, on_axis.imag, "*", color="tab:red", ms=12,
                    label=f"crossing: {gain_name} = {k:.4g}, ω = {w:.4g} rad/s")  # fmt: skip
        ax.axvline(0, color="0.5", lw=0.8)
        ax.axhline(0, color="0.5", lw=0.8)
        if lim:
            ax.set_xlim(-lim, 0.4 * lim)
            ax.set_ylim(-lim, lim)
        ax.set_xlabel("real [1/s]")
        ax.set_ylabel("imaginary [rad/s]")
        ax.set_title(
            f"{title}{' (enlarged)' if lim else ''}: {gain_name} {min(0.0, gains[0]):.3g} … "
            f"{max(0.0, gains[-1]):.3g},"
            " marks at 1-2-5 gains", fontsize=9,
        )  # fmt: skip
        ax.legend(fontsize=7, loc="lower left")
        ax.grid(alpha=0.3)
        paths.append(save_figure(fig, out_dir / name, dpi=100))
    return paths


def margin_marks(L: ct.TransferFunction) -> tuple[float, float, float, float]:
    """What the Bode figure marks: gain margin (a factor), phase margin [deg], phase-crossover
    and gain-crossover frequencies [rad/s], as python-control computes them."""
    gm, pm, w_pc, w_gc = ct.margin(L)
    return float(gm), float(pm), float(w_pc), float(w_gc)


def bode_figure(L: ct.TransferFunction, title: str, path: Path) -> Path:
    """Magnitude and phase of the loop L over 1-10⁴ rad/s (wider where a crossover lies
    outside), with its gain margin (at the phase crossover) and phase margin (at the gain
    crossover) marked as Fig. 3.4 marks them."""
    gm, pm, w_pc, w_gc = margin_marks(L)
    cross = [w for w in (w_pc, w_gc) if np.isfinite(w) and w > 0]
    lo = min([1.0, *(w / 5 for w in cross)])
    hi = max([1e4, *(w * 5 for w in cross)])
    w = np.logspace(np.log10(lo), np.log10(hi), 1000)
    resp = ct.frequency_response(L, w)
    mag, phase = np.abs(resp.complex).ravel(), np.unwrap(np.angle(resp.complex).ravel())
    phase_deg = np.degrees(phase)
    # the branch of the unwrapped phase that python-control's margins refer to: -180 at w_pc
    if np.isfinite(w_pc) and w_pc > 0:
        at = np.interp(np.log10(w_pc), np.log10(w), phase_deg)
        phase_deg -= 360.0 * np.round((at + 180.0) / 360.0)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7.5, 6.2), sharex=True)
    db = 20 * np.log10(mag)
    a1.semilogx(w, db, "b-")
    a1.axhline(0, color="0.5", lw=0.8)
    a1.set_ylabel("magnitude [dB]")
    a2.semilogx(w, phase_deg, "b-")
    a2.axhline(-180, color="0.5", lw=0.8)
    a2.set_ylabel("phase [deg]")
    a2.set_xlabel("frequency [rad/s]")
    if np.isfinite(gm) and np.isfinite(w_pc) and w_pc > 0:
        m_at = float(np.interp(np.log10(w_pc), np.log10(w), db))
        for a in (a1, a2):
            a.axvline(w_pc, color="tab:red", ls=":", lw=0.9)
        a1.annotate("", xy=(w_pc, 0.0), xytext=(w_pc, m_at),
                    arrowprops={"arrowstyle": "<->", "color": "tab:red"})  # fmt: skip
        gm_db = 20 * np.log10(gm)
        a1.plot([], [], color="tab:red", ls=":",
                label=f"gain margin {gm_db:.3g} dB (×{gm:.3g}) at {w_pc:.4g} rad/s")  # fmt: skip
    if np.isfinite(pm) and np.isfinite(w_gc) and w_gc > 0:
        p_at = float(np.interp(np.log10(w_gc), np.log10(w), phase_deg))
        for a in (a1, a2):
            a.axvline(w_gc, color="tab:green", ls="--", lw=0.9)
        a2.annotate("", xy=(w_gc, -180.0), xytext=(w_gc, p_at),
                    arrowprops={"arrowstyle": "<->", "color": "tab:green"})  # fmt: skip
        a2.plot([], [], color="tab:green", ls="--",
                label=f"phase margin {pm:.3g}° at {w_gc:.4g} rad/s")  # fmt: skip
    for a in (a1, a2):
        a.grid(alpha=0.3, which="both")
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7, loc="lower left")
    a1.set_title(title, fontsize=10)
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
