"""The robustness of a scenario's controller to faults (``ddarm robustness``): the scenario
run without faults and under each fault of :data:`SUITE` (:mod:`ddarm.plant.faults`) at two
severities, in worker processes; for each run, whether it stays stable and how well it
tracks the force reference (the true force, not the measured one).

Rows are plain data (``robustness.json``); :func:`table` prints them, :func:`plot` draws the
tracking error of every scenario under every fault, unstable runs marked.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich.markup import escape
from rich.table import Table

from ddarm.batch.jobs import Backend, check_workers, collect_rows
from ddarm.batch.sweep import run_point
from ddarm.scenario import load_scenario
from ddarm.viz.robustness_plots import robustness_figure

if TYPE_CHECKING:
    from ddarm.scenario import ResolvedScenario


@dataclass(frozen=True)
class Fault:
    """One fault of the suite: its ``[faults]`` key, its moderate and severe values and how
    to show them. ``per_duration``: the value is spread over the run (a drift reaching it at
    the end: ``value`` is the total change, the key gets ``value / duration_s``)."""

    name: str
    key: str
    levels: tuple[float, float]
    unit: str
    per_duration: bool = False

    def value(self, level: int, duration_s: float) -> float:
        v = self.levels[level]
        return round(v / duration_s, 9) if self.per_duration else v

    def label(self, level: int) -> str:
        v = self.levels[level]
        if self.per_duration:
            return f"{self.name} x{1 + v:g} by the end"
        return f"{self.name} {v:g}{self.unit}"


#: The fault suite: each fault at a moderate and a severe value.
SUITE: tuple[Fault, ...] = (
    Fault("force dropout", "force_dropout_p", (0.3, 0.8), " of samples"),
    Fault("force latency", "force_latency_ms", (5.0, 20.0), " ms"),
    Fault("force bias", "force_bias_N", (1.0, 3.0), " N"),
    Fault("force drift", "force_drift_N_per_s", (0.2, 1.0), " N/s"),
    Fault("force noise", "force_noise_scale", (10.0, 50.0), "x"),
    Fault("sensor calibration", "force_calibration", (1.1, 1.5), "x"),
    Fault("resolvers", "resolver_bits", (12, 10), " bits"),
    Fault("torque ripple", "torque_ripple", (0.05, 0.2), ""),
    Fault("torque saturation", "torque_limit_scale", (0.5, 0.1), " of the limit"),
    Fault("model inertia", "model_inertia_error", (0.2, 0.5), " error"),
    Fault("model tool mass", "model_tool_mass_error_kg", (0.25, 1.0), " kg"),
    Fault(
        "environment stiffening",
        "environment_stiffness_drift_per_s",
        (1.0, 4.0),
        " x k0",
        per_duration=True,
    ),
)
LEVELS = ("moderate", "severe")


def points(duration_s: float) -> list[dict[str, Any]]:
    """The suite's runs: the baseline (no fault) first, then each fault at each level; each
    a dict of ``fault``, ``level``, ``label`` and its ``overrides`` (key → value)."""
    out: list[dict[str, Any]] = [
        {"fault": "none", "level": "-", "label": "no fault", "key": None, "value": None}
    ]
    for f in SUITE:
        for i, level in enumerate(LEVELS):
            out.append(
                {
                    "fault": f.name,
                    "level": level,
                    "label": f.label(i),
                    "key": f"faults.{f.key}",
                    "value": f.value(i, duration_s),
                }
            )
    return out


#: the metrics a row keeps
METRICS = (
    "stable", "contact_losses", "force_rms_error_true_N", "steady_force_true_N",
    "steady_force_ref_N", "peak_force_true_N",
)  # fmt: skip


def _run(resolved: ResolvedScenario, scenario: str, point: dict[str, Any]) -> dict[str, Any]:
    grid = {} if point["key"] is None else {point["key"]: point["value"]}
    row = run_point(resolved, grid)
    out = {k: v for k, v in point.items()}
    out.update(scenario=scenario, status=row["status"], law=row["law"])
    out.update({k: row.get(k) for k in METRICS})
    if row["status"] != "ok":
        out["stable"] = False
    return out


def run(
    scenarios: Sequence[str],
    overrides: Sequence[str] = (),
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    backend: Backend | None = None,
) -> list[dict[str, Any]]:
    """Run the suite for each scenario (on the ``backend``: local processes by default);
    rows in order (scenario, then :func:`points`). Every
    scenario is validated with every fault before any runs (bad input fails fast)."""

    if backend is not None:
        backend.check()
    jobs: list[tuple[str, dict[str, Any]]] = []
    resolved: list[ResolvedScenario] = []
    for sc in scenarios:
        duration = load_scenario(sc, list(overrides)).scenario.duration_s
        for p in points(duration):
            extra = [] if p["key"] is None else [f"{p['key']}={p['value']}"]
            resolved.append(load_scenario(sc, [*overrides, *extra]))
            jobs.append((sc, p))

    def failed(i: int, why: str, kind: str) -> dict[str, Any]:
        sc, p = jobs[i]
        keep = dict.fromkeys(METRICS, None)
        return {**p, "scenario": sc, "status": "failed", "law": None, **keep,
                "stable": False, "error": why, "error_kind": kind}  # fmt: skip

    on_cluster = backend is not None and backend.kind != "local"
    n_workers: int | None = None  # a cluster's default: its own CPUs
    if workers is not None or not on_cluster:
        n_workers = max(1, min(check_workers(workers), len(jobs)))
    return collect_rows({i: (_run, (resolved[i], sc, p)) for i, (sc, p) in enumerate(jobs)},
                        failed, n_workers, progress, backend)  # fmt: skip


def cell(row: dict[str, Any]) -> str:
    """One run as a table cell: its true-force RMS error, or why it has none."""
    if row["status"] != "ok":
        return "failed"
    err = row["force_rms_error_true_N"]
    shown = "-" if err is None else f"{err:.3g} N"
    return shown if row["stable"] else f"{shown} unstable"


def grouped(rows: Sequence[dict[str, Any]]) -> tuple[list[str], list[tuple[str, list[dict]]]]:
    """(scenarios, [(label, [row per scenario])]) in the suite's order."""
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    by_label: dict[str, dict[str, dict[str, Any]]] = {}
    for r in rows:
        by_label.setdefault(r["label"], {})[r["scenario"]] = r
    return scenarios, [(lab, [d[s] for s in scenarios]) for lab, d in by_label.items()]


