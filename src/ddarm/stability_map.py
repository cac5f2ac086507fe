"""Stability maps (``ddarm map``, issue 14, part 3): a scenario simulated over a grid of two
keys (a gain against a plant parameter, typically), a metric per point drawn as a heat map,
with the continuous model's stability boundary (eq. 2.32 with the law of eqs. 3.6-3.14) drawn
over it where the two keys are the law's gain and a parameter of that model.

The points run through :func:`ddarm.sweep.sweep`, so a map loses nothing either: its rows go to
``map-<digest>.jsonl`` as they finish, and ``--resume`` completes a killed map.
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ddarm.errors import InputError
from ddarm.sweep import MAX_POINTS, Backend, _override, sweep

#: The metrics a map draws: name → (the row's key, its label with its unit).
METRICS: dict[str, tuple[str, str]] = {
    "stable": ("stable", "stable (1) or not (0)"),
    "growth_rate": ("force_growth_rate_per_s", "growth rate of the hold's ring σ [1/s]"),
    "rms_error": ("force_rms_error_true_N", "true-force RMS error [N]"),
}
#: Plant keys the continuous model follows (the y of a boundary).
PLANT_KEYS = (
    "plant.environment_params.stiffness_N_per_m",
    "plant.environment_params.damping_Ns_per_m",
    "plant.environment_params.mass_kg",
    "controller.gains.kv_Ns_per_m",
)


@dataclass(frozen=True)
class StabilityMap:
    """A map's rows (the sweep's order: y outer, x inner) and its axes."""

    scenario: str
    x_key: str
    x_values: list[float]
    y_key: str
    y_values: list[float]
    rows: list[dict[str, Any]]

    def grid(self, metric: str) -> np.ndarray:
        """The metric on the grid, (len(y), len(x)); NaN where a point has none."""
        key = METRICS[metric][0]
        z = np.full((len(self.y_values), len(self.x_values)), np.nan)
        xi = {v: i for i, v in enumerate(self.x_values)}
        yi = {v: i for i, v in enumerate(self.y_values)}
        for r in self.rows:
            if r.get("status") != "ok":
                continue  # a failed point has no metric: left out (NaN), marked apart
            v = r.get(key)
            if metric == "stable":
                v = 1.0 if v else 0.0
            if isinstance(v, int | float):
                z[yi[r[self.y_key]], xi[r[self.x_key]]] = float(v)
        return z


def run_map(
    scenario: str,
    x: tuple[str, list[Any]],
    y: tuple[str, list[Any]],
    sets: Sequence[str] = (),
    workers: int | None = None,
    results: Path | None = None,
    resume: bool = False,
    fresh: bool = False,
    progress: Callable[[int, int], None] | None = None,
    backend: Backend | None = None,
) -> StabilityMap:
    """Simulate every (x, y) point of ``scenario`` (:func:`ddarm.sweep.sweep`, on its
    ``backend``)."""
    if x[0] == y[0]:
        raise InputError(f"--x and --y are both {x[0]}: a map needs two keys")
    for flag, (key, values) in (("--x", x), ("--y", y)):
        if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
            raise InputError(f"{flag} {key}: a map's axes are numbers, got {values}")
        if len(set(values)) != len(values):
            raise InputError(f"{flag} {key}: a value is given twice ({values})")
    n = len(x[1]) * len(y[1])
    if n > MAX_POINTS:
        raise InputError(
            f"--x {x[0]} and --y {y[0]}: {len(x[1])} x {len(y[1])} = {n} points; a map has at "
            f"most {MAX_POINTS} (the bound on a sweep: ddarm.sweep.MAX_POINTS)"
        )
    x = (x[0], sorted(x[1]))
    y = (y[0], sorted(y[1]))
    rows = sweep(
        scenario, [y, x], list(sets), workers, progress, results=results, resume=resume,
        fresh=fresh, backend=backend,
    )  # fmt: skip
    return StabilityMap(scenario, x[0], list(x[1]), y[0], list(y[1]), rows)


def continuous_boundary(
    scenario: str, x_key: str, y_key: str, y_values: Sequence[float], sets: Sequence[str] = ()
) -> tuple[np.ndarray, np.ndarray] | None:
    """The continuous model's stability-limit gain at each y (eq. 2.32's plant from the
    scenario, the law of ch. 3): (y, limit), or ``None`` where the keys are not the law's gain
    and one of :data:`PLANT_KEYS`."""
    from ddarm.analysis.laws import stability_limit_gain
    from ddarm.analysis.presets import params_from_scenario

    def limit(law: str, overrides: list[str]) -> float | None:
        return stability_limit_gain(
            law, params_from_scenario(scenario, overrides).tf_fourth_order()
        )

    return _boundary(scenario, x_key, y_key, y_values, sets, None, limit)


def sampled_boundary(
    scenario: str, x_key: str, y_key: str, y_values: Sequence[float], sets: Sequence[str] = ()
) -> tuple[np.ndarray, np.ndarray] | None:
    """The sampled-data loop model's stability-limit gain at each y
    (:mod:`ddarm.analysis.sampled`): (y, limit), or ``None`` where the keys are not the law's
    gain (P or I) and one of :data:`PLANT_KEYS`."""
    from ddarm.analysis.sampled import LAW_GAINS, sampled_loop

    def limit(law: str, overrides: list[str]) -> float | None:
        return sampled_loop(scenario, overrides).stability_limit_gain(law)

    return _boundary(scenario, x_key, y_key, y_values, sets, LAW_GAINS, limit)


def _boundary(
    scenario: str,
    x_key: str,
    y_key: str,
    y_values: Sequence[float],
    sets: Sequence[str],
    laws: Any,
    limit: Callable[[str, list[str]], float | None],
) -> tuple[np.ndarray, np.ndarray] | None:
    """``limit(law, overrides)`` at each distinct y (NaN where there is none), for a map whose
    x is the scenario's law's gain (a law among ``laws``, None: any) and y a plant key."""
    from ddarm.analysis.analyze import SCENARIO_GAIN_KEYS
    from ddarm.scenario import load_scenario

    law = load_scenario(scenario, list(sets)).law.provenance()["law"]
    if laws is not None and law not in laws:
        return None
    if SCENARIO_GAIN_KEYS.get(law) != x_key or y_key not in PLANT_KEYS:
        return None
    ys = np.asarray(sorted(set(float(v) for v in y_values)))
    values = [limit(law, [*sets, _override(y_key, float(v))]) for v in ys]
    # a limit of 0.0 (unstable at every gain) is a limit; None (stable at every gain) is NaN
    return ys, np.asarray([np.nan if g is None else g for g in values], dtype=float)


def write_table(m: StabilityMap, path: Path) -> Path:
    """The map's points as CSV: x, y, status and every metric a map can draw."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([m.x_key, m.y_key, "status", *(METRICS[k][0] for k in METRICS)])
        for r in m.rows:
            w.writerow(
                [r[m.x_key], r[m.y_key], r.get("status"), *(r.get(METRICS[k][0]) for k in METRICS)]
            )
    return path


