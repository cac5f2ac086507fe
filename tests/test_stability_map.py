"""Stability maps (issue 14, part 3): ``ddarm map`` simulates a grid of two keys and draws a
metric as a heat map with the continuous model's boundary; its points go through the sweep's
results file, so a map loses nothing either."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from ddarm.analysis.laws import stability_limit_gain
from ddarm.batch.stability_map import continuous_boundary
from ddarm.cli.app import app
from ddarm.run.models import params_from_scenario

HOLD = ["duration_s=1.5", "reference.force.segments=[{start_s=0.0, force_N=20.0}]"]
SETS = [a for s in HOLD for a in ("--set", s)]
K3 = "plant.environment_params.stiffness_N_per_m"


def test_a_map_writes_its_heat_map_table_and_rows(tmp_path, monkeypatch):
    """A 3 × 2 map of P: map.png, map.csv with one line per point, map.jsonl; the growth
    rate is negative at a small gain and the high gain on the stiffer surface is unstable."""
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(
        app,
        ["map", "ch6_fig6_1_proportional", "--x", "controller.gains.k_fp=0.2,0.5,0.9",
         "--y", f"{K3}=13000,40000", *SETS, "--workers", "2", "--json"],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    rows = json.loads(r.stdout)
    assert len(rows) == 6
    out = tmp_path / "out" / "map_ch6_fig6_1_proportional"
    png = (out / "map.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 10_000
    with open(out / "map.csv") as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 6 and "force_growth_rate_per_s" in table[0]
    by = {(float(t["controller.gains.k_fp"]), float(t[K3])): t for t in table}
    assert float(by[(0.2, 13000.0)]["force_growth_rate_per_s"]) < 0
    assert by[(0.9, 40000.0)]["stable"] == "False"
    (rows_file,) = out.glob("map-*.jsonl")  # named by the map's digest
    assert len(rows_file.read_text().splitlines()) == 6


def test_the_continuous_boundary_is_the_models_limit_at_each_k3():
    """The boundary drawn over a map is :func:`stability_limit_gain` of the scenario's
    fourth-order plant at each k3 (the soft surface: 1.21, as ddarm analyze gives)."""
    ys, limits = continuous_boundary(
        "ch6_fig6_1_proportional", "controller.gains.k_fp", K3, [13000.0, 40000.0], HOLD
    )
    assert list(ys) == [13000.0, 40000.0]
    for k3, lim in zip(ys, limits, strict=True):
        p = params_from_scenario("ch6_fig6_1_proportional", [*HOLD, f"{K3}={k3}"])
        assert lim == pytest.approx(stability_limit_gain("proportional", p.tf_fourth_order()))
    assert limits[0] == pytest.approx(1.2055, abs=1e-3)
    assert limits[1] < limits[0]  # a stiffer surface: a lower limit
    assert continuous_boundary("ch6_fig6_1_proportional", "seed", K3, [1.0], HOLD) is None


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--metric", "colour"], "--metric colour"),
        (["--x", "seed=1,2", "--y", "seed=3,4"], "two keys"),
        (["--workers", "0"], "--workers 0"),
        (["--resume", "--fresh"], "choose one"),
        (["--x", "controller.gains.k_fp=0.2,0.2", "--y", f"{K3}=13000"], "given twice"),
        (
            ["--x", "controller.gains.k_fp=0.2,0.5", "--y", "plant.environment=soft,steel_z"],
            "axes are numbers",
        ),
    ],
)
def test_bad_map_input_exits_2(tmp_path, monkeypatch, args, words):
    monkeypatch.chdir(tmp_path)
    base = ["map", "ch6_fig6_1_proportional"]
    if "--x" not in args:
        base += ["--x", "controller.gains.k_fp=0.2,0.5", "--y", f"{K3}=13000"]
    r = CliRunner().invoke(app, [*base, *args, *SETS])
    assert r.exit_code == 2 and words in r.output, r.output


def test_the_growth_rate_crosses_zero_between_the_stable_and_unstable_gains():
    """The metric a map draws by default: the hold's ring decays (σ < 0) at K_fi 20 and grows
    (σ > 0) at 30 on the soft surface, the stable flag agreeing."""
    from ddarm.run import loop
    from ddarm.scenario import load_scenario

    sig = {}
    for k in (20.0, 30.0):
        sets = [f"controller.gains.k_fi={k}", "duration_s=2.5", HOLD[1]]
        log = loop.run(loop.build(load_scenario("ch6_fig6_2_integral", sets)))
        sig[k] = (log.metrics["force_growth_rate_per_s"], log.metrics["stable"])
    assert sig[20.0][0] < 0 and sig[20.0][1]
    assert sig[30.0][0] > 0 and not sig[30.0][1]
    assert np.isfinite(sig[30.0][0])
