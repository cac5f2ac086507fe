"""Motion along contact-rendered surfaces against the press (``make bench``, issue 27).

Each case's full loop (``loop.run``'s tick loop, ``wall_time_s``) per simulated second, over
the press's (``press_soft``, the slide-joint soft surface through the tick compiled whole):
target <= 1.5 for every contact scenario. The runs alternate, each the best of ``REPEATS``.
Beside it, the case's bare physics (``mj_step`` replaying its torques, as ``bench_loop.py``)
over the press's, to show what the contact's physics costs (the elliptic cone's friction
rows, an explicit pair) and what the loop does (the surface-following law runs the general
tick: its normal estimate and projected selection are Python).

Also: the physics step friction and the step edge need. Each of contact_slide and
contact_step is run at the packaged 1/3000 s and at 1/6000 and 1/12 000 s: the sliding
metrics move by less than their tolerances between 1/3000 and 1/12 000 s (printed), and the
cost of a finer step is its ratio.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from ddarm.run import loop
from ddarm.scenario import load_scenario

REPEATS = 7
PRESS = ("press_soft", ["duration_s=5"])
CASES = (
    ("contact_slide", []),
    ("contact_slide_compensated", []),
    ("contact_incline", []),
    ("contact_contour_cylinder", []),
    ("contact_step", []),
    ("contact_fast_approach", []),
)
TARGET = 1.5
STEPS = (1 / 3000, 1 / 6000, 1 / 12000)


def _per_second(name: str, sets: list[str]) -> tuple[float, float, str]:
    """(best loop seconds per simulated second, best bare physics per simulated second, the
    tick it took) over REPEATS runs."""
    # warm up, long enough that the tick compiled whole compiles its kernels (and caches them)
    loop.run(loop.build(load_scenario(name, [*sets, "duration_s=5.0"])))
    full, bare, path = [], [], ""
    for _ in range(REPEATS):
        sim = loop.build(load_scenario(name, sets))
        log = loop.run(sim)
        full.append(log.wall_time_s / log.sim_time_s)
        path = sim.tick_path or ""
        replay = loop.build(load_scenario(name, sets))
        m, d = replay.plant.model, replay.plant.data
        t0 = time.perf_counter()
        for tau in log.arrays["tau_Nm"]:
            d.ctrl[:] = tau
            mujoco.mj_step(m, d, nstep=replay.substeps)
        bare.append((time.perf_counter() - t0) / log.sim_time_s)
    return min(full), min(bare), path


def speed() -> None:
    press_full, press_bare, _ = _per_second(*PRESS)
    print(f"press_soft: loop {1e3 * press_full:.1f} ms, bare physics {1e3 * press_bare:.1f} ms "
          "per simulated second")  # fmt: skip
    for name, sets in CASES:
        full, bare, path = _per_second(name, sets)
        print(
            f"  {name:26s} loop {full / press_full:.2f} x the press's (target <= {TARGET}),"
            f" physics {bare / press_bare:.2f} x; {path} tick"
        )


def steps() -> None:
    for name in ("contact_slide", "contact_step"):
        print(f"{name} at finer physics steps:")
        for dt in STEPS:
            t0 = time.perf_counter()
            log = loop.run(loop.build(load_scenario(name, [f"plant.timestep_s={dt!r}"])))
            wall = time.perf_counter() - t0
            m = log.metrics["sliding"]
            shown = ", ".join(
                f"{k} {v:.4g}" for k, v in m.items() if isinstance(v, float) and np.isfinite(v)
            )
            print(f"  h = 1/{1 / dt:.0f} s ({wall:.2f} s): {shown}")


def main() -> None:
    speed()
    steps()


if __name__ == "__main__":
    main()
