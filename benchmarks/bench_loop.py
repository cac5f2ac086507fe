"""Full loop against bare physics on a 10 s press, in one process (``make bench``).

Bare physics: ``mj_step`` with the same model and the same substeps per tick, torques held.
Full loop: sensors, Pinocchio, controller and recording (``ddarm.loop.run``'s tick loop,
the time it reports as ``wall_time_s``). The target is full / bare <= 1.3. The two are timed
alternately, and each reported as the best of ``REPEATS`` runs, so that a busy machine slows
both alike; the median of the per-pair ratios is printed too.

Also printed, outside the target: the whole ``loop.run`` call, which adds the reference
schedule before the ticks and the log's post-processing after them (true tool motion from
the recorded states, metrics).
"""

from __future__ import annotations

import statistics
import time

import mujoco

from ddarm import loop
from ddarm.scenario import load_scenario

REPEATS = 15
DURATION_S = 10.0


def bare_physics(sim: loop.Simulation) -> float:
    m, d = sim.plant.model, sim.plant.data
    d.ctrl[:] = 0.0
    d.ctrl[2] = 15.3 - 20.0  # gravity compensation minus the press, held
    t0 = time.perf_counter()
    for _ in range(sim.n_ticks):
        mujoco.mj_step(m, d, nstep=sim.substeps)
    return time.perf_counter() - t0


def main() -> None:
    over = [f"duration_s={DURATION_S}"]
    loop.run(loop.build(load_scenario("press_soft", ["duration_s=0.1"])))  # compile, warm up
    bare_times, full_times, whole_times = [], [], []
    for _ in range(REPEATS):
        bare_times.append(bare_physics(loop.build(load_scenario("press_soft", over))))
        sim = loop.build(load_scenario("press_soft", over))
        t0 = time.perf_counter()
        full_times.append(loop.run(sim).wall_time_s)
        whole_times.append(time.perf_counter() - t0)
    bare, full, whole = min(bare_times), min(full_times), min(whole_times)
    ratios = [f / b for f, b in zip(full_times, bare_times, strict=True)]
    print(f"press_soft, {DURATION_S:.0f} s simulated, {REPEATS} alternating runs")
    print(f"  bare physics : best {bare:.3f} s  (real-time factor {DURATION_S / bare:.1f})")
    print(f"  full loop    : best {full:.3f} s  (real-time factor {DURATION_S / full:.1f})")
    print(
        f"  ratio full / bare: of bests {full / bare:.2f}, median {statistics.median(ratios):.2f}"
        "  (target <= 1.3)"
    )
    print(
        f"  whole loop.run call, schedule and post-processing included: best {whole:.3f} s"
        f"  ({whole / bare:.2f} x bare)"
    )


if __name__ == "__main__":
    main()
