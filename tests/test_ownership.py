"""ddarm deletes and overwrites only what it wrote (issue 25, parts 1 and 2): every folder it
writes carries a manifest of its files; a folder of someone else's files is refused (exit 2,
naming it) unless --force, and even then nothing of theirs is touched; replacing a result
swaps only ddarm's files; a failed or interrupted run goes beside a complete result, never
over it; a killed process's staging folder is swept by the next write and listed by
``ddarm list --stale``."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from test_platform import BAD_LAWS
from typer.testing import CliRunner

import ddarm
from ddarm.cli.app import app
from ddarm.errors import InputError, RunFailedError
from ddarm.results import outputs
from ddarm.results.runlog import RunLog

SHORT = ["--set", "duration_s=0.1", "--no-plots"]


def _user_folder(folder: Path) -> dict[str, bytes]:
    """A folder of a user's: a file, and a subfolder with a file; what it holds."""
    (folder / "sub").mkdir(parents=True)
    (folder / "thesis.tex").write_text("\\section{mine}\n")
    (folder / "sub" / "notes.txt").write_text("keep me\n")
    return _mine(folder)


def _mine(folder: Path) -> dict[str, bytes]:
    return {name: (folder / name).read_bytes() for name in ("thesis.tex", "sub/notes.txt")}


def _invoke(*args: str):
    return CliRunner().invoke(app, list(args))


def test_a_folder_of_someone_elses_files_is_refused_and_left_as_it_was(tmp_path: Path):
    """`run --out` onto a folder with files and no manifest: exit 2 naming the folder and
    what is in it, before anything runs; the folder is as it was, nothing added."""
    paper = tmp_path / "paper"
    before = _user_folder(paper)
    r = _invoke("run", "press_soft", *SHORT, "--out", str(paper))
    assert r.exit_code == 2, r.output
    assert str(paper) in r.output and "thesis.tex" in r.output and "--force" in r.output
    assert sorted(p.name for p in paper.iterdir()) == ["sub", "thesis.tex"]
    assert _mine(paper) == before
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name]


def test_the_current_folder_is_refused_too(tmp_path: Path, monkeypatch):
    """`--out "$PWD"` (the case that emptied a user's folder) is refused the same way."""
    before = _user_folder(tmp_path)
    monkeypatch.chdir(tmp_path)
    r = _invoke("run", "press_soft", *SHORT, "--out", str(tmp_path))
    assert r.exit_code == 2 and "did not write" in r.output, r.output
    assert _mine(tmp_path) == before and not (tmp_path / "run.npz").exists()


def test_force_writes_beside_and_replacing_swaps_only_ddarms_files(tmp_path: Path):
    """With --force ddarm's files go beside the user's; a later run (no --force needed: the
    folder now has its manifest) replaces only ddarm's files: plots written by the first and
    not by the second go, the user's file and subfolder stay, byte for byte."""
    paper = tmp_path / "paper"
    before = _user_folder(paper)
    r = _invoke("run", "press_soft", "--set", "duration_s=0.1", "--out", str(paper), "--force")
    assert r.exit_code == 0, r.output
    assert (paper / "plots" / "force.png").is_file() and _mine(paper) == before
    manifest = json.loads((paper / outputs.MANIFEST).read_text())
    assert "thesis.tex" not in manifest["files"] and "plots/force.png" in manifest["files"]
    r = _invoke("run", "press_soft", *SHORT, "--out", str(paper))
    assert r.exit_code == 0, r.output
    assert not (paper / "plots").exists()  # ddarm's, and not written this time
    assert _mine(paper) == before
    assert RunLog.load(paper).ok


