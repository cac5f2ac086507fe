"""Checkpoints of long runs (issue 13, part 3): a run longer than a chunk writes its columns
and its recording chunk by chunk; after a ``kill -9`` every chunk but the one in progress
survives, whole and readable, and ``ddarm recover`` turns them into the run's outputs."""

from __future__ import annotations

import json
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ddarm.cli.app import app
from ddarm.results import checkpoint
from ddarm.results.runlog import ARRAYS, RunLog
from ddarm.run import checkpointing, loop
from ddarm.scenario import load_scenario

RERUN = str(Path(sys.executable).parent / "rerun")
DURATION_S = 12.0
CHUNK_S = 1.0


@pytest.fixture(scope="module")
def reference() -> RunLog:
    """The uninterrupted run the killed ones are compared with (runs are deterministic)."""
    return loop.run(loop.build(load_scenario("press_soft", [f"duration_s={DURATION_S}"])))


def test_chunks_are_called_at_their_boundaries_and_hold_the_logs_columns(reference):
    """``Simulation.run(on_chunk=…)`` hands over contiguous chunks of ``chunk_ticks``; the
    chunk columns are exactly the whole log's rows."""
    sim = loop.build(load_scenario("press_soft", ["duration_s=1.0"]))
    seen: list[tuple[int, int]] = []
    parts: list[dict[str, np.ndarray]] = []

    def on_chunk(k0: int, k1: int) -> None:
        seen.append((k0, k1))
        parts.append(sim.columns(k0, k1))

    log = sim.run(on_chunk=on_chunk, chunk_ticks=70)
    assert seen == [(k, k + 70) for k in range(0, 280, 70)]  # 300 ticks: the last 20 unchunked
    for key in ARRAYS:
        joined = np.concatenate([p[key] for p in parts])
        assert np.array_equal(joined, log.arrays[key][:280]), key
    with pytest.raises(ValueError, match="chunk_ticks"):
        loop.build(load_scenario("press_soft", ["duration_s=0.1"])).run(on_chunk=on_chunk)


