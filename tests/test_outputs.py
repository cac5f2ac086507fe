"""Atomic, consistent outputs (issue 13): a run's folder is put in place whole, so a
``kill -9`` at any instant leaves the previous complete result or the new one, never a mix;
no file of an older run survives; a full disk exits 1 with one line and keeps the previous
result; a bad ``--out`` or ``--rrd`` exits 2 before anything runs."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ddarm.results.runlog import ARRAYS

RUN = [sys.executable, "-m", "ddarm", "run", "press_soft", "--set", "duration_s=0.3"]
FILES = {
    ".ddarm-manifest.json",
    "run.npz",
    "summary.json",
    "plots/force.png",
    "plots/position.png",
    "plots/velocity.png",
}
PNG = b"\x89PNG\r\n\x1a\n"


def _run(out: Path, seed: int, *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*RUN, "--set", f"seed={seed}", "--out", str(out), *extra],
        capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip


def _files(folder: Path) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file()}


def _complete_result(folder: Path, reference: dict[int, np.ndarray]) -> int:
    """The seed of the complete result in ``folder``, after checking it is one: exactly the
    expected files, the summary readable, the npz holding every array, its force trace that
    of the summary's seed (not another run's), the PNGs whole."""
    assert _files(folder) == FILES, _files(folder)
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["status"] == "ok"
    with np.load(folder / "run.npz") as z:
        assert set(z.files) == set(ARRAYS)
        seed = summary["seed"]
        assert np.array_equal(z["force_meas_N"], reference[seed]), "a mix of two runs"
    for png in ("force", "position", "velocity"):
        data = (folder / "plots" / f"{png}.png").read_bytes()
        assert data.startswith(PNG) and len(data) > 1000
    return int(seed)


def test_a_kill_at_any_moment_leaves_a_whole_result(tmp_path: Path):
    """20 runs into one folder, each killed (SIGKILL) at a random moment over the run and its
    save, alternating seeds: after each, the folder holds a complete result, the previous one
    or the new one, never a mix, a truncated file or an empty PNG."""
    reference = {}
    for seed in (1, 2):
        r = _run(tmp_path / f"ref{seed}", seed)
        assert r.returncode == 0, r.stderr
        with np.load(tmp_path / f"ref{seed}" / "run.npz") as z:
            reference[seed] = z["force_meas_N"].copy()
    assert not np.array_equal(reference[1], reference[2])
    out = tmp_path / "out"
    assert _run(out, 1).returncode == 0
    t0 = time.monotonic()
    _run(tmp_path / "timing", 2)
    span = time.monotonic() - t0
    rng = random.Random(13)
    seen = {"previous": 0, "new": 0}
    before = 1
    for _ in range(20):
        seed = 2 if before == 1 else 1
        proc = subprocess.Popen(
            [*RUN, "--set", f"seed={seed}", "--out", str(out)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        time.sleep(rng.uniform(0.6, 1.1) * span)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        now = _complete_result(out, reference)
        assert now in (before, seed)
        seen["previous" if now == before else "new"] += 1
        before = now
    assert seen["previous"] > 0 and seen["new"] > 0, seen  # killed before and after the swap
    leftovers = [p for p in tmp_path.iterdir() if ".partial-" in p.name]
    _run(out, before)  # the next write there sweeps a killed run's staging folder
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name], leftovers


def test_a_rerun_leaves_no_stale_file(tmp_path: Path):
    out = tmp_path / "o"
    assert _run(out, 1, "--rrd", str(out / "rec.rrd")).returncode == 0
    assert (out / "rec.rrd").is_file() and (out / "plots").is_dir()
    assert _run(out, 1, "--no-plots").returncode == 0
    assert _files(out) == {".ddarm-manifest.json", "run.npz", "summary.json"}


def test_a_full_disk_exits_1_in_one_line_and_keeps_the_previous_result(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
):
    from typer.testing import CliRunner

    from ddarm.cli.app import app

    out = tmp_path / "o"
    assert _run(out, 1).returncode == 0
    previous = (out / "summary.json").read_text()

    def full(*_a: object, **_k: object) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez_compressed", full)
    r = CliRunner().invoke(app, ["run", "press_soft", "--set", "duration_s=0.3", "--out", str(out)])
    assert r.exit_code == 1
    assert "cannot write the outputs to" in r.output and "No space left on device" in r.output
    assert "Traceback" not in r.output
    assert (out / "summary.json").read_text() == previous  # untouched
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name]


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--out", "/proc/no/such"], "cannot write there"),
        (["--out", "FILE"], "exists and is not a folder"),
        (["--rrd", "DIR"], "is a folder"),
    ],
)
def test_a_bad_destination_exits_2_before_running(tmp_path: Path, args, expected):
    (tmp_path / "FILE").write_text("x")
    (tmp_path / "DIR").mkdir()
    args = [str(tmp_path / a) if a in ("FILE", "DIR") else a for a in args]
    if "--out" not in args:
        args += ["--out", str(tmp_path / "o")]
    r = subprocess.run([*RUN, *args], capture_output=True, text=True, timeout=120, check=False)
    assert r.returncode == 2 and expected in r.stderr, r.stderr
    assert "Traceback" not in r.stderr


def test_the_command_and_the_api_write_the_same_folder(tmp_path: Path, monkeypatch):
    """``ddarm run --out`` and ``ddarm.simulate(out=...)`` go through one writer: the same
    files (arrays, summary, plots, manifest; with a recording, it too), the same arrays bit
    for bit, and the same summary but for the wall-clock fields."""
    from typer.testing import CliRunner

    import ddarm
    from ddarm.cli.app import app

    monkeypatch.chdir(tmp_path)
    sets = ["duration_s=0.4"]
    r = CliRunner().invoke(app, ["run", "press_soft", "--set", sets[0], "--out", "cli",
                                 "--rrd", "cli/recording.rrd"])  # fmt: skip
    assert r.exit_code == 0, r.output
    ddarm.simulate(ddarm.load_scenario("press_soft", sets), out="api", rrd="api/recording.rrd")
    cli, api = tmp_path / "cli", tmp_path / "api"
    listing = {p.relative_to(cli).as_posix() for p in cli.rglob("*")}
    assert listing == {p.relative_to(api).as_posix() for p in api.rglob("*")}
    assert {"run.npz", "summary.json", "recording.rrd", "plots/force.png"} <= listing
    with np.load(cli / "run.npz") as a, np.load(api / "run.npz") as b:
        assert sorted(a.files) == sorted(b.files)
        for k in a.files:
            assert np.array_equal(a[k], b[k]), k
    clock = {"wall_time_s", "real_time_factor", "created"}
    s_cli, s_api = (json.loads((f / "summary.json").read_text()) for f in (cli, api))
    assert {k: v for k, v in s_cli.items() if k not in clock} == {
        k: v for k, v in s_api.items() if k not in clock
    }


def test_the_api_checkpoints_only_what_recover_can_resolve_again(tmp_path: Path):
    """``simulate(out=..., checkpoint_s=...)`` refuses a loaded scenario with overrides and a
    law given as a class (recover resolves the scenario again from its name, its overrides and
    a controller spec), before anything runs; a scenario by name checkpoints."""
    import ddarm
    from ddarm.control import IntegralForceController
    from ddarm.errors import InputError

    with pytest.raises(InputError, match="checkpoint_s"):
        ddarm.simulate(ddarm.load_scenario("press_soft", {"duration_s": 1.5}),
                       out=tmp_path / "a", checkpoint_s=1.0)  # fmt: skip
    with pytest.raises(InputError, match="checkpoint_s"):
        ddarm.simulate("press_soft", controller=IntegralForceController, out=tmp_path / "b",
                       checkpoint_s=1.0)  # fmt: skip
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
    log = ddarm.simulate("press_soft", controller="integral", out=tmp_path / "c",
                         checkpoint_s=1.0, plots=False)  # fmt: skip
    assert log.ok and not (tmp_path / "c.checkpoint").exists()  # removed once in place
