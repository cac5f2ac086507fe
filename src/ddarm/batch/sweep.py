"""Parameter sweeps: a grid of ``--set`` overrides run in parallel worker processes."""

from __future__ import annotations

import hashlib
import itertools
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ddarm.batch.jobs import Backend, Job, Jobs, check_workers, kept_row, run_jobs
from ddarm.batch.rows import UNSTABLE, Results, failed_row, point_key, row_of
from ddarm.core.jsonsafe import dumps
from ddarm.errors import InputError, NonFiniteTorqueError, ScenarioError, SimulationUnstableError
from ddarm.plant import DdarmWarning

if TYPE_CHECKING:
    from ddarm.scenario import ResolvedScenario

#: The most values one grid may have, and the most points a sweep (or map) may have. Each
#: point is resolved in the main process as it is handed out (7 ms: about 70 s over 10 000
#: points, spread over the runs) and is at least one run (0.1-1 s of a core for a second
#: simulated); its row is kept in memory (about 5 kB) and in the results file (about 1 kB).
#: 10 000 points, a 100 x 100 map, finish in hours on a workstation's cores with 50 MB of
#: rows; a million would take days and gigabytes before the table is printed.
MAX_COUNT = 10_000
MAX_POINTS = 10_000


def parse_grid(text: str, flag: str = "--grid") -> tuple[str, list[Any]]:
    """``KEY=START:STOP:COUNT`` (COUNT evenly spaced values, ends included) or
    ``KEY=V1,V2,...`` → (key, values); errors name the option ``flag`` it came from."""
    if "=" not in text:
        raise ScenarioError(flag, [(text, "expected KEY=START:STOP:COUNT or KEY=V1,V2,...")])
    key, spec = (x.strip() for x in text.split("=", 1))
    if not key or not spec:
        raise ScenarioError(flag, [(text, "expected KEY=START:STOP:COUNT or KEY=V1,V2,...")])
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise ScenarioError(
                flag, [(key, f"expected START:STOP:COUNT (three numbers), got {spec!r}")]
            )
        start, stop, count = (p.strip() for p in parts)
        try:
            lo, hi = float(start), float(stop)
        except ValueError:
            raise ScenarioError(
                flag, [(key, f"START and STOP must be numbers, got {start!r} and {stop!r}")]
            ) from None
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise ScenarioError(flag, [(key, f"START and STOP must be finite, got {spec!r}")])
        if not (count.isascii() and count.isdigit()) or not 1 <= int(count) <= MAX_COUNT:
            raise ScenarioError(
                flag,
                [(key, f"COUNT must be a whole number in [1, {MAX_COUNT}], got {count!r}")],
            )
        if int(count) == 1 and lo != hi:
            raise ScenarioError(
                flag, [(key, f"COUNT 1 takes START alone: START = STOP, got {spec!r}")]
            )
        values: list[Any] = [round(float(v), 12) for v in np.linspace(lo, hi, int(count))]
    else:
        values = [_number(v) for v in spec.split(",") if v.strip()]
        bad = [v for v in values if isinstance(v, float) and not np.isfinite(v)]
        if bad:
            raise ScenarioError(flag, [(key, f"values must be finite, got {bad[0]}")])
    if not values:
        raise ScenarioError(flag, [(text, "expected KEY=START:STOP:COUNT or KEY=V1,V2,...")])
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
    """The Cartesian product of the grids, one dict of key → value per point (at most
    :data:`MAX_POINTS`)."""
    keys = [k for k, _ in grids]
    if len(set(keys)) != len(keys):
        raise ScenarioError("--grid", [(k, "given twice") for k in keys if keys.count(k) > 1][:1])
    if not grids:
        return []
    n = int(np.prod([len(v) for _, v in grids]))
    if n > MAX_POINTS:
        raise ScenarioError(
            "--grid", [(", ".join(keys), f"{n} points: at most {MAX_POINTS} in one sweep")]
        )
    return [
        dict(zip(keys, combo, strict=True)) for combo in itertools.product(*(v for _, v in grids))
    ]


