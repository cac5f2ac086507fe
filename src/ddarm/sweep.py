"""Parameter sweeps: a grid of ``--set`` overrides run in parallel worker processes."""

from __future__ import annotations

import itertools
import json
import math
import os
import pickle
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, model_validator

from ddarm import outputs
from ddarm.cluster import call_job
from ddarm.errors import InputError, ScenarioError
from ddarm.jsonsafe import dumps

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


def _override(key: str, value: Any) -> str:
    if isinstance(value, bool):
        return f"{key}={str(value).lower()}"
    return f"{key}={value!r}" if isinstance(value, str) else f"{key}={value}"


#: The metrics each sweep row carries (all of a run's metrics but the per-segment table).
def _row(point: dict[str, Any], summary: dict[str, Any]) -> dict[str, Any]:
    m = dict(summary["metrics"])
    segments = m.pop("segments", [])
    row = {**point, "status": summary["status"], "law": summary["law"].get("spec"), **m}
    if summary.get("tool_messages"):  # MuJoCo's warnings at this point, one line
        row["tool_messages"] = summary["tool_messages"]
    for i, s in enumerate(segments):
        row[f"seg{i}_rms_error_N"] = s["rms_error_N"]
        row[f"seg{i}_steady_error_N"] = s["steady_error_N"]
    return row


#: The error_kind of a point whose run went unstable (MuJoCo's bad state, a non-finite
#: torque): a sweep's answer, not its failure (exit 3 only under --require-stable).
UNSTABLE = "unstable"


