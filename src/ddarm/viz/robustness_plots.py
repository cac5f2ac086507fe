"""The robustness study's figure (``ddarm robustness``): the true-force error of each
scenario under each fault level, unstable runs marked."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import ddarm.viz.backend  # noqa: F401  (Agg, unless in a notebook), before pyplot

# isort: split
import matplotlib.pyplot as plt
import numpy as np


def robustness_figure(
    scenarios: Sequence[str], groups: Sequence[tuple[str, Sequence[dict[str, Any]]]], path: Path
) -> Path:
    """Horizontal bars of the true-force RMS error, a group per fault level (``groups``: its
    label and a row per scenario, in ``scenarios``' order) and a bar per scenario; an
    unstable or failed run is hatched and marked. A row has ``status``, ``stable``,
    ``law`` and ``force_rms_error_true_N`` (None where there is none)."""

    n, m = len(groups), len(scenarios)
    fig, ax = plt.subplots(figsize=(9, 0.2 * n * max(m, 1) + 1.4))
    height = 0.8 / m
    colours = [plt.get_cmap("tab10")(i) for i in range(10)]
    y = np.arange(n)
    for j, sc in enumerate(scenarios):
        vals, bad = [], []
        for _, per in groups:
            r = per[j]
            e = r["force_rms_error_true_N"]
            vals.append(0.0 if e is None or r["status"] != "ok" else e)
            bad.append(not r["stable"])
        pos = y + (j - (m - 1) / 2) * height
        law = next((per[j]["law"] for _, per in groups if per[j].get("law")), None)
        label = f"{law} ({sc})" if law else sc
        bars = ax.barh(pos, vals, height=height * 0.9, color=colours[j % 10], label=label)
        for b, is_bad in zip(bars, bad, strict=True):
            if is_bad:
                b.set_hatch("///")
                b.set_edgecolor("black")
                ax.annotate(
                    "unstable", (b.get_width(), b.get_y() + b.get_height() / 2),
                    xytext=(3, 0), textcoords="offset points", va="center", fontsize=7,
                )  # fmt: skip
    ax.set_yticks(y, [label for label, _ in groups])
    ax.set_ylim(n - 0.5, -0.5)  # the suite's order, top down
    ax.set_xscale("symlog", linthresh=0.1)
    top = max((max(v for _, per in groups for v in _errors(per)), 1.0))
    ax.set_xlim(0, max(1.0, top) * 4)  # room for the "unstable" marks
    ax.set_xlabel("true-force RMS error once force control is engaged [N] (hatched: unstable)")
    ax.set_title("Robustness to faults")
    ax.grid(axis="x", alpha=0.3)
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)  # the baseline row is short
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _errors(per: Sequence[dict[str, Any]]) -> list[float]:
    return [r["force_rms_error_true_N"] or 0.0 for r in per]
