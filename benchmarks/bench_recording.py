"""Rerun recording's cost: a run's wall time with and without writing its recording
(``make bench``): a 10 s press and the flagship ``full_task``. Target: the recording adds at
most 15 % on the press. (``full_task``'s run is as fast as the press's since issue 12, and
its recording draws an obstacle's meshes too: its ratio is printed without a target.) Best of
``REPEATS`` each, alternating, in one process."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from ddarm.run import loop
from ddarm.scenario import load_scenario
from ddarm.viz.recording import write_recording

REPEATS = 5
SCENARIOS = (("press_soft", ["duration_s=10.0"]), ("full_task", []))


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        for name, sets in SCENARIOS:
            bare, rec = [], []
            for _ in range(REPEATS):
                t0 = time.perf_counter()
                sim = loop.build(load_scenario(name, sets))
                loop.run(sim)
                bare.append(time.perf_counter() - t0)
                t0 = time.perf_counter()
                sim = loop.build(load_scenario(name, sets))
                log = loop.run(sim)
                write_recording(log, sim, Path(tmp) / f"{name}.rrd")
                rec.append(time.perf_counter() - t0)
            b, r = min(bare), min(rec)
            size = (Path(tmp) / f"{name}.rrd").stat().st_size / 1e6
            print(
                f"{name}: run {b:.2f} s, run + recording {r:.2f} s, ratio {r / b:.3f}"
                + (" (target <= 1.15)" if name == "press_soft" else "")
                + f"; recording {size:.1f} MB"
            )


if __name__ == "__main__":
    main()
