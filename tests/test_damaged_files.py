"""A corpus of damaged files (issue 25), generated from a real run's outputs written once for the
module (a 0.2 s press_soft run with its recording, and a two-point sweep's rows file): each of
run.npz, summary.json, the .rrd and the rows file cut at several points, overwritten in the
middle, emptied, given values of the wrong type and keys missing (members missing from the
npz), each through the command a user would use on it: ``ddarm identify RUN_FOLDER``, ``ddarm
view FILE --check``, ``ddarm sweep ... --resume``. A damaged run or recording is refused (exit
2) with a message naming the file, never a traceback; a recording cut short (a killed run's)
is shown with a warning naming it; a rows file's bad rows are dropped, said in one line naming
the file, and their points run again."""

from __future__ import annotations

import io
import json
import re
import shutil
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from typer.testing import CliRunner

from ddarm.batch.rows import Results
from ddarm.cli.app import app

SCENARIO = "press_soft"
SET = "duration_s=0.2"
GRID_KEY = "controller.gains.k_ff"
GRID = f"{GRID_KEY}=0.5,1.0"


@pytest.fixture(scope="module")
def real(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The real outputs the corpus damages: a run folder, its recording, a sweep's rows."""
    root = tmp_path_factory.mktemp("real")
    runner = CliRunner()
    out, rrd = str(root / "run"), str(root / "run.rrd")
    r = runner.invoke(app, ["run", SCENARIO, "--set", SET, "--no-plots", "--out", out,
                            "--rrd", rrd])  # fmt: skip
    assert r.exit_code == 0, r.output
    rows = root / "rows.jsonl"
    r = runner.invoke(app, _sweep_args(rows, resume=False))
    assert r.exit_code == 0, r.output
    assert len(rows.read_text().splitlines()) == 2
    return {"npz": root / "run" / "run.npz", "summary": root / "run" / "summary.json",
            "rrd": root / "run.rrd", "rows": rows}  # fmt: skip


def _sweep_args(rows: Path, resume: bool = True) -> list[str]:
    args = ["sweep", SCENARIO, "--grid", GRID, "--set", SET, "--workers", "1", "--no-figures",
            "--require-stable", "--results", str(rows)]  # fmt: skip
    return [*args, "--resume"] if resume else args


# --- the damage: each a function of the file's bytes ---


def _at(data: bytes, at: float) -> int:
    """An offset: a fraction of the file (0 < at < 1), a byte (at >= 1) or from the end (< 0)."""
    if 0 < at < 1:
        return int(len(data) * at)
    return int(at) if at >= 0 else len(data) + int(at)


def cut(at: float) -> Callable[[bytes], bytes]:
    return lambda data: data[: _at(data, at)]


def overwrite(at: float, fill: bytes, n: int = 64) -> Callable[[bytes], bytes]:
    def damage(data: bytes) -> bytes:
        i = _at(data, at)
        return data[:i] + (fill * n)[: len(data) - i] + data[i + n :]

    return damage


def json_set(path: tuple[str, ...], value: Any, delete: bool = False) -> Callable[[bytes], bytes]:
    """The JSON file with the value at ``path`` replaced (or the key deleted)."""

    def damage(data: bytes) -> bytes:
        doc = json.loads(data)
        node = doc
        for k in path[:-1]:
            node = node[k]
        if delete:
            del node[path[-1]]
        else:
            node[path[-1]] = value
        return json.dumps(doc).encode()

    return damage


def row_set(key: str, value: Any, delete: bool = False) -> Callable[[bytes], bytes]:
    """The rows file with the first row's ``key`` replaced (or deleted)."""

    def damage(data: bytes) -> bytes:
        first, rest = data.split(b"\n", 1)
        return json_set((key,), value, delete)(first) + b"\n" + rest

    return damage


def npz_edit(drop: str | None = None, **arrays: Any) -> Callable[[bytes], bytes]:
    """The npz rewritten with the member ``drop`` left out and ``arrays`` replaced (a callable:
    of the original array, or of the original arrays with ``n``)."""

    def damage(data: bytes) -> bytes:
        with np.load(io.BytesIO(data)) as z:
            members = {k: z[k] for k in z.files}
        for k, v in arrays.items():
            members[k] = v(members[k]) if callable(v) else v
        members.pop(drop or "", None)
        out = io.BytesIO()
        np.savez_compressed(out, **members)
        return out.getvalue()

    return damage


def single_npy(data: bytes) -> bytes:
    with np.load(io.BytesIO(data)) as z:
        t = z["t_s"]
    out = io.BytesIO()
    np.save(out, t)
    return out.getvalue()


def npz_with_text_member(data: bytes) -> bytes:
    import zipfile

    out = io.BytesIO(data)
    with zipfile.ZipFile(out, "a") as zf:
        zf.writestr("notes.txt", "not an array")
    return out.getvalue()


@dataclass(frozen=True)
class Case:
    """A damaged file: its kind (which real file), a name, the damage; ``dropped`` and
    ``resumed``: for a rows file, the rows --resume must drop and take; ``warned``: for a
    recording, one cut short that is shown with a warning."""

    kind: str
    name: str
    damage: Callable[[bytes], bytes]
    warned: bool = False
    dropped: int = 0
    resumed: int = 2

    def __str__(self) -> str:
        return f"{self.kind}-{self.name}"


def corpus() -> list[Case]:
    cases: list[Case] = []
    empty: Callable[[bytes], bytes] = lambda data: b""  # noqa: E731
    # run.npz (through identify)
    for at in (1, 4, 30, 0.1, 0.25, 0.5, 0.75, 0.9, -1, -22, -100):
        cases.append(Case("npz", f"cut-{at}", cut(at)))
    for at, fill in ((0, b"\xff"), (0.33, b"\xff"), (0.5, b"\x00"), (0.66, b"Z"), (-40, b"\xff")):
        cases.append(Case("npz", f"overwritten-{at}-{fill!r}", overwrite(at, fill)))
    cases.append(Case("npz", "empty", empty))
    for member in ("t_s", "force_meas_N", "x_tool_meas_world_m", "mode"):
        cases.append(Case("npz", f"missing-{member}", npz_edit(drop=member)))
    for name, change in (
        ("t_s-strings", {"t_s": lambda a: a.astype(str)}),
        ("force-2d", {"force_meas_N": lambda a: np.c_[a, a]}),
        ("x-two-columns", {"x_tool_meas_world_m": lambda a: a[:, :2]}),
        ("q-five-joints", {"q": lambda a: a[:, :5]}),
        ("t_s-2d", {"t_s": lambda a: a[:, None]}),
        ("mode-a-row-short", {"mode": lambda a: a[:-1]}),
        ("telemetry-objects", {"law_x": np.array([{}], dtype=object)}),
    ):
        cases.append(Case("npz", f"wrong-{name}", npz_edit(**change)))
    cases.append(Case("npz", "a-single-npy", single_npy))
    cases.append(Case("npz", "a-text-member", npz_with_text_member))
    # summary.json (through identify)
    for at in (1, 0.1, 0.5, 0.9, -2):
        cases.append(Case("summary", f"cut-{at}", cut(at)))
    for at, fill in ((0.2, b"\xff"), (0.5, b'"'), (0.8, b"\x00")):
        cases.append(Case("summary", f"overwritten-{at}-{fill!r}", overwrite(at, fill, 16)))
    cases.append(Case("summary", "empty", empty))
    rs = "resolved_scenario"
    for path, value in (
        (("status",), 1),
        (("status",), "banana"),
        (("seed",), "0"),
        (("seed",), 0.5),
        (("sim_time_s",), "0.2"),
        (("wall_time_s",), None),
        (("scenario",), 5),
        (("error",), 5),
        (("metrics",), []),
        (("metrics", "stable"), "banana"),
        (("metrics", "ticks"), -1),
        ((rs,), None),
        ((rs, "loop", "rate_hz"), "300"),
        ((rs, "plant", "timestep_s"), 0),
        ((rs, "disturbances"), "x"),
        ((rs, "disturbances"), [{"start_s": "0.5", "duration_s": 0.01}]),
        ((rs, "reference", "force", "direction"), "up"),
        ((rs, "controller"), "x"),
        ((rs, "controller", "gains"), [1]),
        (("versions",), {"ddarm": 1}),
        (("tool_messages",), "x"),
        (("switches",), {"t_s": 0}),
    ):
        cases.append(Case("summary", f"wrong-{'.'.join(path)}={value!r}", json_set(path, value)))
    cases.append(Case("summary", "failed-without-error", lambda d: json_set(("error",), None)(
        json_set(("status",), "failed")(d))))  # fmt: skip
    cases.append(Case("summary", "a-list", lambda data: b"[]"))
    cases.append(Case("summary", "null", lambda data: b"null"))
    for path in (
        ("scenario",), ("source",), ("scenario_hash",), ("seed",), ("status",), ("error",),
        ("sim_time_s",), ("wall_time_s",), ("metrics",), (rs,), ("metrics", "stable"),
        ((rs, "loop")), (rs, "plant", "timestep_s"), (rs, "duration_s"),
    ):  # fmt: skip
        cases.append(Case("summary", f"missing-{'.'.join(path)}", json_set(path, None, True)))
    # the recording (through view --check): cut after its first messages, it is read as far
    # as it goes (warned); cut before any, or damaged, it is refused
    for at in (4, 12, 100):
        cases.append(Case("rrd", f"cut-{at}", cut(at)))
    for at in (0.25, 0.5, 0.75, -1, -100):
        cases.append(Case("rrd", f"cut-{at}", cut(at), warned=True))
    for at, fill in ((20, b"\xff"), (0.33, b"\xff"), (0.5, b"\x00"), (0.66, b"Z"), (0.9, b"\xff")):
        cases.append(Case("rrd", f"overwritten-{at}-{fill!r}", overwrite(at, fill)))
    cases.append(Case("rrd", "empty", empty))
    cases.append(Case("rrd", "wrong-magic", lambda data: b"XXXX" + data[4:]))
    cases.append(Case("rrd", "a-zip-file", lambda data: b"PK\x03\x04" + data[4:]))
    cases.append(Case("rrd", "text", lambda data: b"not a recording\n"))
    # the rows file (through sweep --resume): the rows dropped, and those taken
    cases.append(Case("rows", "cut-its-newline", cut(-1), dropped=0, resumed=2))
    cases.append(Case("rows", "cut-in-row-2", cut(0.75), dropped=1, resumed=1))
    cases.append(Case("rows", "cut-in-row-1", cut(0.25), dropped=1, resumed=0))
    cases.append(Case("rows", "cut-1", cut(1), dropped=1, resumed=0))
    for at in (0.25, 0.75):
        cases.append(Case("rows", f"overwritten-{at}", overwrite(at, b"\xff", 16), dropped=1,
                          resumed=1))  # fmt: skip
    cases.append(Case("rows", "empty", empty, dropped=0, resumed=0))
    for key, value in (
        ("stable", "banana"),
        ("stable", 1),
        ("status", 1),
        ("status", "done"),
        ("scenario_hash", 5),
        ("scenario_hash", "abc"),
        ("ticks", "60"),
        ("ticks", 1.5),
        ("peak_force_meas_N", "big"),
        ("peak_force_meas_N", float("nan")),
        ("contact_losses", -1),
        ("tool_messages", "x"),
        ("error", 5),
        ("status", "[/]"),  # said as text, not as rich's markup
    ):
        cases.append(Case("rows", f"wrong-{key}={value!r}", row_set(key, value), dropped=1,
                          resumed=1))  # fmt: skip
    for key in ("scenario_hash", "status", "stable", "ticks"):
        cases.append(Case("rows", f"missing-{key}", row_set(key, None, True), dropped=1,
                          resumed=1))  # fmt: skip
    cases.append(Case("rows", "a-metric-null", row_set("peak_force_meas_N", None), dropped=0,
                      resumed=2))  # fmt: skip
    cases.append(Case("rows", "a-list", lambda data: b"[1, 2]\n" + data.split(b"\n", 1)[1],
                      dropped=1, resumed=1))  # fmt: skip
    return cases


CORPUS = corpus()


def test_the_corpus_is_large():
    """The corpus holds 30 damaged run.npz, 48 summary.json, 17 recordings, 27 rows files."""
    kinds = [c.kind for c in CORPUS]
    counts = {k: kinds.count(k) for k in ("npz", "summary", "rrd", "rows")}
    assert counts == {"npz": 30, "summary": 48, "rrd": 17, "rows": 27}, counts
    assert len(CORPUS) == 122 and len({str(c) for c in CORPUS}) == len(CORPUS)


def _damaged(real: dict[str, Path], case: Case, tmp_path: Path) -> Path:
    """The damaged file in place of the real one: a copy of the run folder with run.npz or
    summary.json damaged, or a damaged copy of the recording or rows file."""
    if case.kind in ("npz", "summary"):
        folder = tmp_path / "run"
        shutil.copytree(real["npz"].parent, folder)
        target = folder / real[case.kind].name
    else:
        target = tmp_path / real[case.kind].name
    target.write_bytes(case.damage(real[case.kind].read_bytes()))
    return target


def _command(case: Case, target: Path) -> list[str]:
    if case.kind in ("npz", "summary"):
        return ["identify", str(target.parent)]
    if case.kind == "rrd":
        return ["view", str(target), "--check"]
    return _sweep_args(target)


@pytest.mark.parametrize("case", CORPUS, ids=str)
def test_every_damaged_file_is_an_error_naming_it_never_a_traceback(real, case, tmp_path):
    """A damaged run (identify) or recording (view) exits 2 naming the file; one cut short is
    viewed with a warning naming it; a damaged rows file's bad rows are dropped, said in one
    line naming it, and their points run again. No traceback in any."""
    target = _damaged(real, case, tmp_path)
    r = CliRunner().invoke(app, _command(case, target))
    said = r.output
    assert r.exception is None or isinstance(r.exception, SystemExit), repr(r.exception)
    assert "Traceback" not in said
    if case.kind == "rows":
        assert r.exit_code == 0, said
        drops = re.findall(rf"{re.escape(str(target))}: (\d+) rows? dropped", said)
        assert drops == ([str(case.dropped)] if case.dropped else []), said
        assert f"({case.resumed} of 2 points resumed)" in " ".join(said.split()), said
        back = Results(target).read_back([GRID_KEY])  # the points run again are appended
        assert {r[GRID_KEY] for r in back.rows} == {0.5, 1.0}
    elif case.warned:
        assert r.exit_code == 0, said
        assert f"warning: {target}: the recording is cut short" in said, said
    else:
        assert r.exit_code == 2, said
        assert f"error: {target}" in said, said


BOOM = '''
from ddarm.control.proportional import ProportionalForceController


class Boom(ProportionalForceController):
    """Raises after 0.05 s: its run fails, and its sweep row says status = failed."""

    law = "boom"

    def compute(self, obs, ref):
        if obs.t_s > 0.05:
            raise ZeroDivisionError("a bug in the law")
        return super().compute(obs, ref)
'''


def test_the_intact_outputs_pass_every_check(real, tmp_path):
    """The real files themselves: the run loads (identify then finds no tap, naming no file),
    the recording is whole (no warning), and --resume takes both rows, dropping none; and the
    row of a run that failed (its law raised) is taken back too, not run again."""
    from ddarm.results.runlog import RunLog

    runner = CliRunner()
    assert len(RunLog.load(real["npz"].parent).arrays["t_s"]) == 60
    r = runner.invoke(app, ["identify", str(real["npz"].parent)])
    assert r.exit_code == 2 and "no disturbance (tap) to identify" in r.output
    assert "run.npz" not in r.output and "summary.json" not in r.output
    r = runner.invoke(app, ["view", str(real["rrd"]), "--check"])
    assert r.exit_code == 0 and "warning" not in r.output and "readable" in r.output, r.output
    rows = tmp_path / "rows.jsonl"
    shutil.copy(real["rows"], rows)
    r = runner.invoke(app, _sweep_args(rows))
    said = " ".join(r.output.split())
    assert r.exit_code == 0 and "(2 of 2 points resumed)" in said and "dropped" not in said, said
    (tmp_path / "boom.py").write_text(BOOM)
    failed = tmp_path / "failed.jsonl"
    args = ["sweep", "ch6_fig6_1_proportional", "--grid", "controller.gains.k_fp=0.25", "--set",
            SET, "--set", f'controller.law="{tmp_path / "boom.py"}:Boom"', "--workers", "1",
            "--no-figures", "--results", str(failed)]  # fmt: skip
    assert runner.invoke(app, args).exit_code == 1  # a sweep with a failed point exits 1
    assert json.loads(failed.read_text())["status"] == "failed"
    said = " ".join(runner.invoke(app, [*args, "--resume"]).output.split())
    assert "(1 of 1 points resumed)" in said and "dropped" not in said, said


@pytest.mark.parametrize(
    ("kind", "damage"),
    [("npz", cut(0.5)), ("summary", json_set(("status",), 1)), ("rrd", overwrite(0.5, b"\xff")),
     ("rows", row_set("stable", "banana"))],
    ids=["npz", "summary", "rrd", "rows"],
)  # fmt: skip
def test_damaged_files_through_the_installed_command(real, kind, damage, tmp_path):
    """One damaged file of each kind through `python -m ddarm` itself: exit 2 naming the file
    (for a rows file, exit 0 saying the row it dropped), no traceback on stderr."""
    case = Case(kind, "sample", damage)
    target = _damaged(real, case, tmp_path)
    cmd = [sys.executable, "-m", "ddarm", *_command(case, target)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=False, cwd=tmp_path)
    assert "Traceback" not in r.stderr, r.stderr
    if kind == "rows":
        assert r.returncode == 0 and f"{target}: 1 row dropped" in r.stderr, r.stderr
        assert "stable: Input should be a valid boolean (got 'banana')" in r.stderr, r.stderr
    else:
        assert r.returncode == 2 and f"error: {target}" in r.stderr, r.stderr


def test_map_resume_drops_a_bad_row_and_says_so(tmp_path):
    """`ddarm map --resume` on its rows file with a row whose stable is "banana": the row is
    dropped, said in one line naming the file, and its point runs again."""
    runner = CliRunner()
    args = ["map", SCENARIO, "--x", GRID, "--y", "seed=0", "--set", SET, "--workers", "1",
            "--metric", "stable", "--out", str(tmp_path)]  # fmt: skip
    r = runner.invoke(app, args)
    assert r.exit_code == 0, r.output
    (rows,) = tmp_path.glob("map-*.jsonl")
    rows.write_bytes(row_set("stable", "banana")(rows.read_bytes()))
    r = runner.invoke(app, [*args, "--resume"])
    said = " ".join(r.output.split())
    assert r.exit_code == 0 and "Traceback" not in said, said
    assert f"{rows}: 1 row dropped (line 1: stable: Input should be a valid boolean" in said
    assert "(got 'banana')); a point without a row runs again" in said, said
    back = Results(rows).read_back([GRID_KEY, "seed"])  # the banana, and both points' rows
    assert len(back.dropped) == 1 and {x[GRID_KEY] for x in back.rows} == {0.5, 1.0}


def test_view_warns_or_refuses_before_a_viewer_starts(real, tmp_path, monkeypatch):
    """`ddarm view` itself (no --check), its viewer a script that marks that it started: a
    recording cut short is warned of and then opened; an overwritten one is refused (exit 2)
    and no viewer starts."""
    import ddarm.cli.viewing as cli

    mark = tmp_path / "started"
    viewer = tmp_path / "viewer.sh"
    viewer.write_text(f"#!/bin/sh\ntouch {mark}\n")
    viewer.chmod(0o755)
    monkeypatch.setattr(cli, "has_display", lambda: True)
    monkeypatch.setattr(cli, "_rerun_binary", lambda: str(viewer))
    data = real["rrd"].read_bytes()
    cut_short, damaged = tmp_path / "cut.rrd", tmp_path / "damaged.rrd"
    cut_short.write_bytes(cut(0.5)(data))
    damaged.write_bytes(overwrite(0.5, b"\xff")(data))
    r = CliRunner().invoke(app, ["view", str(cut_short)])
    assert r.exit_code == 0 and f"warning: {cut_short}: the recording is cut short" in r.output
    assert mark.exists()
    mark.unlink()
    r = CliRunner().invoke(app, ["view", str(damaged)])
    assert r.exit_code == 2 and f"error: {damaged}: a rerun recording that cannot be read" in (
        " ".join(r.output.split())
    )
    assert not mark.exists()


def test_the_notebook_helper_checks_the_recording(real, tmp_path):
    """recording_stream warns (DdarmWarning) of a recording cut short and refuses an
    overwritten one as bad input naming it."""
    from ddarm.errors import InputError
    from ddarm.plant import DdarmWarning
    from ddarm.viz.notebook import recording_stream

    data = real["rrd"].read_bytes()
    cut_short, damaged = tmp_path / "cut.rrd", tmp_path / "damaged.rrd"
    cut_short.write_bytes(cut(0.5)(data))
    damaged.write_bytes(overwrite(0.5, b"\xff")(data))
    with pytest.warns(DdarmWarning, match="the recording is cut short"):
        recording_stream(cut_short)
    with pytest.raises(InputError, match=re.escape(str(damaged))):
        recording_stream(damaged)


def test_a_reader_that_crashes_on_a_recording_is_bad_input(real, monkeypatch):
    """rerun's reader aborts its process on some damaged files (a Rust panic: one flipped bit
    in an Arrow schema did it): it reads in a child, so a reader that aborts is exit 2 naming
    the file and saying what the reader said, and ddarm goes on."""
    import ddarm.viz.rrdfile as rrdfile

    monkeypatch.setattr(rrdfile, "READER", "import os, sys\nprint('the last words', "
                        "file=sys.stderr)\nos.abort()\n")  # fmt: skip
    r = CliRunner().invoke(app, ["view", str(real["rrd"]), "--check"])
    said = " ".join(r.output.split())
    assert r.exit_code == 2 and "Traceback" not in said, said
    assert f"error: {real['rrd']}: a rerun recording that cannot be read" in said, said
    assert "rerun's reader crashed on it (exit -6): the last words" in said, said
