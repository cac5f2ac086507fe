"""Stability maps (``ddarm map``, issue 14, part 3): a scenario simulated over a grid of two
keys (a gain against a plant parameter, typically), a metric per point drawn as a heat map,
with the continuous model's stability boundary (eq. 2.32 with the law of eqs. 3.6-3.14) drawn
over it where the two keys are the law's gain and a parameter of that model.

The points run through :func:`ddarm.batch.sweep.sweep`, so a map loses nothing either: its rows go
to ``map-<digest>.jsonl`` as they finish, and ``--resume`` completes a killed map.
"""

from __future__ import annotations

import csv
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ddarm.batch.jobs import Backend
from ddarm.batch.rows import results_name
from ddarm.batch.sweep import MAX_POINTS, override_text, sweep
from ddarm.control.jamming import chamfer_crossing_limit_m
from ddarm.errors import InputError
from ddarm.plant.environments import environment
from ddarm.results import outputs
from ddarm.scenario import load_scenario
from ddarm.viz.map_plots import stability_map_figure

#: The metrics a map draws: name → (the row's key, its label with its unit).
METRICS: dict[str, tuple[str, str]] = {
    "stable": ("stable", "stable (1) or not (0)"),
    "growth_rate": ("force_growth_rate_per_s", "growth rate of the hold's ring σ [1/s]"),
    "rms_error": ("force_rms_error_true_N", "true-force RMS error [N]"),
    "inserted": ("insertion.inserted", "inserted (1) or not (0)"),
}
#: The keys of an insertion's map whose chamfer-crossing limit is drawn (x the misalignment
#: along x, y the insertion law's lateral stiffness; ddarm.control.jamming).
INSERTION_KEYS = ("start.misalignment_m", "controller.gains.lateral_kp_N_per_m")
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
    """Simulate every (x, y) point of ``scenario`` (:func:`ddarm.batch.sweep.sweep`, on its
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
            f"most {MAX_POINTS} (the bound on a sweep: ddarm.batch.sweep.MAX_POINTS)"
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
    from ddarm.analysis.laws import stability_limit_gain  # lazy: defers control, scipy
    from ddarm.run.models import params_from_scenario  # lazy: defers control, scipy

    def limit(law: str, overrides: list[str]) -> float | None:
        return stability_limit_gain(
            law, params_from_scenario(scenario, overrides).tf_fourth_order()
        )

    if (x_key, y_key) == INSERTION_KEYS:
        return chamfer_boundary(scenario, y_values, sets)
    return _boundary(scenario, x_key, y_key, y_values, sets, None, limit)


def chamfer_boundary(
    scenario: str, y_values: Sequence[float], sets: Sequence[str] = ()
) -> tuple[np.ndarray, np.ndarray] | None:
    """The largest misalignment that crosses the chamfer at each lateral stiffness y,
    F_z cot(α + atan μ) / K (:func:`ddarm.control.jamming.chamfer_crossing_limit_m`), with the
    scenario's force, its hole's chamfer angle and friction; None without a hole."""
    sc = load_scenario(scenario, list(sets)).scenario
    env = environment(sc.plant.environment)
    if not env.fixture or sc.reference.force is None:
        return None
    ep = sc.plant.environment_params
    angle = ep.chamfer_angle_deg if ep.chamfer_angle_deg is not None else env.default(
        "chamfer_angle_deg")  # fmt: skip
    mu = ep.friction if ep.friction is not None else env.default("friction")
    force = sc.reference.force.segments[0].force_N
    ys = np.asarray(sorted(set(float(v) for v in y_values)))
    return ys, np.array([chamfer_crossing_limit_m(k, force, angle, mu) for k in ys])


def sampled_boundary(
    scenario: str, x_key: str, y_key: str, y_values: Sequence[float], sets: Sequence[str] = ()
) -> tuple[np.ndarray, np.ndarray] | None:
    """The sampled-data loop model's stability-limit gain at each y
    (:mod:`ddarm.analysis.sampled`): (y, limit), or ``None`` where the keys are not the law's
    gain (P or I) and one of :data:`PLANT_KEYS`."""
    from ddarm.analysis.sampled import LAW_GAINS  # lazy: defers control, scipy
    from ddarm.run.models import sampled_loop  # lazy: defers control, scipy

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
    from ddarm.analysis.laws import SCENARIO_GAIN_KEYS  # lazy: defers control, scipy

    law = load_scenario(scenario, list(sets)).law.provenance()["law"]
    if laws is not None and law not in laws:
        return None
    if SCENARIO_GAIN_KEYS.get(law) != x_key or y_key not in PLANT_KEYS:
        return None
    ys = np.asarray(sorted(set(float(v) for v in y_values)))
    values = [limit(law, [*sets, override_text(y_key, float(v))]) for v in ys]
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
    (and, given, the sampled-data) stability boundary drawn over it
    (:func:`ddarm.viz.map_plots.stability_map_figure`)."""
    failed = [(r[m.x_key], r[m.y_key]) for r in m.rows if r.get("status") != "ok"]
    insertion = (m.x_key, m.y_key) == INSERTION_KEYS
    # an insertion's run is not a force hold: its "stable" (a ring's growth) is not drawn
    stable = np.ones_like(m.grid(metric)) if insertion else m.grid("stable")
    label = ("the chamfer's crossing, K e = F_z cot(α + atan μ)" if insertion
             else "continuous model's limit (eq. 2.32)")  # fmt: skip
    return stability_map_figure(
        m.grid(metric), stable, m.x_values, m.y_values, path,
        x_key=m.x_key, y_key=m.y_key, scenario=m.scenario, metric=metric,
        metric_label=METRICS[metric][1], failed=failed, boundary=boundary, sampled=sampled,
        boundary_label=label,
    )  # fmt: skip


