"""Insertion batches: an assembly scenario run from many seeded misalignments at once, its
success rate, insertion times, peak forces and the failures' causes (the assembly claims,
``ddarm reproduce assembly``).

The misalignments are drawn uniformly over an annulus of radii [r_min, r_max] about the hole's
axis (uniform in area: r = √U(r_min², r_max²), θ = U(0, 2π)) from one seed, so that a batch is
the same wherever it runs. Each point is the scenario with ``start.misalignment_m`` set; the
points run on the sweeps' backends (:func:`ddarm.batch.jobs.run_jobs`: local worker processes,
or a Ray cluster).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ddarm.batch.jobs import Backend, check_workers, collect_rows
from ddarm.errors import InputError
from ddarm.run import loop
from ddarm.scenario import ResolvedScenario, load_scenario


def misalignments(
    count: int, r_min_m: float, r_max_m: float, seed: int
) -> list[tuple[float, float]]:
    """``count`` lateral misalignments (x, y) [m], uniform over the annulus r_min ≤ r ≤ r_max."""
    if count < 1:
        raise InputError(f"an insertion batch needs at least one point, got {count}")
    if not 0 <= r_min_m <= r_max_m <= 0.02:
        raise InputError(f"misalignment radii must satisfy 0 ≤ r_min ≤ r_max ≤ 0.02 m, got "
                         f"{r_min_m:g} and {r_max_m:g}")  # fmt: skip
    rng = np.random.default_rng([seed, 0x1A55])
    r = np.sqrt(rng.uniform(r_min_m**2, r_max_m**2, count))
    theta = rng.uniform(0.0, 2.0 * np.pi, count)
    return [(float(round(a * np.cos(b), 9)), float(round(a * np.sin(b), 9)))
            for a, b in zip(r, theta, strict=True)]  # fmt: skip


def _run(resolved: ResolvedScenario, point: tuple[float, float]) -> dict[str, Any]:
    log = loop.run(loop.build(resolved))
    m = log.metrics.get("insertion") or {}
    return {
        "misalignment_m": list(point),
        "status": "ok" if log.ok else "failed",
        "error": None if log.ok else str(log.error),
        **m,
        "wall_s": log.wall_time_s,
        "sim_s": log.sim_time_s,
    }


@dataclass(frozen=True)
class InsertionBatch:
    """A batch's rows (one per misalignment, in order) and what they add up to."""

    rows: list[dict[str, Any]]

    @property
    def success_rate(self) -> float:
        """The share of points inserted."""
        return sum(bool(r.get("inserted")) for r in self.rows) / len(self.rows)

    @property
    def causes(self) -> dict[str, int]:
        """The failures' outcomes, counted (a failed run is ``failed``)."""
        return dict(Counter(r.get("outcome", "failed") if r["status"] == "ok" else "failed"
                            for r in self.rows if not r.get("inserted")))  # fmt: skip

    def stat(self, key: str) -> tuple[float, float] | None:
        """The median and largest ``key`` over the inserted points (None if none was)."""
        values = [r[key] for r in self.rows if r.get("inserted") and r.get(key) is not None]
        return (float(np.median(values)), float(max(values))) if values else None


def run_batch(
    scenario: str,
    points: Sequence[tuple[float, float]],
    overrides: Sequence[str] = (),
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    backend: Backend | None = None,
) -> InsertionBatch:
    """Run ``scenario`` (with ``overrides``) from each misalignment of ``points``; every point
    is validated before any runs."""
    if backend is not None:
        backend.check()
    resolved = [load_scenario(scenario, [*overrides, f"start.misalignment_m=[{x!r}, {y!r}]"])
                for x, y in points]  # fmt: skip

    def failed(i: int, why: str, kind: str) -> dict[str, Any]:
        return {"misalignment_m": list(points[i]), "status": "failed", "error": why,
                "error_kind": kind, "inserted": 0}  # fmt: skip

    n_workers = max(1, min(check_workers(workers), len(points)))
    jobs = {i: (_run, (resolved[i], p)) for i, p in enumerate(points)}
    return InsertionBatch(collect_rows(jobs, failed, n_workers, progress, backend))
