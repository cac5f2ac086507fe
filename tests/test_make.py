"""The README's quick start: what `make demo` runs and prints (dry run, no side effects)."""

from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_demo_writes_a_recording_and_says_how_to_open_it():
    out = subprocess.run(
        ["make", "-n", "-W", ".venv/.installed", "demo"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "ddarm run scenarios/full_task.toml" in out and "--rrd out/demo/recording.rrd" in out
    for line in ("Recording: out/demo/recording.rrd", "Figures:", "Summary:", "ddarm view"):
        assert line in out
