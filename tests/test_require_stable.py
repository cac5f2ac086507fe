"""Instability as an exit code (issue 13): ``--require-stable`` makes a completed run whose
metrics say ``stable = false`` exit 3, naming why; a sweep counts its unstable points."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

DDARM = [sys.executable, "-m", "ddarm"]


def _run(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*DDARM, *args], capture_output=True, text=True, cwd=cwd, timeout=300)


def test_an_unstable_run_exits_3_only_when_asked(tmp_path: Path):
    """P control at K_fp = 5 on the soft surface completes, but bounces (44 contact losses,
    453 N): exit 0 as before, exit 3 with --require-stable, its log written either way; the
    thesis' own gain, with the flag, exits 0."""
    bad = ["ch6_fig6_1_proportional", "--set", "controller.gains.k_fp=5", "--no-plots"]
    r = _run("run", *bad, "--out", "a", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    r = _run("run", *bad, "--out", "b", "--require-stable", cwd=tmp_path)
    assert r.returncode == 3, r.stderr
    assert "not stable" in r.stderr and "44 contact losses (at most 2)" in r.stderr
    assert (tmp_path / "b" / "summary.json").is_file() and (tmp_path / "b" / "run.npz").is_file()
    r = _run("run", "ch6_fig6_1_proportional", "--no-plots", "--out", "c", "--require-stable",
             cwd=tmp_path)  # fmt: skip
    assert r.returncode == 0, r.stderr


def test_a_sweep_counts_its_unstable_points(tmp_path: Path):
    args = ["sweep", "ch6_fig6_1_proportional", "--grid", "controller.gains.k_fp=0.5,5"]
    r = _run(*args, "--no-figures", "--workers", "1", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "1 of 2 points unstable (stable = false): k_fp = 5" in r.stderr
    r = _run(*args, "--no-figures", "--workers", "1", "--require-stable", "--json", cwd=tmp_path)
    assert r.returncode == 3 and r.stdout.startswith("[")  # the rows are still printed
