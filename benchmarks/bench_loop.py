"""Full loop against bare physics, in one process (``make bench``).

Bare physics: ``mj_step`` with the same model and the same substeps per tick, torques held.
Full loop: sensors, Pinocchio, controller and recording (``ddarm.loop.run``'s tick loop,
the time it reports as ``wall_time_s``). The target, on the 10 s press, is full / bare <= 1.3.
The two are timed alternately, and each reported as the best of ``REPEATS`` runs, so that a
busy machine slows both alike; the median of the per-pair ratios is printed too.

Also printed, outside the target:
- the whole ``loop.run`` call, which adds the reference schedule before the ticks and the
  log's post-processing after them (true tool motion from the recorded states, metrics);
- the share of ticks whose resolver readings equal the previous tick's, which reuse
  Pinocchio's values instead of calling it (most of a steady press);
- the same press with that reuse switched off (``SensorSuite.reuse_unchanged``): Pinocchio
  called on every tick, as on an arm that moves.
"""

from __future__ import annotations

import statistics
import time

import mujoco
import numpy as np

from ddarm import loop
from ddarm.scenario import load_scenario

REPEATS = 25
CASES = (("press_soft", True), ("press_soft", False))


def bare_physics(sim: loop.Simulation) -> float:
    m, d = sim.plant.model, sim.plant.data
    d.ctrl[:] = 0.0
    d.ctrl[2] = 15.3 - 20.0  # gravity compensation minus the press, held
    t0 = time.perf_counter()
    for _ in range(sim.n_ticks):
        mujoco.mj_step(m, d, nstep=sim.substeps)
    return time.perf_counter() - t0


def compare(name: str, reuse: bool) -> None:
    over = ["duration_s=10"]
    loop.run(loop.build(load_scenario(name, ["duration_s=0.1"])))  # compile, warm up
    bare_times, full_times, whole_times = [], [], []
    for _ in range(REPEATS):
        bare_times.append(bare_physics(loop.build(load_scenario(name, over))))
        sim = loop.build(load_scenario(name, over))
        sim.sensors.reuse_unchanged = reuse
        t0 = time.perf_counter()
        log = loop.run(sim)
        whole_times.append(time.perf_counter() - t0)
        full_times.append(log.wall_time_s)
    bare, full, whole = min(bare_times), min(full_times), min(whole_times)
    ratios = [f / b for f, b in zip(full_times, bare_times, strict=True)]
    q = log.arrays["q_meas"]
    reused = float(np.mean(np.all(q[1:] == q[:-1], axis=1)))
    how = "" if reuse else ", Pinocchio called on every tick"
    print(f"{name}, {log.sim_time_s:.0f} s simulated, {REPEATS} alternating runs{how}")
    print(f"  bare physics : best {bare:.3f} s  (real-time factor {log.sim_time_s / bare:.1f})")
    print(f"  full loop    : best {full:.3f} s  (real-time factor {log.sim_time_s / full:.1f})")
    print(
        f"  ratio full / bare: of bests {full / bare:.2f}, median {statistics.median(ratios):.2f}"
        + ("  (target <= 1.3)" if reuse else "")
    )
    print(
        f"  whole loop.run call, schedule and post-processing included: best {whole:.3f} s"
        f"  ({whole / bare:.2f} x bare)"
    )
    if reuse:
        print(f"  ticks reusing the previous tick's Pinocchio values: {100 * reused:.0f} %")


def main() -> None:
    for name, reuse in CASES:
        compare(name, reuse)


if __name__ == "__main__":
    main()
