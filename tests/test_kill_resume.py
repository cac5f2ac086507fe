"""The kill test carried to `sweep --resume` (issue 25, part 8): a sweep killed, its resume
killed too, at random moments, and resumed again, ends with one whole row per point, equal to
an uninterrupted sweep's, and the rows finished before each kill are never lost."""

from __future__ import annotations

import random
import signal
import subprocess
import sys
import time
from pathlib import Path

from ddarm.batch.rows import Results
from ddarm.batch.sweep import parse_grid, sweep

SCENARIO = "ch6_fig6_1_proportional"
GRID = "controller.gains.k_fp=0:0.77:12"
VALUES = parse_grid(GRID)[1]
SAME = ("status", "stable", "contact_losses", "peak_force_true_N", "steady_force_meas_N")
KEY = "controller.gains.k_fp"


def test_killing_a_sweep_and_its_resume_loses_no_row(tmp_path: Path):
    """Kill the sweep after its first rows, then kill two resumes each after one more row
    and at a random moment after it: every row on disk before a kill is still there after
    it, and a last resume completes the grid with rows equal to an uninterrupted sweep's."""
    path = tmp_path / "r.jsonl"
    base = [sys.executable, "-m", "ddarm", "sweep", SCENARIO, "--grid", GRID,
            "--set", "duration_s=3", "--workers", "1", "--no-figures",
            "--results", str(path)]  # fmt: skip
    rng = random.Random(8)
    kept: list[float] = []
    for attempt, extra in enumerate(([], ["--resume"], ["--resume"])):
        proc = subprocess.Popen([*base, *extra], cwd=tmp_path, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)  # fmt: skip
        want = len(kept) + (2 if attempt == 0 else 1)
        t0 = time.monotonic()
        while len(Results(path).read()) < want and proc.poll() is None:
            assert time.monotonic() - t0 < 180, "no row was written"
            time.sleep(0.01)
        time.sleep(rng.uniform(0.0, 0.1))  # inside the next point's run or its append
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        now = [r[KEY] for r in Results(path).read()]
        assert set(kept) <= set(now), (kept, now)  # nothing finished before is lost
        assert len(now) == len(set(now)), now  # no point twice
        kept = now
    assert len(kept) < len(VALUES)
    done = subprocess.run([*base, "--resume"], cwd=tmp_path, capture_output=True, text=True,
                          check=False)  # fmt: skip
    assert done.returncode == 0, done.stderr
    rows = {r[KEY]: r for r in Results(path).read()}
    assert sorted(rows) == VALUES
    full = sweep(SCENARIO, [(KEY, VALUES)], ["duration_s=3"], workers=1)
    for r in full:
        assert {k: rows[r[KEY]][k] for k in SAME} == {k: r[k] for k in SAME}, r[KEY]
