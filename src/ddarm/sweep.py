"""Parameter sweeps: a grid of ``--set`` overrides run in parallel worker processes."""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

import numpy as np

from ddarm.errors import ScenarioError


def parse_grid(text: str) -> tuple[str, list[Any]]:
    """``KEY=START:STOP:COUNT`` (COUNT evenly spaced values, ends included) or
    ``KEY=V1,V2,...`` → (key, values)."""
    if "=" not in text:
        raise ScenarioError("--grid", [(text, "expected KEY=START:STOP:COUNT or KEY=V1,V2,...")])
    key, spec = (x.strip() for x in text.split("=", 1))
    try:
        if ":" in spec:
            start, stop, count = spec.split(":")
            n = int(count)
            if n < 1:
                raise ValueError("COUNT must be >= 1")
            values: list[Any] = [
                round(float(v), 12) for v in np.linspace(float(start), float(stop), n)
            ]
        else:
            values = [_number(v) for v in spec.split(",") if v.strip()]
    except ValueError as exc:
        raise ScenarioError(
            "--grid", [(key or text, f"expected START:STOP:COUNT or V1,V2,...: {exc}")]
        ) from None
    if not key or not values:
        raise ScenarioError("--grid", [(text, "expected KEY=START:STOP:COUNT or KEY=V1,V2,...")])
    return key, values


def _number(v: str) -> Any:
    v = v.strip()
    if v in ("true", "false"):
        return v == "true"
    try:
        return int(v)
    except ValueError:
        try:
            return float(v)
        except ValueError:
            return v


def grid_points(grids: list[tuple[str, list[Any]]]) -> list[dict[str, Any]]:
    """The Cartesian product of the grids, one dict of key → value per point."""
    keys = [k for k, _ in grids]
    return [
        dict(zip(keys, combo, strict=True)) for combo in itertools.product(*(v for _, v in grids))
    ]


def _override(key: str, value: Any) -> str:
    if isinstance(value, bool):
        return f"{key}={str(value).lower()}"
    return f"{key}={value!r}" if isinstance(value, str) else f"{key}={value}"


#: The metrics each sweep row carries (all of a run's metrics but the per-segment table).
def _row(point: dict[str, Any], summary: dict[str, Any]) -> dict[str, Any]:
    m = dict(summary["metrics"])
    segments = m.pop("segments", [])
    row = {**point, "status": summary["status"], "law": summary["law"].get("spec"), **m}
    for i, s in enumerate(segments):
        row[f"seg{i}_rms_error_N"] = s["rms_error_N"]
        row[f"seg{i}_steady_error_N"] = s["steady_error_N"]
    return row


#: The arrays a sweep row carries under "_trace" for its figure panel.
TRACE_KEYS = ("t_s", "force_ref_N", "force_meas_N", "mode")


def run_point(
    scenario: str, overrides: list[str], point: dict[str, Any], traces: bool = False
) -> dict[str, Any]:
    """Run one grid point (in a worker process) and return its row; with ``traces`` the row
    also holds the force traces under ``"_trace"`` (for the sweep's panel figure)."""
    from ddarm import loop
    from ddarm.scenario import load_scenario

    rs = load_scenario(scenario, [*overrides, *(_override(k, v) for k, v in point.items())])
    log = loop.run(loop.build(rs))
    row = _row(point, log.summary())
    if traces:
        row["_trace"] = {k: log.arrays[k] for k in TRACE_KEYS}
    return row


def sweep(
    scenario: str,
    grids: list[tuple[str, list[Any]]],
    overrides: list[str] | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    traces: bool = False,
) -> list[dict[str, Any]]:
    """Run every grid point of ``scenario``; rows come back in grid order.

    Every point is validated before any runs, so a bad value fails fast with exit code 2.
    """
    from ddarm.scenario import load_scenario

    overrides = overrides or []
    points = grid_points(grids)
    for p in points:
        load_scenario(scenario, [*overrides, *(_override(k, v) for k, v in p.items())])
    workers = workers or os.cpu_count() or 1
    rows: list[dict[str, Any] | None] = [None] * len(points)
    if workers == 1 or len(points) == 1:
        for i, p in enumerate(points):
            rows[i] = run_point(scenario, overrides, p, traces)
            if progress:
                progress(i + 1, len(points))
    else:
        with ProcessPoolExecutor(max_workers=min(workers, len(points))) as pool:
            futures = {
                pool.submit(run_point, scenario, overrides, p, traces): i
                for i, p in enumerate(points)
            }
            for done, fut in enumerate(as_completed(futures), 1):
                rows[futures[fut]] = fut.result()
                if progress:
                    progress(done, len(points))
    return [r for r in rows if r is not None]