def override_text(key: str, value: Any) -> str:
    if isinstance(value, bool):
        return f"{key}={str(value).lower()}"
    return f"{key}={value!r}" if isinstance(value, str) else f"{key}={value}"


#: The arrays a sweep row carries under "_trace" for its figure panel.
TRACE_KEYS = ("t_s", "force_ref_N", "force_meas_N", "mode")


def run_point(
    resolved: ResolvedScenario, point: dict[str, Any], traces: bool = False
) -> dict[str, Any]:
    """Run one grid point, its scenario already resolved with the point's values (in a worker
    process, or on a cluster node: what travels is the resolved scenario, its law by its spec)
    and return its row; with ``traces`` the row also holds the force traces under
    ``"_trace"`` (for the sweep's panel figure)."""
    from ddarm.run import loop  # lazy: defers control, mujoco, numba, pinocchio, scipy

    log = loop.run(loop.build(resolved))
    row = row_of(point, log.summary())
    if log.error is not None:  # the run failed: by going unstable, or otherwise (a law's bug)
        row["error"] = str(log.error)
        unstable = isinstance(log.error, SimulationUnstableError | NonFiniteTorqueError)
        row["error_kind"] = UNSTABLE if unstable else "failed"
    if traces:
        row["_trace"] = {k: log.arrays[k] for k in TRACE_KEYS}
    return row


def resolve_point(scenario: str, overrides: list[str], point: dict[str, Any]) -> ResolvedScenario:
    """``scenario`` with ``overrides`` and then the point's values."""
    from ddarm.scenario import load_scenario  # lazy: defers mujoco, numba, pinocchio

    return load_scenario(scenario, [*overrides, *(override_text(k, v) for k, v in point.items())])