def plot(
    m: StabilityMap,
    metric: str,
    path: Path,
    boundary: tuple[np.ndarray, np.ndarray] | None = None,
    sampled: tuple[np.ndarray, np.ndarray] | None = None,
) -> Path:
    """The heat map of ``metric`` over the grid, unstable points outlined, the continuous
    (and, given, the sampled-data) stability boundary drawn over it."""

    from ddarm.viz.backend import headless

    headless()
    import matplotlib.pyplot as plt

    z = m.grid(metric)
    xs, ys = np.asarray(m.x_values, float), np.asarray(m.y_values, float)
    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    ax.set_facecolor("0.8")  # a point without the metric: no ring fitted (decayed to noise,
    # or bounced: the cross says which), or a failed run
    if metric == "growth_rate":
        lim = float(np.nanmax(np.abs(z))) if np.isfinite(z).any() else 1.0
        mesh = ax.pcolormesh(xs, ys, z, shading="nearest", cmap="RdBu_r", vmin=-lim, vmax=lim)
    elif metric == "stable":
        mesh = ax.pcolormesh(xs, ys, z, shading="nearest", cmap="RdYlGn", vmin=0, vmax=1)
    else:
        mesh = ax.pcolormesh(xs, ys, z, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=METRICS[metric][1])
    stable = m.grid("stable")
    yy, xx = np.nonzero(stable == 0)
    ax.scatter(xs[xx], ys[yy], marker="x", color="black", s=18, label="unstable (run)")
    failed = [(r[m.x_key], r[m.y_key]) for r in m.rows if r.get("status") != "ok"]
    if failed:
        fx, fy = zip(*failed, strict=True)
        ax.scatter(fx, fy, marker="s", facecolor="none", edgecolor="red", s=30, label="failed run")
    if boundary is not None:
        ax.plot(
            boundary[1], boundary[0], "k--", lw=1.6, label="continuous model's limit (eq. 2.32)"
        )
    if sampled is not None:
        ax.plot(sampled[1], sampled[0], "m-", lw=1.6, label="sampled-data model's limit")
    ax.set_xlim(xs.min() - 0.5 * _step(xs), xs.max() + 0.5 * _step(xs))
    ax.set_ylim(ys.min() - 0.5 * _step(ys), ys.max() + 0.5 * _step(ys))
    ax.set_xlabel(m.x_key)
    ax.set_ylabel(m.y_key)
    ax.set_title(
        f"{m.scenario}: {metric}" + ("  (grey: no ring to fit)" if metric == "growth_rate" else "")
    )
    ax.legend(loc="upper right", fontsize=8, framealpha=0.9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _step(v: np.ndarray) -> float:
    return float(np.min(np.diff(np.sort(v)))) if len(v) > 1 else 1.0
