"""Tune the insertion law's lateral stiffness by a seeded cross-entropy search.

    python examples/tune_insertion.py [--quick]

The task: a peg tilted 1° on a 20 N·m/rad wrist (``assembly_peg_tilted``) and misaligned up to
1.5 mm within the chamfer, drawn from a seed. Each candidate stiffness K is scored by its success
rate over the same ten misalignments; the search keeps the best third of each generation and
draws the next from a normal distribution in log10 K fitted to them. It starts where a
position-controlled arm would be, about 5000 N/m, which jams about half the time, and moves down
toward the compliance Whitney's conditions ask for. It prints each generation and the success
rate the best stiffness reaches over 20 fresh misalignments (measured: 152 N/m, 100 %, against
55 % at 5000 N/m; about 3 minutes on 2 cores; ``--quick``: a smaller search, for a test).

No learning library is needed: the search is a dozen lines of numpy, and each score is a batch of
insertions run on all cores (``ddarm.batch.insertion``).
"""

from __future__ import annotations

import sys
import time

import numpy as np

from ddarm.batch.insertion import misalignments, run_batch

SCENARIO = "assembly_peg_tilted"
SETS = ["duration_s=1.6"]  # long enough to be in (1.3 s) or jammed


def score(stiffness_N_per_m: float, points: list[tuple[float, float]]) -> float:
    """The share of the points a stiffness puts in."""
    sets = [*SETS, f"controller.gains.lateral_kp_N_per_m={stiffness_N_per_m}"]
    return run_batch(SCENARIO, points, sets).success_rate


def main(quick: bool = False) -> dict[str, float]:
    rng = np.random.default_rng(2026)
    generations, population, per_candidate = (1, 2, 2) if quick else (3, 6, 10)
    elite = max(1, population // 3)
    points = misalignments(per_candidate, 0.0, 0.0015, seed=5)
    mean, sigma = np.log10(5000.0), 0.8  # log10 K [N/m]
    start = time.perf_counter()
    best = (-1.0, 0.0)  # (success rate, K)
    for g in range(generations):
        ks = 10 ** np.clip(rng.normal(mean, sigma, population), 1.0, 4.3)
        scored = sorted(((score(float(k), points), float(k)) for k in ks), key=lambda s: -s[0])
        top = scored[:elite]  # ties keep their draw's order: no gain is preferred but by success
        mean = float(np.mean([np.log10(k) for _, k in top]))
        sigma = max(float(np.std([np.log10(k) for _, k in top])), 0.25)  # keep exploring
        if top[0][0] > best[0]:
            best = top[0]
        print(
            f"generation {g + 1}: best K {top[0][1]:7.0f} N/m, success {top[0][0]:.0%}; next "
            f"mean {10**mean:7.0f} N/m ({time.perf_counter() - start:.0f} s)",
            flush=True,
        )
    fresh = misalignments(2 if quick else 20, 0.0, 0.0015, seed=6)
    rate, start_rate = score(best[1], fresh), score(5000.0, fresh)
    print(
        f"\nK = {best[1]:.0f} N/m: {rate:.0%} of {len(fresh)} fresh misalignments in; the start, "
        f"5000 N/m: {start_rate:.0%}; {time.perf_counter() - start:.0f} s in all"
    )
    return {"stiffness_N_per_m": best[1], "success_rate": rate, "start_success_rate": start_rate}


if __name__ == "__main__":
    main(quick="--quick" in sys.argv[1:])