def test_a_users_file_of_a_name_ddarm_writes_is_never_replaced(tmp_path: Path):
    """A folder holding the user's own summary.json: refused without --force (a user's
    folder) and with it (a name ddarm would write), exit 2 naming the file; nothing is
    written, so nothing of theirs is replaced."""
    paper = tmp_path / "paper"
    before = _user_folder(paper)
    (paper / "summary.json").write_text("MY SUMMARY")
    for extra in ([], ["--force"]):
        r = _invoke("run", "press_soft", *SHORT, "--out", str(paper), *extra)
        assert r.exit_code == 2 and "summary.json" in r.output, r.output
    assert (paper / "summary.json").read_text() == "MY SUMMARY" and _mine(paper) == before
    assert not (paper / "run.npz").exists() and not (paper / outputs.MANIFEST).exists()


def test_the_folder_a_user_made_stays_the_same_folder(tmp_path: Path, monkeypatch):
    """An empty folder of the user's, a link to one, and the current folder: ddarm writes into
    them, so the folder keeps its identity (inode) and its permissions, a link stays a link,
    and a shell sitting in the folder is not left in a deleted one."""
    mine = tmp_path / "private"
    mine.mkdir(mode=0o700)
    inode = mine.stat().st_ino
    for _ in range(2):  # the second: a folder ddarm has written, its result replaced
        assert _invoke("run", "press_soft", *SHORT, "--out", str(mine)).exit_code == 0
        assert mine.stat().st_ino == inode and (mine.stat().st_mode & 0o777) == 0o700
    real = tmp_path / "real"
    real.mkdir()
    link = tmp_path / "link"
    link.symlink_to(real)
    for _ in range(2):
        assert _invoke("run", "press_soft", *SHORT, "--out", str(link)).exit_code == 0
        assert link.is_symlink() and RunLog.load(real).ok
    monkeypatch.chdir(mine)
    assert _invoke("run", "press_soft", *SHORT, "--out", ".").exit_code == 0
    assert Path.cwd().stat().st_ino == inode and RunLog.load(Path.cwd()).ok
    assert not [p for p in tmp_path.iterdir() if ".kept-" in p.name or ".partial-" in p.name]


def test_a_ddarm_folder_is_swapped_whole_and_keeps_its_permissions(tmp_path: Path):
    """A folder ddarm made and holds alone is put in place in one step (a new folder), with
    the permissions the user gave it."""
    out = tmp_path / "o"
    assert _invoke("run", "press_soft", *SHORT, "--out", str(out)).exit_code == 0
    out.chmod(0o750)
    inode = out.stat().st_ino
    assert _invoke("run", "press_soft", *SHORT, "--out", str(out)).exit_code == 0
    assert out.stat().st_ino != inode and (out.stat().st_mode & 0o777) == 0o750


