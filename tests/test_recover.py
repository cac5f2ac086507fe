"""`ddarm recover` recovers and never destroys (issue 25, part 3): it reads every whole chunk,
those after a missing or damaged one too, and names the missing ticks; it keeps the checkpoint
unless --clean; it refuses a live run's checkpoint (the run holds a lock); it honours --out and
--rrd; a run recovered whole has the status it would have had; chunks are small enough that a
kill loses at most the lesser of 10 s simulated and 10 % of the run, and the first comes
after 1 s. A damaged meta.json or chunk is an error naming the file, never a traceback."""

from __future__ import annotations

import hashlib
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
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from ddarm.cli.app import app
from ddarm.results import checkpoint
from ddarm.results.runlog import ARRAYS, RunLog
from ddarm.run import checkpointing, loop
from ddarm.scenario import load_scenario

DURATION_S = 3.0
RATE_HZ = 300


@settings(max_examples=300, deadline=None, derandomize=True)
@given(
    n=st.integers(1, 3_000_000),
    rate=st.sampled_from([100.0, 300.0, 1000.0]),
    longest=st.floats(0.01, 100.0),
)
def test_the_chunks_bound_what_a_kill_loses(n, rate, longest):
    """The schedule ends at the run's last tick; no chunk is longer than the lesser of
    --checkpoint-s and a tenth of the run (one tick at least); with the default 10 s that is
    the lesser of 10 s and 10 %; a run killed after 2 s keeps at least 1 s; runs of at most
    1 s are not chunked."""
    ends = checkpoint.schedule(n, rate, longest)
    if n <= round(checkpoint.MIN_RUN_S * rate):
        assert ends == []
        return
    assert ends[-1] == n
    sizes = np.diff([0, *ends])
    assert (sizes >= 1).all()
    cap = max(1, min(round(longest * rate), int(0.1 * n)))
    assert sizes.max() <= cap
    if longest <= 10.0:  # the default (10 s), or shorter: the bound
        assert sizes.max() <= max(1, min(10 * rate, 0.1 * n))
    if n > 2 * rate:
        assert max(b for b in [0, *ends] if b <= 2 * rate) >= min(rate, 2 * rate - cap)
        if longest >= 1.0:
            assert max(b for b in [0, *ends] if b <= 2 * rate) >= rate


@pytest.fixture(scope="module")
def reference() -> RunLog:
    """The uninterrupted run (runs are deterministic)."""
    return loop.run(loop.build(load_scenario("press_soft", [f"duration_s={DURATION_S}"])))


def _checkpointed(tmp_path: Path, rrd: str | None = None, upto: int | None = None) -> Path:
    """A press_soft run's checkpoint as a run killed after tick ``upto`` (all chunks by
    default, as a run killed while writing its outputs) would leave it; its folder."""
    sets = (f"duration_s={DURATION_S}",)
    sim = loop.build(load_scenario("press_soft", list(sets)))
    folder = tmp_path / "out" / "press_soft.checkpoint"
    inv = checkpoint.Invocation("press_soft", sets, str(tmp_path), "out/press_soft", rrd)
    ends = checkpoint.schedule(sim.n_ticks, RATE_HZ)
    cp = checkpointing.Checkpointer(folder, sim, ends, inv)
    cp.start()
    sim.run(on_chunk=cp.chunk, chunk_ticks=[b for b in ends if upto is None or b <= upto])
    cp.close()  # the lock goes with a killed process
    return folder


def _upto(ticks: int) -> int:
    """The ticks a checkpoint cut after ``ticks`` holds (whole chunks only)."""
    ends = checkpoint.schedule(round(DURATION_S * RATE_HZ), RATE_HZ)
    return max(b for b in ends if b <= ticks)


def _digest(folder: Path) -> dict[str, str]:
    """What the checkpoint holds (recover adds its note of where it recovered to, and lists
    it in the manifest: an addition, not a change)."""
    return {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.iterdir())
        if p.is_file() and p.name not in (checkpoint.RECOVERED, ".ddarm-manifest.json")
    }


def _recover(*args: str, cwd: Path | None = None):
    if cwd is not None:
        old = os.getcwd()
        os.chdir(cwd)
    try:
        return CliRunner().invoke(app, ["recover", *args])
    finally:
        if cwd is not None:
            os.chdir(old)