def sweep(
    scenario: str,
    grids: list[tuple[str, list[Any]]],
    overrides: list[str] | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    traces: bool = False,
    results: Path | None = None,
    resume: bool = False,
    fresh: bool = False,
    backend: Backend | None = None,
) -> list[dict[str, Any]]:
    """Run every grid point of ``scenario``; rows come back in grid order, from
    ``workers`` local processes or the ``backend`` (:class:`Backend`: a Ray cluster).

    Before any runs, the first point and each key's lowest, highest and non-numeric values
    are validated, so a bad value fails fast with exit code 2; every point is resolved (and
    hashed) only as its job is handed out, so that the first runs start at once whatever the
    grid's size. A point that still fails to resolve then (a value between two valid ones
    that is not, say) stops the sweep with exit code 2, the rows finished kept. With
    ``results``, each finished row is appended to that JSON Lines file at once
    (:class:`Results`); ``resume`` takes the rows already there for identical points and
    runs the others. An existing file that does not hold this sweep's every point (an
    unfinished or another sweep) is kept unless ``resume`` or ``fresh`` says what to do. A
    point whose worker dies (killed, crashed) is retried once alone; a second death marks
    it failed, and every other row is kept.
    """
    overrides = overrides or []
    if workers is not None:  # at once (None: every core, or a cluster's own CPUs)
        check_workers(workers)
    points = grid_points(grids)
    first = _check_values(scenario, overrides, grids, points)
    start = _sources(first)
    if backend is not None:
        backend.check()
    # each point's scenario hash, filled in as its job is handed out
    hashes: list[str | None] = [None] * len(points)
    if first is not None:
        hashes[0] = first.hash()
    rows: list[dict[str, Any] | None] = [None] * len(points)
    keys = [k for k, _ in grids]
    old: dict[str, dict[str, Any]] = {}  # the file's rows by their point
    store = Results(results) if results is not None else None
    if store is not None:
        back = store.read_back(keys)
        found = back.rows
        old = {point_key({k: r.get(k) for k in keys}, ""): r for r in found}
        wanted = {point_key(p, "") for p in points}
        first_row = old.get(point_key(points[0], "")) if points else None
        if resume:  # the rows of identical points, as they were; a dead worker's run again
            rows = [
                kept_row(old.get(point_key(p, ""))) if i == 0 else None
                for i, p in enumerate(points)
            ]
            if rows and rows[0] is not None and first_row is not None:
                rows[0] = rows[0] if first_row["scenario_hash"] == hashes[0] else None
            said = back.said(store.path)
            if said:
                warnings.warn(said, DdarmWarning, stacklevel=2)
        elif (
            not fresh
            and store.path.is_file()
            and store.path.stat().st_size
            and (
                not found
                or set(old) != wanted
                or (first_row is not None and first_row["scenario_hash"] != hashes[0])
            )
        ):
            what = (
                f"{len(found)} rows of another or an unfinished sweep"
                if found
                else ("no sweep rows (not a results file?)")
            )
            raise InputError(
                f"{store.path}: holds {what}; continue it with --resume, start it again "
                "with --fresh, or write elsewhere with --results"
            )
        store.open(fresh=not resume)
    done = sum(r is not None for r in rows)
    if progress and done:
        progress(done, len(points))

    def record(i: int, row: dict[str, Any]) -> None:
        nonlocal done
        if row.get("resumed"):  # a resumed row: as the file holds it, not appended again
            rows[i] = row
        else:
            row = {**row, "scenario_hash": hashes[i]}
            rows[i] = row
            if store is not None:
                store.append(row)
        done += 1
        if progress:
            progress(done, len(points))

    def fail(i: int, why: str, kind: str) -> None:
        record(i, {**failed_row(points[i], hashes[i] or "", why), "error_kind": kind})

    todo = [i for i, r in enumerate(rows) if r is None]
    try:

        def job(i: int) -> Job:
            resolved = resolve_point(scenario, overrides, points[i]) if i or not first else first
            if _sources(resolved) != start:  # its law or scenario file edited meanwhile
                return _changed, (scenario,)
            hashes[i] = resolved.hash()
            if resume and i:  # this point's row of the file, if it is this very run's
                row = old.get(point_key(points[i], ""))
                if row is not None and row["scenario_hash"] == hashes[i]:
                    kept = kept_row(row)
                    if kept is not None:
                        return _same, (kept,)
            return run_point, (resolved, points[i], traces)

        run_jobs(Jobs(todo, job), workers, record, fail, backend)
    finally:
        if store is not None:
            store.close()
    return [r for r in rows if r is not None]


def _check_values(
    scenario: str, overrides: list[str], grids: list[tuple[str, list[Any]]],
    points: list[dict[str, Any]],
) -> ResolvedScenario | None:  # fmt: skip
    """Resolve the first point and, the other keys at their first values, each key's lowest,
    highest and non-numeric values (an InputError for a bad one); the first point's
    resolved scenario (None: no points)."""
    if not points:
        return None
    first = resolve_point(scenario, overrides, points[0])
    for key, values in grids:
        numbers = [v for v in values if isinstance(v, int | float) and not isinstance(v, bool)]
        others = [v for v in values if v not in numbers]
        ends = [min(numbers), max(numbers)] if numbers else []
        for v in dict.fromkeys([*ends, *others]):  # in order, once each
            if v != points[0][key]:
                resolve_point(scenario, overrides, {**points[0], key: v})
    return first


def _sources(resolved: ResolvedScenario | None) -> Any:
    """What a sweep's points share that a file edited during it changes: the scenario's
    file (its bytes' digest) and the law's provenance (its source's SHA-256)."""

    if resolved is None:
        return None
    path = resolved.source.split(" (with overrides")[0]
    try:
        digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        digest = None
    return digest, dumps(resolved.law.provenance(), sort_keys=True)


def _same(row: dict[str, Any]) -> dict[str, Any]:
    """A resumed row, as it was (its point's run is this very run)."""
    return row


def _changed(scenario: str) -> dict[str, Any]:
    raise InputError(
        f"{scenario}: the scenario, a file it names or its law's source changed since the sweep "
        "started; its rows would not be the sweep's (run it again, or --resume)"
    )