def test_ctrl_c_while_the_outputs_are_written_keeps_what_was_there(tmp_path: Path, monkeypatch):
    """Ctrl-C after a checkpointed run completed, while its outputs are written: exit 130,
    no staging folder left, the earlier result as it was, and a message naming the
    checkpoint, which holds every tick: recovered, it is the whole run, status ok."""
    from ddarm.run import folder as run_folder

    monkeypatch.chdir(tmp_path)
    out = tmp_path / "o"
    args = ["run", "press_soft", "--set", "duration_s=1.5", "--no-plots", "--out", str(out)]
    assert _invoke(*args).exit_code == 0
    before = (out / "summary.json").read_bytes()

    def interrupted(*_a: object, **_k: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(run_folder, "write_outputs", interrupted)
    r = _invoke(*args)
    assert r.exit_code == 130 and "ddarm recover" in r.output, r.output
    assert (out / "summary.json").read_bytes() == before
    assert not [p for p in tmp_path.iterdir() if ".partial-" in p.name]
    monkeypatch.undo()
    monkeypatch.chdir(tmp_path)
    r = _invoke("recover", str(tmp_path / "o.checkpoint"), "--json", "--clean")
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["status"] == "ok" and RunLog.load(out).ok


def test_a_user_file_added_to_a_run_folder_survives_the_next_run(tmp_path: Path):
    """A file a user adds into ddarm's own out/NAME folder is kept through a rerun (the
    folder is no longer exchanged whole: its files are replaced one by one)."""
    out = tmp_path / "o"
    assert _invoke("run", "press_soft", *SHORT, "--out", str(out)).exit_code == 0
    (out / "my_notes.md").write_text("observations\n")
    assert _invoke("run", "press_soft", *SHORT, "--out", str(out)).exit_code == 0
    assert (out / "my_notes.md").read_text() == "observations\n"
    assert json.loads((out / outputs.MANIFEST).read_text())["state"] == "complete"


def test_a_users_file_inside_ddarms_plots_folder_stays(tmp_path: Path):
    """A file a user put into a run's plots/ folder: the next run with plots writes its own
    beside it, one without removes only ddarm's plots; the user's file stays each time."""
    out = tmp_path / "o"
    args = ["run", "press_soft", "--set", "duration_s=0.1", "--out", str(out)]
    assert _invoke(*args).exit_code == 0
    (out / "plots" / "annotated.png").write_bytes(b"mine")
    assert _invoke(*args).exit_code == 0
    assert (out / "plots" / "force.png").is_file()
    assert _invoke(*args, "--no-plots").exit_code == 0
    assert sorted(p.name for p in (out / "plots").iterdir()) == ["annotated.png"]
    assert (out / "plots" / "annotated.png").read_bytes() == b"mine"


def test_a_failed_run_goes_beside_a_complete_result(tmp_path: Path, monkeypatch):
    """A law that raises at t = 0.1 s after a complete run into the same folder: exit 1, its
    partial log in NAME.failed/ (the message says where), the complete result and its plots
    untouched; a second failure replaces only the first failure."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "boom.py").write_text(BAD_LAWS)  # its Boom raises at t > 0.1 s
    out = tmp_path / "out" / "integral"
    args = ["run", "ch6_fig6_2_integral", "--set", "duration_s=0.3", "--out", str(out)]
    assert _invoke(*args).exit_code == 0
    complete = (out / "summary.json").read_bytes()
    plots = sorted(p.name for p in (out / "plots").iterdir())
    for _ in range(2):
        r = _invoke(*args, "--controller", "boom.py:Boom")
        assert r.exit_code == 1, r.output
        failed = tmp_path / "out" / "integral.failed"
        assert f"{failed}/" in r.output.replace("\n", "") and "is kept" in r.output
        log = RunLog.load(failed)
        assert log.error is not None and "a bug in the law" in str(log.error)
        assert (out / "summary.json").read_bytes() == complete
        assert sorted(p.name for p in (out / "plots").iterdir()) == plots


def test_a_failed_run_with_no_complete_result_goes_in_place(tmp_path: Path, monkeypatch):
    """Where no complete result is there, the partial log is written in the folder itself
    (nothing to protect)."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "boom.py").write_text(BAD_LAWS)  # its Boom raises at t > 0.1 s
    out = tmp_path / "o"
    r = _invoke("run", "ch6_fig6_2_integral", "--controller", "boom.py:Boom",
                "--set", "duration_s=0.3", "--out", str(out), "--no-plots")  # fmt: skip
    assert r.exit_code == 1 and RunLog.load(out).error is not None
    assert not (tmp_path / "o.failed").exists()


def test_the_api_writers_keep_the_same_rules(tmp_path: Path):
    """`ddarm.simulate(out=)` refuses a user's folder before running, and `RunLog.save` of a
    failed log goes beside a complete one; `force=True` writes beside the user's files."""
    paper = tmp_path / "paper"
    before = _user_folder(paper)
    rs = ddarm.load_scenario("press_soft", ["duration_s=0.1"])
    with pytest.raises(InputError, match="did not write"):
        ddarm.simulate(rs, out=paper)
    log = ddarm.simulate(rs, out=paper, force=True)
    assert _mine(paper) == before and RunLog.load(paper).ok
    broken = dataclasses.replace(log, error=RunFailedError("x"))
    paths = broken.save(paper)
    assert paths["summary"].parent.name == "paper.failed" and RunLog.load(paper).ok


def test_a_planar_run_refuses_a_users_folder(tmp_path: Path):
    """The planar (chapter 7) writer follows the same rule."""
    paper = tmp_path / "paper"
    before = _user_folder(paper)
    r = _invoke("run", "ch7_fig7_13_firas_success", "--out", str(paper))
    assert r.exit_code == 2 and "did not write" in r.output, r.output
    assert _mine(paper) == before


def test_a_recording_outside_the_folder_never_overwrites_a_users_file(tmp_path: Path):
    """`--rrd FILE` where FILE exists and ddarm did not write it: exit 2 before the run; a
    new FILE is written and listed, and may be replaced by the next run."""
    mine = tmp_path / "talk.rrd"
    mine.write_bytes(b"my own recording")
    args = ["run", "press_soft", *SHORT, "--out", str(tmp_path / "o")]
    r = _invoke(*args, "--rrd", str(mine))
    assert r.exit_code == 2 and "talk.rrd" in r.output and mine.read_bytes() == b"my own recording"
    assert not (tmp_path / "o").exists()
    assert _invoke(*args, "--rrd", str(tmp_path / "new.rrd")).exit_code == 0
    assert _invoke(*args, "--rrd", str(tmp_path / "new.rrd")).exit_code == 0
    assert mine.read_bytes() == b"my own recording"


def test_analyze_and_identify_refuse_a_users_folder_and_join_their_own(tmp_path: Path):
    """`analyze --out` and `identify --out` write their figures into a folder of ddarm's,
    keeping what is there; a user's folder is refused (exit 2) unless --force."""
    paper = tmp_path / "paper"
    before = _user_folder(paper)
    r = _invoke("analyze", "--plant", "thesis4", "--law", "integral", "--out", str(paper))
    assert r.exit_code == 2 and "did not write" in r.output, r.output
    r = _invoke("identify", "ch2_tap_test", "--out", str(paper))
    assert r.exit_code == 2 and "did not write" in r.output, r.output
    assert sorted(p.name for p in paper.iterdir()) == ["sub", "thesis.tex"]
    figs = tmp_path / "figs"
    analyze = ("analyze", "--plant", "thesis4", "--law", "integral")
    assert _invoke(*analyze, "--out", str(figs)).exit_code == 0
    analyzed = {p.name for p in figs.iterdir()}
    assert _invoke("identify", "ch2_tap_test", "--out", str(figs)).exit_code == 0
    assert analyzed <= {p.name for p in figs.iterdir()}  # merged, not replaced
    assert "hysteresis_position.png" in {p.name for p in figs.iterdir()}
    r = _invoke("identify", "ch2_tap_test", "--out", str(paper), "--force")
    assert r.exit_code == 0 and _mine(paper) == before


def test_map_and_sweep_files_keep_to_the_rules(tmp_path: Path, monkeypatch):
    """`map --out` refuses a user's folder; a sweep's rows file or figure never replaces a
    user's file of that name (exit 2 before any point runs)."""
    monkeypatch.chdir(tmp_path)
    paper = tmp_path / "paper"
    _user_folder(paper)
    grid = ["--x", "controller.gains.k_fi=10,20", "--y", "plant.environment_params."
            "stiffness_N_per_m=13000", "--set", "duration_s=0.1", "--workers", "1"]  # fmt: skip
    r = _invoke("map", "ch6_fig6_2_integral", *grid, "--out", str(paper))
    assert r.exit_code == 2 and "did not write" in r.output, r.output
    fig = tmp_path / "fig.png"
    fig.write_bytes(b"a user's figure")
    r = _invoke("sweep", "press_soft", "--grid", "seed=1,2", "--set", "duration_s=0.1",
                "--workers", "1", "--figure", str(fig))  # fmt: skip
    assert r.exit_code == 2 and "fig.png" in r.output and fig.read_bytes() == b"a user's figure"
    assert not Path("out").exists()


def test_reproduce_refuses_a_users_folder_before_any_claim(tmp_path: Path, monkeypatch):
    """`reproduce --out` onto a user's folder exits 2 before running a claim."""
    from ddarm import reproduce

    paper = tmp_path / "paper"
    before = _user_folder(paper)
    ran: list[str] = []
    monkeypatch.setattr(reproduce, "run_claims", lambda *a, **k: ran.append("x") or [])
    r = _invoke("reproduce", "ch3", "--out", str(paper))
    assert r.exit_code == 2 and "did not write" in r.output and ran == [], r.output
    assert _mine(paper) == before


def test_a_write_interrupted_file_by_file_is_seen_and_repaired(tmp_path: Path, monkeypatch):
    """In a folder shared with a user's files, a kill part-way through replacing ddarm's files
    leaves the manifest saying "writing": readers refuse the folder (its files may mix two
    results), and the next write repairs it."""
    out = tmp_path / "o"
    assert _invoke("run", "press_soft", *SHORT, "--out", str(out)).exit_code == 0
    (out / "mine.txt").write_text("x")
    real = os.replace
    calls = {"n": 0}

    def dying(src, dst, *a, **k):
        if Path(dst).parent == out and Path(dst).name != outputs.MANIFEST:
            calls["n"] += 1
            if calls["n"] == 2:
                raise KeyboardInterrupt  # as a kill between two files would
        return real(src, dst, *a, **k)

    monkeypatch.setattr(os, "replace", dying)
    with pytest.raises(KeyboardInterrupt):
        RunLog.load(out).save(out)
    monkeypatch.setattr(os, "replace", real)
    assert json.loads((out / outputs.MANIFEST).read_text())["state"] == "writing"
    with pytest.raises(InputError, match="stopped while writing"):
        RunLog.load(out)
    assert _invoke("run", "press_soft", *SHORT, "--out", str(out)).exit_code == 0
    outputs.check_complete(out)
    assert (out / "mine.txt").read_text() == "x"


def test_a_killed_writers_staging_folder_is_listed_and_swept(tmp_path: Path):
    """A staging folder left by a dead process is listed by `ddarm list --stale` and removed
    by the next command writing beside it; a folder of the same pattern without ddarm's mark
    that holds something, or of a live process, is never touched."""
    out = tmp_path / "out"
    out.mkdir()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    pid = int(dead.stdout)
    left = out / f".press_soft.partial-{pid}-0123abcd"
    left.mkdir()
    (left / ".ddarm-staging").touch()
    (left / "run.npz").write_bytes(b"x" * 1000)
    lookalike = out / f".mine.partial-{pid}-89abcdef"
    lookalike.mkdir()  # no ddarm mark, and a file in it: not ddarm's
    (lookalike / "mine.txt").write_text("keep")
    alive = out / f".other.partial-{os.getpid()}-00000000"
    alive.mkdir()
    (alive / ".ddarm-staging").touch()
    r = subprocess.run([sys.executable, "-m", "ddarm", "list", "--stale", str(out)],
                       capture_output=True, text=True, check=False)  # fmt: skip
    assert r.returncode == 0 and left.name in r.stderr, r.stderr
    assert lookalike.name not in r.stderr and alive.name not in r.stderr
    r = _invoke("run", "press_soft", *SHORT, "--out", str(out / "x"))
    assert r.exit_code == 0, r.output
    assert not left.exists() and alive.is_dir()
    assert (lookalike / "mine.txt").read_text() == "keep"


def test_manifest_damage_is_bad_input(tmp_path: Path):
    """A damaged manifest: ddarm can no longer tell its files from others, so the folder is
    refused, naming the manifest (exit 2), even with --force."""
    out = tmp_path / "o"
    assert _invoke("run", "press_soft", *SHORT, "--out", str(out)).exit_code == 0
    for damage in (b"", b"{", b'{"files": "run.npz"}', b'{"files": ["../../etc/passwd"]}'):
        (out / outputs.MANIFEST).write_bytes(damage)
        for extra in ([], ["--force"]):
            r = _invoke("run", "press_soft", *SHORT, "--out", str(out), *extra)
            assert r.exit_code == 2 and outputs.MANIFEST in r.output, (damage, r.output)
            assert "Traceback" not in r.output
    with np.load(out / "run.npz") as z:
        assert "t_s" in z.files  # untouched