def test_every_whole_chunk_is_recovered_around_missing_and_damaged_ones(tmp_path, reference):
    """Chunk 1 deleted, chunk 3 truncated, chunk 4 overwritten in the middle, chunk 6 empty,
    chunk 7's record of its ticks of the wrong type: the others are
    recovered at their own ticks, bit for bit; the gaps hold NaN; the message names the
    missing ticks and why each damaged chunk was not used; the checkpoint is untouched."""
    folder = _checkpointed(tmp_path)
    ends = json.loads((folder / "meta.json").read_text())["boundaries"]
    assert len(ends) >= 6, ends
    (folder / "columns-00001.npz").unlink()
    c3 = folder / "columns-00003.npz"
    c3.write_bytes(c3.read_bytes()[: c3.stat().st_size // 2])
    c4 = folder / "columns-00004.npz"
    data = bytearray(c4.read_bytes())
    data[len(data) // 2 : len(data) // 2 + 64] = b"\xa5" * 64
    c4.write_bytes(bytes(data))
    (folder / "columns-00006.npz").write_bytes(b"")
    c7 = folder / "columns-00007.npz"
    with np.load(c7) as z:
        parts = {k: z[k] for k in z.files}
    record = json.loads(str(parts["_checkpoint_meta"]))
    record["k0"] = str(record["k0"])
    parts["_checkpoint_meta"] = np.array(json.dumps(record))
    with open(c7, "wb") as fh:
        np.savez(fh, **parts)
    before = _digest(folder)
    r = _recover(str(folder), "--json", cwd=tmp_path)
    assert r.exit_code == 0, r.output
    summary = json.loads(r.stdout)
    starts = [0, *ends[:-1]]
    gaps = [(starts[1], ends[1]), (starts[3], ends[4]), (starts[6], ends[7])]
    for a, b in gaps:
        assert f"{a}-{b - 1}" in summary["error"], summary["error"]
    for i in (3, 4, 6, 7):
        assert f"chunk {i} of" in r.output, r.output
    log = RunLog.load(tmp_path / "out" / "press_soft")
    present = np.ones(len(log.arrays["t_s"]), bool)
    for a, b in gaps:
        present[a:b] = False
    assert len(log.arrays["t_s"]) == ends[-1]
    for key in ARRAYS:
        a, ref = log.arrays[key], reference.arrays[key]
        assert np.array_equal(a[present], ref[present]), key
        if a.dtype.kind == "f" and key != "t_s":
            assert np.isnan(a[~present]).all(), key
    assert np.allclose(log.arrays["t_s"], reference.arrays["t_s"])
    assert _digest(folder) == before  # nothing of the checkpoint removed or changed
    assert "--clean" in r.output


def test_a_run_recovered_whole_has_the_status_it_would_have_had(tmp_path, reference):
    """Every chunk on disk (a kill while the outputs were written): status ok, no error,
    the metrics of the uninterrupted run; --clean then removes the checkpoint, and only
    then."""
    folder = _checkpointed(tmp_path)
    r = _recover(str(folder), "--json", cwd=tmp_path)
    assert r.exit_code == 0, r.output
    summary = json.loads(r.stdout)
    assert summary["status"] == "ok" and summary["error"] is None
    assert summary["metrics"]["stable"] == reference.metrics["stable"]
    for k in ("steady_force_true_N", "peak_force_meas_N", "contact_losses"):
        assert summary["metrics"][k] == pytest.approx(reference.metrics[k], rel=1e-12), k
    assert folder.is_dir()
    r = _recover(str(folder), "--clean", cwd=tmp_path)
    assert r.exit_code == 0 and not folder.exists(), r.output


def test_a_partial_recovery_goes_beside_a_complete_result(tmp_path):
    """A checkpoint of the first second recovered where a complete result now stands: it is
    written as NAME.failed beside it, and the complete result is untouched."""
    folder = _checkpointed(tmp_path, upto=RATE_HZ)
    out = tmp_path / "out" / "press_soft"
    loop.run(loop.build(load_scenario("press_soft", ["duration_s=0.2"]))).save(out)
    before = (out / "summary.json").read_bytes()
    r = _recover(str(folder), cwd=tmp_path)
    assert r.exit_code == 0, r.output
    assert (out / "summary.json").read_bytes() == before
    failed = RunLog.load(tmp_path / "out" / "press_soft.failed")
    assert f"recovered {_upto(RATE_HZ)} of 900 ticks" in str(failed.error)


def test_a_live_runs_checkpoint_is_refused(tmp_path, monkeypatch):
    """While a process holds the checkpoint's lock (the running run), recover and a new run
    into the folder exit 2 saying a run is in progress, and change nothing; once it is gone,
    recover works."""
    folder = _checkpointed(tmp_path, upto=2 * RATE_HZ)
    holder = subprocess.Popen(
        [sys.executable, "-c", "import fcntl, os, sys, time\n"
         f"fd = os.open({str(folder / 'lock')!r}, os.O_RDWR)\n"
         "fcntl.flock(fd, fcntl.LOCK_EX)\nprint('locked', flush=True)\ntime.sleep(60)"],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "locked"
        before = _digest(folder)
        r = _recover(str(folder), cwd=tmp_path)
        assert r.exit_code == 2 and "a run in progress" in r.output, r.output
        r = _recover(str(folder), "--clean", cwd=tmp_path)
        assert r.exit_code == 2 and folder.is_dir()
        monkeypatch.chdir(tmp_path)
        args = ["run", "press_soft", "--set", "duration_s=0.2", "--out", "out/press_soft"]
        r = CliRunner().invoke(app, args)
        assert r.exit_code == 2 and "in progress" in r.output, r.output
        assert _digest(folder) == before and not (tmp_path / "out" / "press_soft").exists()
    finally:
        holder.kill()
        holder.wait()
        if holder.stdout is not None:
            holder.stdout.close()
    assert _recover(str(folder), cwd=tmp_path).exit_code == 0


def test_recover_honours_out_and_rrd(tmp_path):
    """The run sent its recording outside its folder: `recover --out OTHER` writes everything
    into OTHER (the recording too) and nothing at the run's own paths; `--rrd FILE` puts the
    recording at FILE."""
    folder = _checkpointed(tmp_path, rrd="elsewhere.rrd", upto=RATE_HZ)
    other = tmp_path / "other"
    r = _recover(str(folder), "--out", str(other), cwd=tmp_path)
    assert r.exit_code == 0, r.output
    assert (other / "elsewhere.rrd").is_file()
    assert RunLog.load(other).arrays["t_s"].size == _upto(RATE_HZ)
    assert not (tmp_path / "elsewhere.rrd").exists()
    assert not (tmp_path / "out" / "press_soft").exists()
    rec = tmp_path / "mine" / "again.rrd"
    r = _recover(str(folder), "--out", str(tmp_path / "third"), "--rrd", str(rec), cwd=tmp_path)
    assert r.exit_code == 0 and rec.is_file(), r.output
    assert not (tmp_path / "third" / "elsewhere.rrd").exists()


def _meta_damage() -> list[tuple[str, object]]:
    """(name, a function of the whole meta.json text to its damaged bytes, or a dict edit)."""
    cases: list[tuple[str, object]] = [
        ("empty", b""),
        ("truncated", lambda t: t[: len(t) // 2]),
        ("overwritten", lambda t: t[:40] + b"\x00\xff" * 20 + t[80:]),
        ("not an object", b"[1, 2, 3]"),
        ("old format", {"format": 1}),
    ]
    for key in ("boundaries", "period_s", "n_ticks", "invocation", "scenario_hash", "pid"):
        cases.append((f"no {key}", {key: None, "_drop": key}))
    cases += [
        ("n_ticks a string", {"n_ticks": "900"}),
        ("boundaries decreasing", {"boundaries": [600, 300, 900]}),
        ("boundaries short of the end", {"boundaries": [300, 600]}),
        ("period negative", {"period_s": -1.0}),
        ("invocation a string", {"invocation": "press_soft"}),
        ("invocation of the wrong type", {"invocation": {"scenario": 3}}),
    ]
    return cases


@pytest.mark.parametrize(("name", "damage"), _meta_damage(), ids=[c[0] for c in _meta_damage()])
def test_a_damaged_meta_json_is_bad_input_naming_it(tmp_path, name, damage):
    """recover and view on a checkpoint whose meta.json is damaged: exit 2, meta.json named,
    no traceback; the chunks are left as they were."""
    folder = _checkpointed(tmp_path, upto=RATE_HZ)
    meta = folder / "meta.json"
    text = meta.read_bytes()
    if isinstance(damage, bytes):
        meta.write_bytes(damage)
    elif callable(damage):
        meta.write_bytes(damage(text))
    else:
        d = json.loads(text)
        edit = dict(damage)  # type: ignore[call-overload]
        if "_drop" in edit:
            del d[edit.pop("_drop")]
            edit = {}
        d.update(edit)
        meta.write_text(json.dumps(d))
    chunks = _digest(folder)
    for cmd in (["recover", str(folder)], ["view", str(folder)]):
        r = CliRunner().invoke(app, cmd)
        assert r.exit_code == 2, (cmd, r.output)
        assert "meta.json" in r.output or "checkpoint" in r.output, r.output
        assert r.exception is None or isinstance(r.exception, SystemExit), r.exception
    assert _digest(folder) == chunks


def test_a_checkpoint_with_no_whole_chunk_says_so(tmp_path):
    """Every chunk damaged: exit 2, nothing to recover, the chunk's damage named."""
    folder = _checkpointed(tmp_path, upto=2 * RATE_HZ)
    chunks = list(folder.glob("columns-*.npz"))
    for p in chunks:
        p.write_bytes(p.read_bytes()[:100])
    r = _recover(str(folder), cwd=tmp_path)
    assert r.exit_code == 2 and "nothing to recover" in r.output and "chunk 0" in r.output
    assert len(list(folder.glob("columns-*.npz"))) == len(chunks) > 1


def test_killing_recover_at_any_moment_destroys_nothing(tmp_path):
    """`ddarm recover` killed (SIGKILL) at random moments, five times: after each, the
    checkpoint holds exactly what it held, and the output folder either does not exist or
    holds a complete recovery; a last recover finishes."""
    folder = _checkpointed(tmp_path)
    before = _digest(folder)
    out = tmp_path / "out" / "press_soft"
    cmd = [sys.executable, "-m", "ddarm", "recover", str(folder)]
    t0 = time.monotonic()
    done = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, check=False)
    span = time.monotonic() - t0
    assert done.returncode == 0, done.stderr
    rng = random.Random(25)
    for _ in range(5):
        proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)  # fmt: skip
        time.sleep(rng.uniform(0.3, 1.0) * span)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        assert _digest(folder) == before
        if out.exists():
            log = RunLog.load(out)
            assert log.arrays["t_s"].size == round(DURATION_S * RATE_HZ)
    done = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert RunLog.load(out).ok