@dataclass(frozen=True)
class MapFolder:
    """What :func:`map_into_folder` wrote: the map, its rows file and the continuous and
    sampled-data boundaries drawn over it (None where the axes have none)."""

    map: StabilityMap
    rows_file: Path
    boundary: tuple[np.ndarray, np.ndarray] | None
    sampled: tuple[np.ndarray, np.ndarray] | None


def map_into_folder(
    scenario: str,
    x: tuple[str, list[Any]],
    y: tuple[str, list[Any]],
    sets: list[str],
    out_dir: Path,
    *,
    metric: str = "growth_rate",
    workers: int | None = None,
    resume: bool = False,
    fresh: bool = False,
    progress: Callable[[int, int], None] | None = None,
    backend: Backend | None = None,
    force: bool = False,
) -> MapFolder:
    """Run the map and write its folder: the rows file (``map-DIGEST.jsonl``, appended as the
    points finish), ``map.csv`` and ``map.png`` (``metric`` over the grid, the models'
    boundaries over it). The folder must be ddarm's (:mod:`ddarm.results.outputs`)."""
    if metric not in METRICS:
        raise InputError(f"--metric {metric}: expected one of {', '.join(METRICS)}")
    outputs.claim(out_dir, force)
    out_dir.mkdir(parents=True, exist_ok=True)
    store = out_dir / results_name("map", scenario, [y, x], sets)
    if not resume:  # --resume appends to its rows; otherwise the file is started anew
        outputs.claim_file(store, "--out")
    m = run_map(scenario, x, y, sets, workers, store, resume, fresh, progress, backend)
    boundary = continuous_boundary(scenario, x[0], y[0], y[1], sets)
    sampled = sampled_boundary(scenario, x[0], y[0], y[1], sets)
    for r in m.rows:
        r.pop("_trace", None)
    outputs.replace_file(out_dir / "map.csv", lambda p: write_table(m, p), "--out")
    outputs.replace_file(
        out_dir / "map.png", lambda p: plot(m, metric, p, boundary, sampled), "--out"
    )
    return MapFolder(m, store, boundary, sampled)