def table(rows: Sequence[dict[str, Any]]) -> Any:
    """A rich table: one line per fault level, one column per scenario (its law)."""

    scenarios, groups = grouped(rows)
    laws = {r["scenario"]: r["law"] for r in rows}
    t = Table(title="robustness: true-force RMS error once force control is engaged")
    t.add_column("fault", overflow="fold")
    for sc in scenarios:  # names as written, not rich markup
        t.add_column(escape(f"{laws[sc]}\n{sc}"), justify="right", overflow="fold")
    for label, per in groups:
        t.add_row(escape(label), *(cell(r) for r in per))
    return t


def summary_line(rows: Sequence[dict[str, Any]]) -> list[str]:
    """Per scenario: how many of its faulted runs stay stable."""
    scenarios, _ = grouped(rows)
    out = []
    for sc in scenarios:
        faulted = [r for r in rows if r["scenario"] == sc and r["key"] is not None]
        ok = sum(bool(r["stable"]) for r in faulted)
        out.append(f"{sc}: stable under {ok} of {len(faulted)} faulted runs")
    return out


def plot(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """Horizontal bars of the true-force RMS error, a group per fault level and a bar per
    scenario; an unstable or failed run is hatched and marked
    (:func:`ddarm.viz.robustness_plots.robustness_figure`)."""
    scenarios, groups = grouped(rows)
    return robustness_figure(scenarios, groups, path)
