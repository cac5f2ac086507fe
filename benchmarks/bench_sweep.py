"""A sweep's speed on the backends (``make bench``): a 16-point sweep on this machine's two
cores, serial (one process) against the local process pool and against a Ray cluster (a
local two-CPU head, :func:`ddarm.batch.cluster.local_head`). Target: both at least 1.8x faster than
serial. Each Ray sweep is a new Ray job, whose workers import ddarm on their first task, as a
user's sweep does; then the same from one connection (a script's several sweeps), its
workers warm. Best of ``ROUNDS``, the three alternating (this machine's speed drifts by
tens of per cent between minutes).

The ceiling printed beside them is what two workers can gain on this machine at all: one point
alone against two at once (two simulations side by side each run slower here). Then Ray's
per-point overhead on a 3 s run: a point run in this process against the same
point as one task on a warm worker (the resolved scenario pickled there and the row back).
Medians of ``REPEATS``.
"""

from __future__ import annotations

import pickle
import statistics
import time

from ddarm.batch.cluster import connected, local_head
from ddarm.batch.jobs import Backend
from ddarm.batch.sweep import run_point, sweep
from ddarm.scenario import load_scenario

SCENARIO = "ch6_fig6_2_integral"
GRID = [("controller.gains.k_fi", [round(5.0 + i, 6) for i in range(16)])]
SETS = ["duration_s=20"]
ROUNDS = 3
REPEATS = 7


def _timed(**kw: object) -> tuple[float, list[dict]]:
    t0 = time.perf_counter()
    rows = sweep(SCENARIO, GRID, SETS, **kw)  # type: ignore[arg-type]
    return time.perf_counter() - t0, rows


def main() -> None:
    sweep(SCENARIO, [(GRID[0][0], [15.0])], ["duration_s=0.5"], workers=1)  # compiled, cached
    times: dict[str, list[float]] = {"serial": [], "local pool": [], "ray": []}
    same = True
    with local_head(num_cpus=2) as address:
        ray = Backend("ray", address)
        for _ in range(ROUNDS):  # alternating, so that the machine's drift hits all three
            for name, kw in (("serial", {"workers": 1}), ("local pool", {"workers": 2}),
                             ("ray", {"backend": ray})):  # fmt: skip
                t, rows = _timed(**kw)
                times[name].append(t)
                if name == "serial":
                    base = rows
                same = same and rows == base
        with connected(address):  # one connection for several sweeps (from Python): warm
            warm = [_timed(backend=ray)[0] for _ in range(ROUNDS + 1)][1:]
        overhead = _overhead(address)
    print(f"16-point sweep of {SCENARIO} ({SETS[0]}), 2 cores, best of {ROUNDS}; "
          f"rows identical on every backend: {same}")  # fmt: skip
    serial = min(times["serial"])
    print(f"  serial        {serial:6.2f} s")
    alone, pair = _ceiling()
    print(
        f"  ceiling       {2 * alone / pair:.2f}: on this machine a point takes {alone:.3f} s "
        f"alone, {pair:.3f} s with another beside it (the cores share what runs them)"
    )
    times["ray, warm"] = warm
    for name, what in (("local pool", ""), ("ray", ", a fresh Ray job each (the command line)"),
                       ("ray, warm", ", one Ray job, its workers already started")):  # fmt: skip
        t = min(times[name])
        print(f"  {name:12}  {t:6.2f} s   speed-up {serial / t:.2f} (target >= 1.8){what}")
    here, there = overhead
    print(
        f"Ray per-point overhead on a 3 s run: {1e3 * (there - here):.0f} ms "
        f"({here:.3f} s in this process, {there:.3f} s as a task on a warm worker; medians of "
        f"{REPEATS})"
    )


def _ceiling() -> tuple[float, float]:
    """The most any two-worker backend can gain here: one point alone against two at once
    (forked workers, no sweep around them). Medians of ``REPEATS``."""
    from concurrent.futures import ProcessPoolExecutor

    rs = load_scenario(SCENARIO, SETS)
    alone, pair = [], []
    with ProcessPoolExecutor(2) as pool:
        list(pool.map(run_point, [rs, rs], [{}, {}]))  # both workers warm
        for _ in range(REPEATS):
            t0 = time.perf_counter()
            pool.submit(run_point, rs, {}).result()
            alone.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            list(pool.map(run_point, [rs, rs], [{}, {}]))
            pair.append(time.perf_counter() - t0)
    return statistics.median(alone), statistics.median(pair)


def _overhead(address: str) -> tuple[float, float]:
    from ddarm.batch.cluster import call_job

    rs = load_scenario(SCENARIO, ["duration_s=3"])
    point = {"duration_s": 3}
    here, there = [], []
    with connected(address) as ray:
        task = ray.remote(num_cpus=1, max_retries=1)(call_job)
        args = pickle.dumps((rs, point))  # as ddarm.batch.cluster.run_jobs sends a job
        ray.get(task.remote(run_point, args))  # a warm worker
        for _ in range(REPEATS):
            t0 = time.perf_counter()
            run_point(rs, point)
            here.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            ray.get(task.remote(run_point, pickle.dumps((rs, point))))
            there.append(time.perf_counter() - t0)
    return statistics.median(here), statistics.median(there)


if __name__ == "__main__":
    main()