def failures(rows: list[dict[str, Any]]) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The rows of points that failed (not ``ok``), split into those whose run went unstable
    and the others (a law that raised, a worker that died): (unstable, failed)."""
    bad = [r for r in rows if r.get("status") != "ok"]
    unstable = [r for r in bad if r.get("error_kind") == UNSTABLE]
    return unstable, [r for r in bad if r.get("error_kind") != UNSTABLE]


#: The arrays a sweep row carries under "_trace" for its figure panel.
TRACE_KEYS = ("t_s", "force_ref_N", "force_meas_N", "mode")


def run_point(
    resolved: ResolvedScenario, point: dict[str, Any], traces: bool = False
) -> dict[str, Any]:
    """Run one grid point, its scenario already resolved with the point's values (in a worker
    process, or on a cluster node: what travels is the resolved scenario, its law by its spec)
    and return its row; with ``traces`` the row also holds the force traces under
    ``"_trace"`` (for the sweep's panel figure)."""
    from ddarm import loop
    from ddarm.errors import NonFiniteTorqueError, SimulationUnstableError

    log = loop.run(loop.build(resolved))
    row = _row(point, log.summary())
    if log.error is not None:  # the run failed: by going unstable, or otherwise (a law's bug)
        row["error"] = str(log.error)
        unstable = isinstance(log.error, SimulationUnstableError | NonFiniteTorqueError)
        row["error_kind"] = UNSTABLE if unstable else "failed"
    if traces:
        row["_trace"] = {k: log.arrays[k] for k in TRACE_KEYS}
    return row


def resolve_point(scenario: str, overrides: list[str], point: dict[str, Any]) -> ResolvedScenario:
    """``scenario`` with ``overrides`` and then the point's values."""
    from ddarm.scenario import load_scenario

    return load_scenario(scenario, [*overrides, *(_override(k, v) for k, v in point.items())])


#: A point whose worker process dies is retried once, alone in a fresh worker; a second death
#: marks it failed.
ATTEMPTS = 2


class Row(BaseModel):
    """A row of a results file as ``--resume`` takes it back: its point's values (any type,
    matched against the grid's), its status and stability, its error (a text, or none), and every
    other key, a metric, a finite number or null (``ticks``, ``contact_losses`` and
    ``torque_clamp_ticks`` whole numbers). The grid's keys come in the validation context
    (``point_keys``)."""

    model_config = ConfigDict(extra="allow", strict=True, allow_inf_nan=False)

    scenario_hash: str = Field(pattern=r"^[0-9a-f]{64}$")
    status: Literal["ok", "failed"]
    stable: bool
    law: str | None = None
    error: str | None = None
    error_kind: str | None = None
    tool_messages: list[str] = Field(default_factory=list)
    ticks: int | None = Field(default=None, ge=0)
    contact_losses: int | None = Field(default=None, ge=0)
    torque_clamp_ticks: int | None = Field(default=None, ge=0)

    @model_validator(mode="after")
    def _metrics_are_numbers(self, info: ValidationInfo) -> Row:
        if self.status == "ok" and self.ticks is None:
            raise ValueError("ticks: a finished point's row counts its ticks (missing)")
        points = set((info.context or {}).get("point_keys", ()))
        for k, v in (self.model_extra or {}).items():
            if k in points or v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ValueError(f"{k}: a metric is a finite number or null, got {v!r:.40}")
        return self


@dataclass(frozen=True)
class ReadBack:
    """A results file read back: its valid rows, and the lines dropped, (line number, why)."""

    rows: list[dict[str, Any]]
    dropped: list[tuple[int, str]]

    def said(self, path: Path) -> str | None:
        """The one line that tells of the rows dropped; None if none was."""
        if not self.dropped:
            return None
        why = "; ".join(f"line {n}: {w}" for n, w in self.dropped[:3])
        more = f"; and {len(self.dropped) - 3} more" if len(self.dropped) > 3 else ""
        n = len(self.dropped)
        return (
            f"{path}: {n} row{'s' * (n != 1)} dropped ({why}{more}); a point without a row "
            "runs again"
        )


class Results:
    """A sweep's results file, JSON Lines: one row per finished point, appended and flushed to
    disk as it finishes, so that a killed sweep keeps every row it finished (a row cut by the
    kill is the last line, and is dropped when the file is read). Each row carries its
    point's ``scenario_hash``: ``--resume`` takes a row only for the identical run, and only a
    row that is one (:class:`Row`)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._fh: Any = None

    def read(self) -> list[dict[str, Any]]:
        """The whole, valid rows of the file (none if there is no file)."""
        return self.read_back().rows

    def read_back(self, point_keys: Sequence[str] = ()) -> ReadBack:
        """The file's valid rows (:class:`Row`; ``point_keys``: the grid's keys, whatever
        their values) and the lines dropped with why: not JSON (the last one: cut by a
        kill), not a row, or a row that fails the schema."""
        if not self.path.is_file():
            return ReadBack([], [])
        rows: list[dict[str, Any]] = []
        dropped: list[tuple[int, str]] = []
        try:
            data = self.path.read_bytes()
        except OSError as exc:
            raise InputError(f"{self.path}: cannot read the results ({exc.strerror})") from None
        lines = data.split(b"\n")
        for n, raw in enumerate(lines, 1):
            if not raw.strip():
                continue
            try:
                row = json.loads(raw.decode("utf-8"))
            except (ValueError, RecursionError):
                last = n == len(lines)  # no newline after it: the row a kill cut
                dropped.append((n, "cut short (by a kill)" if last else "not JSON"))
                continue
            if not isinstance(row, dict):
                dropped.append((n, f"not a row (a JSON {type(row).__name__})"))
                continue
            try:
                Row.model_validate(row, context={"point_keys": list(point_keys)})
            except ValidationError as exc:
                e = exc.errors()[0]
                key = ".".join(str(x) for x in e["loc"])
                got = e.get("input")
                shown = "" if isinstance(got, dict | list) else f" (got {got!r:.40})"
                msg = e["msg"].removeprefix("Value error, ")
                dropped.append((n, f"{key}: {msg}{shown}" if key else msg))
                continue
            rows.append(row)
        return ReadBack(rows, dropped)

    def open(self, fresh: bool) -> None:
        """Start the file (``fresh``) or append to it."""
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if not fresh and self.path.is_file():
                with open(self.path, "rb+") as fh:  # a row cut by a kill: end it
                    fh.seek(0, os.SEEK_END)
                    if fh.tell():
                        fh.seek(-1, os.SEEK_END)
                        if fh.read(1) != b"\n":
                            fh.write(b"\n")
            # kept open across appends, closed by close()
            self._fh = open(self.path, "w" if fresh else "a", encoding="utf-8")  # noqa: SIM115
            outputs.own_file(self.path)  # ddarm's to append to, and to start again
        except OSError as exc:
            raise InputError(
                f"{self.path}: cannot write the results there ({exc.strerror})"
            ) from None

    def append(self, row: dict[str, Any]) -> None:
        fh = self._fh
        fh.write(dumps({k: v for k, v in row.items() if k != "_trace"}) + "\n")
        fh.flush()
        os.fsync(fh.fileno())

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def _key(point: dict[str, Any], scenario_hash: str) -> str:
    return dumps({"point": point, "scenario_hash": scenario_hash}, sort_keys=True)


def _failed(point: dict[str, Any], scenario_hash: str, why: str) -> dict[str, Any]:
    return {**point, "status": "failed", "error": why, "scenario_hash": scenario_hash,
            "stable": False}  # fmt: skip


def results_name(prefix: str, scenario: str, grids: list[tuple[str, list[Any]]],
                 overrides: list[str]) -> str:  # fmt: skip
    """A results file's default name, ``<prefix>-<8 hex>.jsonl``: the digest of the sweep
    (scenario, grids, overrides) and of the scenario as it resolves now, so that two
    different sweeps never share a file, the same sweep finds its own again (``--resume``),
    and a scenario file or a ddarm that changed since starts a file of its own instead of
    meeting rows it cannot take."""
    import hashlib
    import warnings

    from ddarm.scenario import load_scenario

    with warnings.catch_warnings():  # said once, where the sweep loads it
        warnings.simplefilter("ignore")
        resolved = load_scenario(scenario, overrides).hash()
    sweep_ = {"scenario": scenario, "grids": grids, "overrides": overrides, "resolved": resolved}
    digest = hashlib.sha256(dumps(sweep_).encode()).hexdigest()[:8]
    return f"{prefix}-{digest}.jsonl"


def check_workers(workers: int | None) -> int:
    """``workers`` as a count: None is every core; fewer than 1 is bad input."""
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers {workers}: must be a whole number of processes, at least 1")
    return workers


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
        old = {_key({k: r.get(k) for k in keys}, ""): r for r in found}
        wanted = {_key(p, "") for p in points}
        first_row = old.get(_key(points[0], "")) if points else None
        if resume:  # the rows of identical points, as they were; a dead worker's run again
            rows = [_kept(old.get(_key(p, ""))) if i == 0 else None for i, p in enumerate(points)]
            if rows and rows[0] is not None and first_row is not None:
                rows[0] = rows[0] if first_row["scenario_hash"] == hashes[0] else None
            said = back.said(store.path)
            if said:
                import warnings

                from ddarm.plant import DdarmWarning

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
        record(i, {**_failed(points[i], hashes[i] or "", why), "error_kind": kind})

    todo = [i for i, r in enumerate(rows) if r is None]
    try:

        def job(i: int) -> Job:
            resolved = resolve_point(scenario, overrides, points[i]) if i or not first else first
            if _sources(resolved) != start:  # its law or scenario file edited meanwhile
                return _changed, (scenario,)
            hashes[i] = resolved.hash()
            if resume and i:  # this point's row of the file, if it is this very run's
                row = old.get(_key(points[i], ""))
                if row is not None and row["scenario_hash"] == hashes[i]:
                    kept = _kept(row)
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
    import hashlib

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


#: The error_kind of a point whose worker process died twice: --resume runs it again.
WORKER_DIED = "worker_died"


def _kept(row: dict[str, Any] | None) -> dict[str, Any] | None:
    """A resumed row, or None to run its point again (its worker died: that may pass)."""
    if row is None or row.get("error_kind") == WORKER_DIED:
        return None
    return {**row, "resumed": True}  # in memory only: the file holds it as it was


#: A job: a function of a worker process and its arguments.
Job = tuple[Callable[..., dict[str, Any]], tuple[Any, ...]]


class Jobs(Mapping[int, Job]):
    """Jobs by index, each made when it is handed out (by ``make``), not all at once."""

    def __init__(self, indices: list[int], make: Callable[[int], Job]) -> None:
        self._indices, self._known, self._make = list(indices), set(indices), make

    def __getitem__(self, i: int) -> Job:
        if i not in self._known:
            raise KeyError(i)
        return self._make(i)

    def __iter__(self) -> Iterator[int]:
        return iter(self._indices)

    def __len__(self) -> int:
        return len(self._indices)


@dataclass(frozen=True)
class Backend:
    """Where the points run: ``local`` worker processes (the default) or the ``ray``
    cluster at ``address`` (``HOST:PORT``; None: the one ``RAY_ADDRESS`` names, or a local
    one), see :mod:`ddarm.cluster`."""

    kind: str = "local"
    address: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in BACKENDS:
            raise InputError(f"--backend {self.kind}: expected one of {', '.join(BACKENDS)}")
        if self.address is not None and self.kind != "ray":
            raise InputError(f"--address {self.address}: only a ray backend has an address")

    def check(self) -> None:
        """Refuse, before anything runs or is written, a cluster that cannot be used: Ray not
        installed, a malformed address or one where nothing answers."""
        if self.kind == "ray":
            from ddarm import cluster

            cluster.check(self.address)


#: The backends a sweep, map or robustness suite can run on.
BACKENDS = ("local", "ray")


def run_jobs(
    jobs: Mapping[int, Job],
    workers: int | None,
    record: Callable[[int, dict[str, Any]], None],
    fail: Callable[[int, str, str], None],
    backend: Backend | None = None,
) -> None:
    """Run the ``jobs`` (index → job), recording each row as it finishes, in ``workers``
    processes (1: in this one, where a job that kills it kills the caller; None: one per
    core), or as tasks on the ``backend``'s cluster (at most ``workers`` in flight there;
    None: twice its CPUs). A job that raises
    is ``fail``-ed ("raised"); one whose worker dies is retried once alone in a fresh worker,
    so that the blame is exact, and a second death fails it (:data:`WORKER_DIED`). The
    sweeps, maps and robustness suites all run through here."""
    if backend is not None and backend.kind == "ray":
        from ddarm import cluster

        cluster.run_jobs(jobs, workers, record, fail, backend.address, WORKER_DIED)
        return
    workers = check_workers(workers)
    if workers == 1:
        for i, (fn, args) in jobs.items():
            try:
                row = fn(*args)
            except Exception as exc:  # a bug in a user's law, say: kept
                fail(i, f"{type(exc).__name__}: {exc}", "raised")
                continue
            record(i, row)
        return
    todo = list(jobs)
    while todo:  # a parallel pass; the jobs a dead worker took, each alone
        died, todo = _run_pool(jobs, todo, workers, record, fail)
        for i in died:
            again, _ = _run_pool(jobs, [i], 1, record, fail)
            if again:
                fail(i, "its worker process died twice (killed, or crashed outside Python)",
                     WORKER_DIED)  # fmt: skip


def _run_pool(
    jobs: Mapping[int, Job],
    todo: list[int],
    workers: int,
    record: Callable[[int, dict[str, Any]], None],
    fail: Callable[[int, str, str], None],
) -> tuple[list[int], list[int]]:
    """Run the jobs ``todo`` in a pool of ``workers`` processes, at most ``workers`` in
    flight (so that a dead worker takes only the jobs in flight with it), recording each
    row as it finishes. Returns (the jobs in flight when a worker died, those not started:
    both to run again)."""
    died: list[int] = []
    queue = list(todo)
    with ProcessPoolExecutor(max_workers=min(workers, len(todo))) as pool:
        flight: dict[Any, int] = {}

        def submit() -> bool:
            while queue and len(flight) < workers:
                i = queue.pop(0)
                fn, args = jobs[i]
                try:  # pickled here, unpickled in the job: a law that cannot be found there
                    # again fails as the job's own error, not as a dead worker
                    flight[pool.submit(call_job, fn, pickle.dumps(args))] = i
                except BrokenProcessPool:
                    queue.insert(0, i)
                    return False
            return True

        alive = submit()
        while flight:
            finished, _ = wait(list(flight), return_when=FIRST_COMPLETED)
            for fut in finished:
                i = flight.pop(fut)
                try:
                    row = fut.result()
                except BrokenProcessPool:
                    died.append(i)
                    alive = False
                    continue
                except Exception as exc:  # a job's own error: kept as a row
                    fail(i, f"{type(exc).__name__}: {exc}", "raised")
                    continue
                record(i, row)
            if alive:
                alive = submit()
        if not alive:
            pool.shutdown(wait=True, cancel_futures=True)
    return sorted(died), queue
