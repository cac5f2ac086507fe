"""The job runner that sweeps, maps and robustness studies share: jobs (a function and its
arguments) run on a backend (local worker processes, or a Ray cluster), each result or
failure handed back as it comes; a worker that dies costs its job a retry, not the run."""

from __future__ import annotations

import os
import pickle
from collections.abc import Callable, Iterator, Mapping
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any

from ddarm.batch import cluster
from ddarm.batch.cluster import call_job
from ddarm.errors import InputError


def check_workers(workers: int | None) -> int:
    """``workers`` as a count: None is every core; fewer than 1 is bad input."""
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"--workers {workers}: must be a whole number of processes, at least 1")
    return workers


#: The error_kind of a point whose worker process died twice: --resume runs it again.
WORKER_DIED = "worker_died"


def kept_row(row: dict[str, Any] | None) -> dict[str, Any] | None:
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
    one), see :mod:`ddarm.batch.cluster`."""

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


def collect_rows(
    jobs: Mapping[int, Job],
    failed_row: Callable[[int, str, str], dict[str, Any]],
    workers: int | None,
    progress: Callable[[int, int], None] | None = None,
    backend: Backend | None = None,
) -> list[dict[str, Any]]:
    """:func:`run_jobs`'s rows in the jobs' order: a job's own, or, where it failed,
    ``failed_row(index, why, kind)``; ``progress(done, total)`` after each."""
    rows: dict[int, dict[str, Any]] = {}

    def record(i: int, row: dict[str, Any]) -> None:
        rows[i] = row
        if progress:
            progress(len(rows), len(jobs))

    run_jobs(jobs, workers, record, lambda i, why, kind: record(i, failed_row(i, why, kind)),
             backend)  # fmt: skip
    return [rows[i] for i in jobs if i in rows]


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
