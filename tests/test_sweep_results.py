"""Sweeps that lose nothing (issue 14, part 4): each finished point's row is appended to a
JSON Lines results file at once; a killed sweep keeps them and ``--resume`` runs only the
rest; a point whose worker dies is retried once alone, then marked failed, every other row
kept; ``--workers`` and COUNT are validated."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ddarm.batch.jobs import check_workers
from ddarm.batch.rows import Results
from ddarm.batch.sweep import parse_grid, sweep
from ddarm.cli.app import app
from ddarm.errors import InputError, ScenarioError

SCENARIO = "ch6_fig6_1_proportional"
SETS = ["duration_s=0.6"]
GRID = [("controller.gains.k_fp", [0.0, 0.25, 0.5, 0.75])]
SAME = ("status", "stable", "contact_losses", "peak_force_true_N", "steady_force_meas_N")


def _lines(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_each_row_is_on_disk_when_its_point_finishes(tmp_path):
    """At each progress call the file already holds as many whole rows as points done."""
    path = tmp_path / "r.jsonl"
    seen: list[tuple[int, int]] = []

    def progress(done: int, _n: int) -> None:
        seen.append((done, len(_lines(path))))

    rows = sweep(SCENARIO, GRID, SETS, workers=2, progress=progress, results=path)
    assert [d for d, _ in seen] == [1, 2, 3, 4]
    assert all(d == n for d, n in seen)
    on_disk = {r["controller.gains.k_fp"]: r for r in _lines(path)}
    for r in rows:
        assert {k: on_disk[r["controller.gains.k_fp"]][k] for k in SAME} == {k: r[k] for k in SAME}


def test_a_killed_sweep_keeps_its_rows_and_resume_runs_only_the_rest(tmp_path):
    """SIGKILL the sweep after two rows: both are whole on disk (a row cut by the kill is
    ignored); without --resume the unfinished file is kept (exit 2); --resume runs the other
    points only, and the rows equal an uninterrupted sweep's."""
    path = tmp_path / "r.jsonl"
    grid = "controller.gains.k_fp=0:0.75:4"
    cmd = [sys.executable, "-m", "ddarm", "sweep", SCENARIO, "--grid", grid, "--set",
           "duration_s=3", "--workers", "1", "--no-figures", "--results", str(path)]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.monotonic()
    while (not path.exists() or len(path.read_text().splitlines()) < 2) and proc.poll() is None:
        assert time.monotonic() - t0 < 120
        time.sleep(0.01)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    with open(path, "a") as fh:  # as if the kill had cut a row in the middle
        fh.write('{"controller.gains.k_fp": 0.5, "status": "o')
    kept = Results(path).read()
    assert 2 <= len(kept) < 4
    runner = CliRunner()
    args = ["sweep", SCENARIO, "--grid", grid, "--set", "duration_s=3", "--workers", "1",
            "--no-figures", "--results", str(path), "--json"]  # fmt: skip
    r = runner.invoke(app, args)
    assert r.exit_code == 2 and "--resume" in r.output
    ran: list[int] = []
    import ddarm.batch.sweep as sw

    real = sw.run_point

    def counting(*a, **k):
        ran.append(1)
        return real(*a, **k)

    sw.run_point = counting
    try:
        r = runner.invoke(app, [*args, "--resume"])
    finally:
        sw.run_point = real
    assert r.exit_code == 0, r.output
    assert len(ran) == 4 - len(kept)  # only the missing points ran
    resumed = json.loads(r.stdout)
    full = sweep(SCENARIO, [("controller.gains.k_fp", [0.0, 0.25, 0.5, 0.75])], ["duration_s=3"],
                 workers=1)  # fmt: skip
    assert [{k: x[k] for k in SAME} for x in resumed] == [{k: x[k] for k in SAME} for x in full]
    assert len(Results(path).read()) == 4
    r = runner.invoke(app, [*args[:-1], "--fresh"])  # starts again
    assert r.exit_code == 0 and len(Results(path).read()) == 4


KILLER = '''
import os, signal
from pathlib import Path
from ddarm.control.proportional import ProportionalForceController


class Killer(ProportionalForceController):
    """Kills its own process at reset: always at k_fp = 2, the first time at k_fp = 1."""

    law = "killer"

    def reset(self):
        super().reset()
        k = self.gains.k_fp
        marker = Path(os.environ["KILLER_MARKS"]) / f"{k}"
        if k >= 2.0 or (k >= 1.0 and not marker.exists()):
            marker.touch()
            os.kill(os.getpid(), signal.SIGKILL)
'''