def _verify(rrd: Path) -> None:
    out = subprocess.run([RERUN, "rrd", "verify", str(rrd)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr


def _start(cwd: Path) -> subprocess.Popen[bytes]:
    cmd = [
        sys.executable, "-m", "ddarm", "run", "press_soft", "--set", f"duration_s={DURATION_S}",
        "--checkpoint-s", str(CHUNK_S), "--rrd", "out/press_soft/recording.rrd", "--no-plots",
        "--out", "out/press_soft",
    ]  # fmt: skip
    return subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _whole_chunks(folder: Path) -> int:
    return len(list(folder.glob("columns-*.npz")))


@pytest.mark.parametrize("attempt", range(3))
def test_a_killed_run_keeps_every_chunk_but_the_last_and_recovers(tmp_path, reference, attempt):
    """A run killed (SIGKILL) at a random moment after its first chunks: every chunk seen on
    disk before the kill is there, whole; together they are the uninterrupted run's first
    ticks, bit for bit; each recording chunk verifies; ``ddarm recover`` writes the outputs of
    those ticks (status failed, saying so) with a readable recording, and keeps the checkpoint
    until ``--clean``."""
    rng = random.Random(attempt)
    proc = _start(tmp_path)
    folder = tmp_path / "out" / "press_soft.checkpoint"
    target = rng.randint(1, 4)
    t0 = time.monotonic()
    while _whole_chunks(folder) < target and proc.poll() is None:
        assert time.monotonic() - t0 < 120, "no checkpoint was written"
        time.sleep(0.01)
    time.sleep(rng.uniform(0.0, 0.3))  # inside a chunk's run or its write
    seen = _whole_chunks(folder)
    proc.send_signal(signal.SIGKILL)
    proc.wait()

    cp = checkpoint.read(folder)
    chunk = round(CHUNK_S * 300)
    assert cp.ticks >= seen * chunk  # the loss bound: only the chunk in progress is lost
    assert cp.ticks % chunk == 0 and cp.ticks < round(DURATION_S * 300)
    for key in ARRAYS:
        assert np.array_equal(cp.arrays[key], reference.arrays[key][: cp.ticks]), key
    # a recording follows its columns, spanning at least RECORDING_MIN_S (3 chunks here)
    assert len(cp.recordings) >= cp.ticks // chunk // 3 - 1
    for rrd in cp.recordings:
        _verify(rrd)
    assert not (tmp_path / "out" / "press_soft").exists()  # nothing half written in place

    again = subprocess.run(
        [sys.executable, "-m", "ddarm", "run", "press_soft", "--set", "duration_s=12",
         "--out", "out/press_soft"],
        cwd=tmp_path, capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert again.returncode == 2 and "ddarm recover" in again.stderr  # nothing overwritten

    rec = subprocess.run(
        [sys.executable, "-m", "ddarm", "recover", str(folder), "--json"],
        cwd=tmp_path, capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert rec.returncode == 0, rec.stderr
    summary = json.loads(rec.stdout)
    assert summary["status"] == "failed"
    assert f"recovered {cp.ticks} of {round(DURATION_S * 300)} ticks" in summary["error"]
    saved = RunLog.load(tmp_path / "out" / "press_soft")
    assert np.array_equal(saved.arrays["force_meas_N"], cp.arrays["force_meas_N"])
    _verify(tmp_path / "out" / "press_soft" / "recording.rrd")
    assert checkpoint.read(folder).ticks == cp.ticks  # never deleted unasked
    rec = subprocess.run(
        [sys.executable, "-m", "ddarm", "recover", str(folder), "--clean"],
        cwd=tmp_path, capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert rec.returncode == 0 and "removed the checkpoint" in rec.stderr, rec.stderr
    assert not folder.exists()


def test_a_finished_run_leaves_no_checkpoint_and_short_runs_write_none(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    r = runner.invoke(
        app, ["run", "press_soft", "--set", "duration_s=2.5", "--checkpoint-s", "1", "--no-plots",
              "--out", "out/press_soft"],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["press_soft"]
    calls: list[int] = []
    real = checkpointing.Checkpointer.start
    monkeypatch.setattr(
        checkpointing.Checkpointer, "start", lambda self: (calls.append(1), real(self))[1]
    )
    r = runner.invoke(app, ["run", "press_soft", "--set", "duration_s=0.5", "--no-plots"])
    assert r.exit_code == 0 and calls == []  # at most 1 s (MIN_RUN_S): no checkpoint


@pytest.mark.parametrize("value", ["-1", "nan", "inf"])
def test_a_bad_checkpoint_length_exits_2(tmp_path, monkeypatch, value):
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(app, ["run", "press_soft", "--checkpoint-s", value])
    assert r.exit_code == 2 and "--checkpoint-s" in r.output


def test_recover_refuses_a_scenario_that_changed_and_a_folder_that_is_no_checkpoint(tmp_path):
    """Recovery resolves the scenario again as the run was invoked: a scenario changed since
    then is refused (its columns stay where they are), as is a folder without meta.json."""
    sim = loop.build(load_scenario("press_soft", ["duration_s=1.0"]))
    folder = tmp_path / "out" / "x.checkpoint"
    inv = checkpoint.Invocation("press_soft", ("duration_s=1.0",), str(tmp_path), "out/x")
    cp = checkpointing.Checkpointer(folder, sim, 100, inv)
    cp.start()
    sim.run(on_chunk=cp.chunk, chunk_ticks=cp.boundaries)
    cp.close()  # as a kill would: the lock goes with the process
    assert checkpoint.read(folder).ticks == 300
    meta = json.loads((folder / "meta.json").read_text())
    meta["invocation"]["sets"] = ["duration_s=1.0", "seed=99"]
    (folder / "meta.json").write_text(json.dumps(meta))
    r = CliRunner().invoke(app, ["recover", str(folder)])
    assert r.exit_code == 2 and "changed since the run" in r.output
    assert checkpoint.read(folder).ticks == 300  # kept
    r = CliRunner().invoke(app, ["recover", str(tmp_path)])
    assert r.exit_code == 2 and "not a checkpoint folder" in r.output


def test_a_stale_checkpoint_blocks_every_run_and_recover_never_replaces_a_newer_result(
    tmp_path, monkeypatch
):
    """While a killed run's checkpoint is there, no run writes into its folder, checkpointing
    or not (a later recovery would replace it); and a result newer than the checkpoint, one
    written with the API, is never replaced by a recovery: recover into another folder."""
    monkeypatch.chdir(tmp_path)
    sim = loop.build(load_scenario("press_soft", ["duration_s=1.0"]))
    folder = tmp_path / "out" / "press_soft.checkpoint"
    inv = checkpoint.Invocation("press_soft", ("duration_s=1.0",), str(tmp_path), "out/press_soft")
    cp = checkpointing.Checkpointer(folder, sim, 150, inv)
    cp.start()
    log = sim.run(on_chunk=cp.chunk, chunk_ticks=cp.boundaries)
    cp.close()  # as a kill would: the lock goes with the process
    runner = CliRunner()
    for extra in ([], ["--checkpoint-s", "0"]):
        r = runner.invoke(
            app, ["run", "press_soft", "--set", "duration_s=0.2", "--out", "out/press_soft", *extra]
        )
        assert r.exit_code == 2 and "ddarm recover" in r.output, r.output
    time.sleep(0.05)
    log.save(tmp_path / "out" / "press_soft")  # a newer, complete result
    r = runner.invoke(app, ["recover", str(folder)])
    assert r.exit_code == 2 and "newer than the checkpoint" in r.output
    assert RunLog.load(tmp_path / "out" / "press_soft").ok
    r = runner.invoke(app, ["recover", str(folder), "--out", str(tmp_path / "elsewhere")])
    assert r.exit_code == 0, r.output
    assert RunLog.load(tmp_path / "elsewhere").arrays["t_s"].size == 300
