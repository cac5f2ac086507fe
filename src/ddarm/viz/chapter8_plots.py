"""Chapter 8's figures of stability limits: integral force control's limit against the
surface's stiffness on two arms, and the P, PD and I limits on a stiff and a soft sensor."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

import ddarm.viz.backend  # noqa: F401  (Agg, unless in a notebook), before pyplot

# isort: split
import matplotlib.pyplot as plt
import numpy as np

from ddarm.viz.plots import save_figure


class ArmLimits(NamedTuple):
    """One arm's K_fi limits over surface stiffnesses: the simulation's bracket and the
    model's value at each k3 (NaN where the model has none)."""

    label: str
    k3_N_per_m: np.ndarray  # (n,)
    stable_k_fi: np.ndarray  # (n,) [1/s] the highest gain found stable
    unstable_k_fi: np.ndarray  # (n,) [1/s] the lowest found unstable
    model_k_fi: np.ndarray  # (n,) [1/s] the scalar sampled-data model's limit


def arm_limits_figure(arms: Sequence[ArmLimits], path: Path) -> Path:
    """K_fi's limit against k3 on each arm: the simulation's bracket as a band, its geometric
    middle as a line, and the model's limits dashed."""
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for i, arm in enumerate(arms):
        k3, lo, hi = arm.k3_N_per_m, arm.stable_k_fi, arm.unstable_k_fi
        ax.fill_between(k3, lo, hi, color=f"C{i}", alpha=0.3)
        ax.plot(k3, np.sqrt(lo * hi), "o-", color=f"C{i}", label=f"{arm.label}: simulated")
        ax.plot(k3, arm.model_k_fi, "s--", color=f"C{i}", alpha=0.8,
                label=f"{arm.label}: scalar model")  # fmt: skip
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("surface stiffness k3 [N/m]")
    ax.set_ylabel("K_fi stability limit [1/s]")
    ax.set_title("Integral force control's limit on two arms (stable below the band)", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def soft_sensor_figure(
    sensors: Sequence[str], limits: Mapping[str, Sequence[float]], path: Path
) -> Path:
    """P's and PD's K_fp limits and I's K_fi limit on each sensor (``limits``: per law,
    ``proportional``, ``pd`` and ``integral``, a limit per sensor in ``sensors``' order)."""
    names = list(sensors)
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    x = np.arange(len(names))
    for i, (law, label) in enumerate((("proportional", "P"), ("pd", "PD"))):
        a.bar(x + (i - 0.5) * 0.35, limits[law], 0.35, label=label)
    a.set_xticks(x, [f"k2 = {s}" for s in names])
    a.set_ylabel("K_fp limit (sampled-data model)")
    a.set_title("P and PD (K_fd the best of 0.005-0.05 s)", fontsize=10)
    a.legend()
    b.bar(x, limits["integral"], 0.5, color="C2")
    b.set_xticks(x, [f"k2 = {s}" for s in names])
    b.set_ylabel("K_fi limit (sampled-data model)")
    b.set_title("I", fontsize=10)
    for ax in (a, b):
        ax.grid(alpha=0.3, axis="y")
    fig.suptitle(
        "A soft sensor (§8.3): each limit bracketed by simulation (0.8× stable, 1.25× not)"
    )
    return save_figure(fig, path)
