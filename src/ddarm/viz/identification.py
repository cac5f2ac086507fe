"""Figures of online identification and gain scheduling (§8.3): the identified stiffness
against the surface's true one over time, the scheduled gain against the margin times the
model's limit at the true stiffness, and the force error beside a fixed gain's."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import ddarm.viz.backend  # noqa: F401  (Agg, unless in a notebook), before pyplot

# isort: split
import matplotlib.pyplot as plt
import numpy as np

from ddarm.viz.plots import save_figure

#: One run's column: (title, the adaptive run's arrays, the fixed gain's, the fixed K_fi,
#: the model's K_fi limit as a function of the surface's stiffness).
Panel = tuple[str, dict[str, np.ndarray], dict[str, np.ndarray], float, Callable[[float], float]]


def identification_figure(
    panels: Sequence[Panel],
    true_stiffness: Callable[[str, np.ndarray], np.ndarray],
    margin: float,
    path: Path,
) -> Path:
    """One column per run: ``(title, adaptive arrays, fixed arrays, fixed K_fi, limit_at)``,
    ``limit_at(k)`` the model's K_fi limit on a surface of stiffness k (the law's own).

    Rows: the identified k̂_e (its ±2σ band) and the true k(t) = ``true_stiffness(title, t)``,
    log scale, the change shaded; the scheduled K_fi beside ``margin`` × the model's limit at
    the true stiffness (``limit_at``) and the fixed gain; the true force error of both laws
    (the fixed one clipped to the adaptive one's scale × 4, where it leaves it).
    """
    fig, axes = plt.subplots(3, len(panels), figsize=(6.0 * len(panels), 8.0), sharex=True,
                             squeeze=False)  # fmt: skip
    for col, (title, ad, fx, k_fixed, limit_of) in enumerate(panels):
        t = ad["t_s"]
        limit_at = np.vectorize(limit_of)
        k_true = true_stiffness(title, t)
        k_hat = ad["law_stiffness_estimate_N_per_m"]
        rel = ad["law_stiffness_relative_std"]
        ax = axes[0, col]
        ok = np.isfinite(k_hat) & (k_hat > 0)
        ax.plot(t, k_true, "k--", lw=1.2, label="true k3")
        ax.plot(t[ok], k_hat[ok], "b-", lw=1.0, label="identified k̂_e")
        band = ok & np.isfinite(rel) & (rel < 1)
        rel = np.where(band, rel, 0.0)  # before an estimate: no band (and no inf × 0)
        ax.fill_between(t[band], (k_hat / (1 + 2 * rel))[band], (k_hat * (1 + 2 * rel))[band],
                        color="b", alpha=0.15, lw=0, label="±2σ")  # fmt: skip
        ax.set_yscale("log")
        ax.set_ylabel("stiffness [N/m]")
        ax.set_title(title, fontsize=10)
        ax = axes[1, col]
        ax.plot(t, margin * limit_at(k_true), "k--", lw=1.2,
                label=f"{margin:g} × model limit at true k3")  # fmt: skip
        ax.plot(t, ad["law_k_fi_per_s"], "b-", lw=1.0, label="adaptive K_fi")
        ax.axhline(k_fixed, color="r", lw=1.0, label=f"fixed K_fi = {k_fixed:g}")
        ax.plot(t, limit_at(k_true), "k:", lw=1.0, label="model limit at true k3")
        ax.set_ylabel("K_fi [1/s]")
        ax = axes[2, col]
        e_ad = ad["force_true_N"] - ad["force_ref_N"]
        e_fx = fx["force_true_N"] - fx["force_ref_N"]
        scale = 4 * float(np.max(np.abs(e_ad[t > 1.0]))) if np.any(t > 1.0) else 5.0
        ax.plot(fx["t_s"], np.clip(e_fx, -scale, scale), "r-", lw=0.7,
                label=f"fixed K_fi = {k_fixed:g}")  # fmt: skip
        ax.plot(t, e_ad, "b-", lw=0.8, label="adaptive")
        ax.set_ylim(-scale * 1.05, scale * 1.05)
        ax.set_ylabel("true force error [N]")
        ax.set_xlabel("t [s]")
        for row in axes[:, col]:
            row.grid(alpha=0.3)
            drift = np.flatnonzero(np.diff(k_true) != 0)
            if len(drift):
                row.axvspan(t[drift[0]], t[drift[-1] + 1], color="0.85", zorder=0)
            row.legend(fontsize=7, loc="best")
    fig.suptitle("Online identification and gain scheduling (§8.3): the change shaded")
    return save_figure(fig, path)


__all__ = ["identification_figure"]