def test_a_killed_worker_is_retried_once_then_its_point_is_failed(tmp_path, monkeypatch):
    """A worker killed at k_fp = 1 (once) and at k_fp = 2 (every time): the first point is
    retried and succeeds; the second is marked failed after its retry; the others are kept;
    the results file holds all four rows."""
    (tmp_path / "killer.py").write_text(KILLER)
    marks = tmp_path / "marks"
    marks.mkdir()
    monkeypatch.setenv("KILLER_MARKS", str(marks))
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "r.jsonl"
    grid = [("controller.gains.k_fp", [0.25, 1.0, 2.0, 0.5])]
    sets = ["duration_s=0.3", f'controller.law="{tmp_path / "killer.py"}:Killer"']
    rows = sweep(SCENARIO, grid, sets, workers=2, results=path)
    by = {r["controller.gains.k_fp"]: r for r in rows}
    assert [r["controller.gains.k_fp"] for r in rows] == [0.25, 1.0, 2.0, 0.5]
    assert by[0.25]["status"] == "ok" and by[0.5]["status"] == "ok"
    assert by[1.0]["status"] == "ok"  # retried alone, it ran
    assert by[2.0]["status"] == "failed" and "died twice" in by[2.0]["error"]
    assert len(Results(path).read()) == 4
    again = sweep(SCENARIO, grid, sets, workers=2, results=path, resume=True)
    resumed = {r["controller.gains.k_fp"]: bool(r.get("resumed")) for r in again}
    assert resumed == {0.25: True, 1.0: True, 2.0: False, 0.5: True}  # a dead worker's: rerun


def test_a_results_file_of_another_sweep_or_no_results_file_is_never_overwritten(tmp_path):
    """Without --fresh a results file is replaced only by the same sweep: one holding other
    points (a bigger sweep, say) or no rows at all (some other file) is refused."""
    path = tmp_path / "r.jsonl"
    sweep(SCENARIO, GRID, SETS, workers=1, results=path)
    with pytest.raises(InputError, match="another or an unfinished sweep"):
        sweep(SCENARIO, [(GRID[0][0], [0.0, 0.25])], SETS, workers=1, results=path)
    assert len(Results(path).read()) == 4
    sweep(SCENARIO, GRID, SETS, workers=1, results=path)  # the same sweep: replaced
    other = tmp_path / "notes.txt"
    other.write_text("my notes\n")
    with pytest.raises(InputError, match="no sweep rows"):
        sweep(SCENARIO, GRID, SETS, workers=1, results=other)
    assert other.read_text() == "my notes\n"


@pytest.mark.parametrize("workers", [0, -1, True])
def test_workers_must_be_at_least_one(workers):
    with pytest.raises(InputError, match="at least 1"):
        check_workers(workers)
    assert check_workers(None) >= 1 and check_workers(3) == 3


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("k=1:2:0", "COUNT must be a whole number"),
        ("k=1:2:2.5", "COUNT must be a whole number"),
        ("k=1:2:-3", "COUNT must be a whole number"),
        ("k=1:2:99999", "COUNT must be a whole number"),
        ("k=a:b:3", "START and STOP must be numbers"),
        ("k=1:nan:3", "must be finite"),
        ("k=1:2", "three numbers"),
        ("k=", "expected KEY"),
        ("k=1:2:1", "COUNT 1 takes START alone"),
        ("k=1:2:\u00b2", "COUNT must be a whole number"),
        ("k=1,nan", "must be finite"),
    ],
)
def test_grid_counts_and_bounds_are_validated(text, words):
    with pytest.raises(ScenarioError, match=words):
        parse_grid(text)


def test_the_command_line_refuses_bad_workers_and_both_resume_and_fresh(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    base = ["sweep", SCENARIO, "--grid", "controller.gains.k_fp=0,1"]
    r = runner.invoke(app, [*base, "--workers", "-1"])
    assert r.exit_code == 2 and "--workers -1" in r.output
    r = runner.invoke(app, [*base, "--resume", "--fresh"])
    assert r.exit_code == 2 and "choose one" in r.output


def test_a_changed_scenario_gets_a_results_file_of_its_own(tmp_path):
    """The default results file is named by the sweep and by its scenario as it resolves now:
    the same sweep finds its file again, and the same command on an edited scenario (or
    another ddarm) starts its own instead of being refused by rows it cannot take."""
    from ddarm.batch.rows import results_name
    from ddarm.core.paths import find

    path = tmp_path / "mine.toml"
    path.write_text(find("scenario", SCENARIO).read_text())
    first = results_name("sweep_mine", str(path), GRID, SETS)
    assert results_name("sweep_mine", str(path), GRID, SETS) == first
    path.write_text(path.read_text().replace("seed = ", "seed = 1") if "seed = " in
                    path.read_text() else path.read_text() + "\nseed = 7\n")  # fmt: skip
    assert results_name("sweep_mine", str(path), GRID, SETS) != first


def test_a_law_file_edited_during_a_sweep_fails_the_points_after_not_runs_them(tmp_path):
    """The law file changes after the first row: the points handed out after are failed rows
    saying so (their rows would not be the sweep's), never run with the edited law under the
    sweep's hash; the first row is kept."""
    law = tmp_path / "my_p.py"
    law.write_text(
        "from ddarm.control.proportional import ProportionalForceController\n"
        "class MyP(ProportionalForceController):\n    law = 'my_p'\n"
    )
    sets = ["duration_s=0.3", f'controller.law="{law}:MyP"']

    def edit(done: int, n: int) -> None:
        if done == 1:
            law.write_text(law.read_text() + "# edited\n")

    rows = sweep(SCENARIO, GRID, sets, workers=1, progress=edit)
    assert rows[0]["status"] == "ok"
    assert all(r["status"] == "failed" and "changed since the sweep started" in r["error"]
               for r in rows[1:])  # fmt: skip
