"""Sweeps: grid parsing, the product of grids, and `ddarm sweep --json`."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from ddarm.batch.sweep import grid_points, parse_grid
from ddarm.errors import ScenarioError


def test_parse_grid_forms():
    """START:STOP:COUNT gives evenly spaced values, ends included; V1,V2 gives a list."""
    assert parse_grid("controller.gains.k_fp=-0.75:1:8")[1] == [
        -0.75,
        -0.5,
        -0.25,
        0.0,
        0.25,
        0.5,
        0.75,
        1.0,
    ]
    assert parse_grid("seed=1,2,3") == ("seed", [1, 2, 3])
    with pytest.raises(ScenarioError):
        parse_grid("k_fp=1:2")
    with pytest.raises(ScenarioError):
        parse_grid("nokey")


def test_grid_points_are_the_product():
    """Two grids give every combination, in order."""
    pts = grid_points([("a", [1, 2]), ("b", [3, 4, 5])])
    assert len(pts) == 6 and pts[0] == {"a": 1, "b": 3} and pts[-1] == {"a": 2, "b": 5}


def test_cli_sweep_json_runs_in_parallel(tmp_path):
    """`ddarm sweep --json` prints one row per point with the point's values and metrics, and
    writes the figure with one panel per point."""
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "ddarm",
            "sweep",
            "press_soft",
            "--grid",
            "plant.ideal=true,false",
            "--set",
            "duration_s=0.5",
            "--workers",
            "2",
            "--json",
            "--figure",
            str(tmp_path / "sweep.png"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    assert [row["plant.ideal"] for row in rows] == [True, False]
    # the ideal plant has no open-loop deficit: 20 N against 18.6 N
    assert rows[0]["steady_force_true_N"] > rows[1]["steady_force_true_N"] + 1.0
    assert all("stable" in row and "contact_losses" in row for row in rows)
    assert all("_trace" not in row for row in rows)
    assert (tmp_path / "sweep.png").stat().st_size > 10_000


def test_cli_sweep_bad_value_exits_2():
    """A grid value that fails validation is reported before anything runs (exit code 2)."""
    r = subprocess.run(
        [sys.executable, "-m", "ddarm", "sweep", "press_soft", "--grid", "loop.rate_hz=-1,300"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 2 and "loop.rate_hz" in r.stderr
