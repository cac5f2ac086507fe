"""Peg-in-hole's speed (``make bench``, issue 28): a run's real-time factor at the packaged
1/3000 s step and at finer ones, against the press's loop in the same run, and the wall time of a
20-point insertion batch on 2 workers (target: under 2 minutes).

- ``assembly_peg_in_hole`` (1.5 s) and ``assembly_peg_tilted`` (2 s): the loop's seconds per
  simulated second over ``press_soft``'s (the hole's 145 contact pairs and the general tick the
  torque channels take), best of ``REPEATS``;
- the tilted peg at 1/3000, 1/6000 and 1/12000 s: its outcome and depth at each, and the cost;
- the batch: ``assembly_peg_in_hole`` from 20 seeded misalignments within 2 mm, 1 s each (as
  ``ddarm reproduce assembly`` runs it), on 2 local workers, fresh worker processes included.
"""

from __future__ import annotations

import time

from ddarm.batch.insertion import misalignments, run_batch
from ddarm.run import loop
from ddarm.scenario import load_scenario

REPEATS = 3
PRESS = ("press_soft", ["duration_s=5"])
CASES = (("assembly_peg_in_hole", []), ("assembly_peg_tilted", []))
STEPS = (1 / 3000, 1 / 6000, 1 / 12000)
BATCH_TARGET_S = 120.0


def _per_second(name: str, sets: list[str]) -> float:
    loop.run(loop.build(load_scenario(name, sets)))  # warm: the kernels compiled and cached
    best = []
    for _ in range(REPEATS):
        log = loop.run(loop.build(load_scenario(name, sets)))
        best.append(log.wall_time_s / log.sim_time_s)
    return min(best)


def main() -> None:
    press = _per_second(*PRESS)
    print(f"press_soft: loop {1e3 * press:.1f} ms per simulated second")
    for name, sets in CASES:
        per = _per_second(name, sets)
        print(f"  {name:22s} loop {per / press:.2f} x the press's, real-time factor {1 / per:.2f}")
    print("assembly_peg_tilted (5000 N/m: the jam) at finer physics steps:")
    for dt in STEPS:
        log = loop.run(loop.build(load_scenario(
            "assembly_peg_tilted", ["controller.gains.lateral_kp_N_per_m=5000",
                                    f"plant.timestep_s={dt!r}"])))  # fmt: skip
        m = log.metrics["insertion"]
        print(f"  h = 1/{1 / dt:.0f} s: {m['outcome']} at {1e3 * m['depth_m']:.2f} mm, real-time "
              f"factor {log.sim_time_s / log.wall_time_s:.2f}")  # fmt: skip
    points = misalignments(20, 0.0, 0.002, 28)
    t0 = time.perf_counter()
    batch = run_batch("assembly_peg_in_hole", points, ["duration_s=1.0"], workers=2)
    wall = time.perf_counter() - t0
    print(f"20-point insertion batch on 2 workers: {wall:.1f} s (target < {BATCH_TARGET_S:.0f} s), "
          f"{batch.success_rate:.0%} inserted")  # fmt: skip


if __name__ == "__main__":
    main()
