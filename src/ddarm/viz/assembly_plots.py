"""The figures of peg-in-hole insertion (``ddarm reproduce assembly``): the batches' outcomes over
the misalignments, and Whitney's jamming diagram with the ratios the insertion law measured."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import ddarm.viz.backend  # noqa: F401  (Agg, unless in a notebook), before pyplot

# isort: split
import matplotlib.pyplot as plt
import numpy as np

from ddarm.results.insertion import two_point_ticks
from ddarm.viz.plots import save_figure

Arrays = dict[str, np.ndarray]

#: Each outcome's colour and marker.
OUTCOME_STYLE = {
    "inserted": ("tab:green", "o"),
    "jammed": ("tab:red", "x"),
    "wedged": ("tab:purple", "v"),
    "on_chamfer": ("tab:orange", "s"),
    "missed": ("tab:gray", "D"),
    "stalled": ("tab:brown", "^"),
    "failed": ("k", "*"),
}


def batch_figure(
    batches: Sequence[tuple[str, list[dict[str, Any]]]], chamfer_reach_m: float, path: Path
) -> Path:
    """Each batch's misalignments (x, y) marked by outcome, with the circle the chamfer reaches,
    and the inserted points' insertion times against their misalignment."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.8))
    seen: set[str] = set()
    for title, rows in batches:
        for r in rows:
            outcome = "inserted" if r.get("inserted") else r.get("outcome", "failed")
            colour, marker = OUTCOME_STYLE.get(outcome, ("k", "*"))
            x, y = (1e3 * v for v in r["misalignment_m"])
            ax.scatter(x, y, c=colour, marker=marker, label=None if outcome in seen else outcome)
            seen.add(outcome)
            if r.get("inserted") and r.get("insertion_time_s") is not None:
                bx.scatter(1e3 * float(np.hypot(*r["misalignment_m"])), r["insertion_time_s"],
                           c="tab:blue" if "search" not in title else "tab:olive",
                           s=14)  # fmt: skip
    circle = plt.Circle((0, 0), 1e3 * chamfer_reach_m, fill=False, ls="--", color="k")
    ax.add_patch(circle)
    ax.set_aspect("equal")
    ax.set_xlabel("misalignment x [mm]")
    ax.set_ylabel("misalignment y [mm]")
    ax.set_title("outcomes (dashed: the chamfer's reach)")
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3)
    bx.set_xlabel("misalignment [mm]")
    bx.set_ylabel("insertion time [s]")
    bx.set_title("inserted: first contact to 20 mm in")
    bx.axvline(1e3 * chamfer_reach_m, color="k", ls="--", lw=0.8)
    bx.grid(alpha=0.3)
    fig.suptitle("assembly.1-2: 20 misalignments within the chamfer, 20 beyond it (spiral search)")
    return save_figure(fig, path)


def whitney_figure(
    runs: Sequence[tuple[str, Arrays]], friction: float, lam: float, path: Path
) -> Path:
    """Whitney's jamming diagram at λ (the jam's): the lines |m + μ(1 + λ) f| = λ that bound the
    parallelogram and the jam beyond them, with the ratios (f, m) each run's law measured in
    two-point contact under most of its force (the last ringed); and beside it each run's
    |m + μ(1 + λ) f| against λ as it goes deeper, the jamming line the diagonal, the wedge the
    band λ < 1."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5.2))
    f = np.linspace(-1.5, 1.5, 3)
    slope = friction * (1.0 + lam)
    m_hi, m_lo = lam - slope * f, -lam - slope * f
    top = max(lam * 1.6, 1.0)
    ax.fill_between(f, m_hi, top * 1.5, color="tab:red", alpha=0.12, label="jam (beyond the line)")
    ax.fill_between(f, -top * 1.5, m_lo, color="tab:red", alpha=0.12)
    ax.plot(f, m_hi, "k-", lw=1)
    ax.plot(f, m_lo, "k-", lw=1)
    reach = 1.0
    for label, a in runs:
        use = two_point_ticks(a)
        fs, ms, ls = (
            a["law_whitney_force_ratio"][use],
            a["law_whitney_moment_ratio"][use],
            a["law_whitney_lambda"][use],
        )
        (line,) = ax.plot(fs, ms, ".", ms=3, label=label)
        ratio = ls - a["law_whitney_margin"][use]  # |m + μ(1 + λ) f|, from the law's margin
        bx.plot(ls, ratio, ".", ms=3, color=line.get_color(), label=label)
        if use.any():
            ax.plot(fs[-1], ms[-1], "o", mfc="none", ms=10, color=line.get_color())
            bx.plot(ls[-1], ratio[-1], "o", mfc="none", ms=10, color=line.get_color())
            reach = max(reach, float(np.nanmax(ls)), float(np.nanmax(ratio)))
    ax.set_xlim(-0.6, 0.6)
    ax.set_ylim(-top, top)
    ax.set_xlabel("f = F_x / F_z")
    ax.set_ylabel("m = M / (r F_z)")
    ax.set_title(f"at λ = l/(μD) = {lam:.2f} (the jam's), μ = {friction:g}")
    ax.legend(fontsize=8, loc="lower left")
    ax.grid(alpha=0.3)
    span = np.array([0.0, 1.1 * reach])
    bx.fill_between(span, span, 1.1 * reach, color="tab:red", alpha=0.12, label="jam")
    bx.axvspan(0.0, 1.0, color="tab:purple", alpha=0.12, label="wedge possible (λ < 1)")
    bx.plot(span, span, "k-", lw=1)
    bx.set_xlim(0, 1.1 * reach)
    bx.set_ylim(0, 1.1 * reach)
    bx.set_xlabel("λ = l / (μ D), as the peg goes deeper")
    bx.set_ylabel("|m + μ (1 + λ) f|")
    bx.set_title("jammed on the diagonal, wedged in the band")
    bx.legend(fontsize=8, loc="upper left")
    bx.grid(alpha=0.3)
    fig.suptitle("assembly.3: Whitney's conditions on the measured force and moment")
    return save_figure(fig, path)
