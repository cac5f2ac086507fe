"""A camera between the moving obstacles and the potential field (``[perception]``, thesis
§8.3): the scenario table and its errors, the law reading the estimate and never the truth,
the logged centres and clearance, reproducibility, the general tick, and a saved run read
back."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ddarm.cli import app as cli
from ddarm.errors import ControllerFailedError, ScenarioError
from ddarm.potentials import Box, Rectangle
from ddarm.potentials.moving import MovingObstacle
from ddarm.results.perception import clearance_m
from ddarm.results.runlog import RunLog
from ddarm.run import compiled_tick, loop
from ddarm.scenario import load_scenario

SCENARIO = "full_task_moving"
#: through the post's crossing (about 4.7 s) and the contact (about 5.5 s)
SHORT = "duration_s=5.5"


def _run(*sets: str) -> RunLog:
    return loop.run(loop.build(load_scenario(SCENARIO, [SHORT, *sets])))


@pytest.fixture(scope="module")
def kalman() -> RunLog:
    return _run('perception.estimator="kalman"')


def test_a_scenario_without_perception_has_no_camera_and_the_same_hash_key_set():
    """Without ``[perception]`` the resolved scenario has no ``perception`` key (its hash is
    what it was before the table existed), the run no camera, and no camera columns."""
    rs = load_scenario(SCENARIO, ["duration_s=0.1"])
    assert rs.scenario.perception is None and "perception" not in rs.as_dict()
    sim = loop.build(rs)
    assert sim.perception is None
    log = sim.run()
    assert "obstacle_centre_est_world_m" not in log.arrays and "perception" not in log.metrics


def test_the_law_never_asks_the_obstacles_where_they_are_with_a_camera(monkeypatch):
    """With a camera, a run completes though the moving obstacle refuses to tell the law its
    centre (only the camera, from the spec's motion, samples the truth); without one the
    same refusal stops the run."""

    def truth(*_: object) -> None:
        raise AssertionError("the law read the truth")

    monkeypatch.setattr(MovingObstacle, "centre_at", truth)
    monkeypatch.setattr(MovingObstacle, "gradient_at", truth)
    monkeypatch.setattr(MovingObstacle, "at", truth)
    log = loop.run(
        loop.build(load_scenario(SCENARIO, ["duration_s=2.0", "perception.noise_m=0.0"]))
    )
    assert log.error is None
    failed = loop.run(loop.build(load_scenario(SCENARIO, ["duration_s=2.0"])))
    assert isinstance(failed.error, ControllerFailedError)


def test_a_perfect_camera_reproduces_the_true_run():
    """A camera of no latency, no noise, at the loop's 300 Hz, held (``raw``): the law sees
    the true centre at each tick (to the rounding of j / 300 against k · (1/300)), so the
    tool's path is the true run's to a micrometre."""
    true = _run()
    seen = _run(
        'perception.estimator="raw"', "perception.latency_s=0.0", "perception.noise_m=0.0",
        "perception.rate_hz=300.0",
    )  # fmt: skip
    np.testing.assert_allclose(
        seen.arrays["x_tool_world_m"], true.arrays["x_tool_world_m"], atol=1e-6
    )
    np.testing.assert_allclose(
        seen.arrays["obstacle_centre_est_world_m"],
        seen.arrays["obstacle_centre_true_world_m"],
        atol=1e-12,
    )


def test_the_log_holds_both_centres_and_the_clearance_from_the_true_post(kalman):
    """The camera's columns are (n, 1, 3) [m]: the true centre is the post's motion at each
    tick, the estimate the scenario's centre until the first frame arrives (t = 50 ms) and
    then within centimetres of the truth; metrics.perception's minimum clearance is the
    signed distance from the true tool tip to the true post, recomputed here."""
    sc = load_scenario(SCENARIO)
    post = next(o for o in sc.gains.phases[0].gains.obstacles if o.motion is not None)
    a = kalman.arrays
    t = a["t_s"]
    est, true = a["obstacle_centre_est_world_m"], a["obstacle_centre_true_world_m"]
    assert est.shape == true.shape == (len(t), 1, 3)
    expected = np.array([post.motion.centre_at(ti, post.centre) for ti in t])
    np.testing.assert_allclose(true[:, 0], expected, atol=1e-15)
    before = t < 0.05 - 1e-9
    np.testing.assert_array_equal(est[before, 0], np.broadcast_to(post.centre, (before.sum(), 3)))
    assert np.abs(est[~before, 0] - true[~before, 0]).max() < 0.05
    m = kalman.metrics["perception"]
    box = Box(centre=post.centre, **post.dimensions)
    c = clearance_m(box, a["x_tool_world_m"], true[:, 0])
    assert m["min_clearance_m"] == pytest.approx(c.min(), abs=1e-15)
    assert m["min_clearance_at_s"] == pytest.approx(t[np.argmin(c)])
    assert 0.0 < m["min_clearance_m"] < 0.1 and m["estimator"] == "kalman"
    assert m["frames_taken"] == math.floor((t[-1] - 0.05) * 30 + 1e-9) + 1
    assert m["frames_lost"] == 0 and 0.0 < m["estimate_rms_error_m"] < 0.02


def test_the_clearance_is_the_signed_distance_to_a_turned_box_or_rectangle():
    """Outside a face, the distance to it; beyond an edge or corner, the Euclidean distance
    to it; inside, minus the depth to the nearest face; in a box turned 90° about z its width
    and height swap; a rectangle measures the plane of the first two coordinates."""
    box = Box(centre=(0.0, 0.0, 0.0), width=0.2, height=0.1, depth=0.4)
    c0 = np.zeros((4, 3))
    pts = np.array([[0.15, 0.0, 0.0], [0.13, 0.09, 0.0], [0.13, 0.09, 0.24], [0.09, 0.0, 0.0]])
    np.testing.assert_allclose(
        clearance_m(box, pts, c0), [0.05, math.hypot(0.03, 0.04), math.sqrt(0.0009 + 0.0016 +
                                                                       0.0016), -0.01]
    )  # fmt: skip
    shifted = clearance_m(box, pts + 1.0, c0 + 1.0)
    np.testing.assert_allclose(shifted, clearance_m(box, pts, c0), atol=1e-12)
    turned = Box(centre=(0.0, 0.0, 0.0), width=0.2, height=0.1, depth=0.4,
                 orientation=(0.0, 0.0, math.pi / 2))  # fmt: skip
    np.testing.assert_allclose(clearance_m(turned, np.array([[0.0, 0.15, 0.0]]), c0[:1]), [0.05])
    rect = Rectangle(centre=(0.0, 0.0), width=0.2, height=0.1)
    np.testing.assert_allclose(clearance_m(rect, pts[:1], np.zeros((1, 2))), [0.05])


def test_the_camera_is_seeded_from_the_scenario_and_a_reset_draws_it_again():
    """The same seed gives the same estimates bit for bit; another seed (or a reset with
    one) other frames, while the true centres stay."""
    a = _run("duration_s=1.0", "perception.noise_m=0.002").arrays
    b = _run("duration_s=1.0", "perception.noise_m=0.002").arrays
    np.testing.assert_array_equal(
        a["obstacle_centre_est_world_m"], b["obstacle_centre_est_world_m"]
    )
    sim = loop.build(load_scenario(SCENARIO, ["duration_s=1.0", 'perception.estimator="raw"']))
    first = sim.run().arrays
    sim.reset(seed=99)
    other = sim.run().arrays
    assert not np.array_equal(
        first["obstacle_centre_est_world_m"], other["obstacle_centre_est_world_m"]
    )
    np.testing.assert_array_equal(
        first["obstacle_centre_true_world_m"], other["obstacle_centre_true_world_m"]
    )


def test_a_run_with_a_camera_takes_the_general_tick():
    """The camera's frames are Python arithmetic each tick: such a run never takes the
    compiled tick, and says so."""
    sim = loop.build(load_scenario(SCENARIO, ["duration_s=0.2", "perception.rate_hz=30.0"]))
    assert sim.perception is not None and not compiled_tick.compiles(sim)
    sim.run()
    assert sim.tick_path == "general"


def test_dropouts_are_counted_and_the_estimate_holds_or_predicts_through_them():
    """Half the frames lost in bursts of 4: about half are counted lost (of some 160 frames
    in some 40 bursts), and the predictor, running on through the gaps, stays within 3 cm
    RMS and 10 cm at worst of the 5 cm/s post (its own noise, every frame seen, is 13 mm RMS
    in 3D: 7.4 mm per axis, tests/test_camera.py)."""
    log = _run("perception.dropout_p=0.5", "perception.dropout_burst_frames=4.0")
    m = log.metrics["perception"]
    assert 0.3 < m["frames_lost"] / m["frames_taken"] < 0.7
    assert m["estimate_rms_error_m"] < 0.03 and m["estimate_max_error_m"] < 0.1


def test_a_saved_run_with_a_camera_reads_back(tmp_path, kalman):
    """run.npz's camera columns, (n, obstacles, 3), pass the reader's checks and come back
    equal; a column of the wrong shape is refused naming it."""
    kalman.save(tmp_path / "run")
    back = RunLog.load(tmp_path / "run")
    for key in ("obstacle_centre_est_world_m", "obstacle_centre_true_world_m"):
        np.testing.assert_array_equal(back.arrays[key], kalman.arrays[key])
    assert back.metrics["perception"] == json.loads(json.dumps(kalman.metrics["perception"]))
    from ddarm.results.runlog import read_arrays

    arrays = dict(kalman.arrays)
    arrays["obstacle_centre_est_world_m"] = arrays["obstacle_centre_est_world_m"][:, 0]
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(Exception, match="obstacle_centre_est_world_m"):
        read_arrays(tmp_path / "bad.npz")


@pytest.mark.parametrize(
    ("override", "key", "expected"),
    [
        ("perception.latency_s=2.0", "perception.latency_s", "less than or equal to 1"),
        ("perception.rate_hz=0.5", "perception.rate_hz", "greater than or equal to 1"),
        ('perception.noise_m="2mm"', "perception.noise_m", "valid number"),
        ('perception.estimator="ekf"', "perception.estimator", "'raw' or 'kalman'"),
        ("perception.exposure_s=0.01", "perception.exposure_s", "expected one of: dropout_burst"),
        ("perception.process_noise_m2_per_s3=0.0", "perception.process_noise_m2_per_s3",
         "greater than 0"),
        ("perception.dropout_p=0.9", "perception", "at least dropout_p / (1 - dropout_p) = 9"),
    ],
)  # fmt: skip
def test_a_bad_perception_key_names_the_file_the_key_and_what_it_expects(override, key, expected):
    """A wrong type, an out-of-range value, an unknown key or an unknown estimator is a
    ScenarioError naming the file, the key and what it takes (bursts too short for the lost
    share included)."""
    sets = [override] + (["perception.dropout_burst_frames=2.0"] if "dropout_p" in override else [])
    with pytest.raises(ScenarioError) as err:
        load_scenario(SCENARIO, sets)
    text = str(err.value)
    assert "full_task_moving.toml" in text and key in text and expected in text


def test_a_camera_with_nothing_moving_to_watch_is_refused():
    """``[perception]`` on a scenario whose potential field has no moving obstacle (or no
    potential field at all) is bad input naming ``perception`` and what it needs."""
    for name in ("full_task", "press_soft"):
        with pytest.raises(ScenarioError) as err:
            load_scenario(name, ["perception.latency_s=0.05"])
        assert "perception" in str(err.value) and "obstacle that has a motion" in str(err.value)


def test_the_schema_lists_the_perception_keys():
    """``ddarm schema perception`` lists every key of the table with its unit and default."""
    r = CliRunner().invoke(cli.app, ["schema", "perception", "--json"])
    assert r.exit_code == 0, r.output
    keys = {k["path"]: k for k in json.loads(r.stdout)}
    assert set(keys) >= {
        "perception.rate_hz", "perception.latency_s", "perception.noise_m",
        "perception.dropout_p", "perception.dropout_burst_frames", "perception.estimator",
        "perception.process_noise_m2_per_s3",
    }  # fmt: skip
    assert keys["perception.latency_s"]["unit"] == "s"
    assert keys["perception.latency_s"]["default"] == "0.05"
    assert keys["perception.process_noise_m2_per_s3"]["unit"] == "m²/s³"


def test_a_user_runs_a_camera_scenario_from_an_empty_folder(tmp_path: Path):
    """``ddarm run full_task_moving_camera --json`` from an empty folder: exit 0, the metric
    in the summary; an out-of-range latency: exit 2 naming the key, no traceback."""

    def ddarm(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-m", "ddarm", *args], cwd=tmp_path, capture_output=True,
            text=True, env=os.environ.copy(), timeout=300,
        )  # fmt: skip

    r = ddarm("run", "full_task_moving_camera", "--set", "duration_s=1.0", "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["metrics"]["perception"]["estimator"] == "kalman"
    assert len(list((tmp_path / "out").glob("full_task_moving_camera*/run.npz"))) == 1
    r = ddarm("run", "full_task_moving_camera", "--set", "perception.latency_s=-1", "--json")
    assert r.returncode == 2 and "perception.latency_s" in r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""


def test_a_table_becomes_an_override_text_that_reads_back_to_it():
    """``toml_value`` writes tables, arrays, strings, numbers and booleans as TOML inline
    values that ``--set`` reads back to the same data (a quoted key where it needs quotes);
    a non-finite number is refused."""
    from ddarm.scenario.overrides import parse_override, toml_value

    value = {"a": [1, 2.5, {"b": 'x"y', "c": True}], "d": [1e-05, -3.0], "two words": "z"}
    assert parse_override("k=" + toml_value(value)) == (["k"], value)
    with pytest.raises(ValueError, match="no TOML value"):
        toml_value(float("inf"))


def test_the_run_summary_prints_the_perception_metrics_as_a_table(tmp_path: Path):
    """``ddarm run``'s table shows metrics.perception as a table of its own, units in its
    rows' names, no Python reprs."""
    r = CliRunner().invoke(
        cli.app, ["run", "full_task_moving_camera", "--set", "duration_s=0.3", "--no-plots",
                  "--out", str(tmp_path / "run")],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    for repr_ in ("{'", "None", "np.float64"):
        assert repr_ not in r.output, r.output
    assert "min_clearance (m)" in r.output and "frames_lost" in r.output


def test_a_camera_run_recovered_from_its_checkpoint_is_the_run(tmp_path: Path):
    """A camera run's checkpoint (every chunk on disk, as a run killed while writing its
    outputs) recovers to the uninterrupted run: the camera's columns bit for bit, and
    metrics.perception, frame counts included (the camera replayed from the seed)."""
    from ddarm.results import checkpoint
    from ddarm.run import checkpointing

    sets = ("duration_s=2.5",)
    whole = loop.run(loop.build(load_scenario("full_task_moving_camera", list(sets))))
    sim = loop.build(load_scenario("full_task_moving_camera", list(sets)))
    folder = tmp_path / "out" / "cam.checkpoint"
    inv = checkpoint.Invocation("full_task_moving_camera", sets, str(tmp_path), "out/cam", None)
    ends = checkpoint.schedule(sim.n_ticks, 300.0)
    cp = checkpointing.Checkpointer(folder, sim, ends, inv)
    cp.start()
    sim.run(on_chunk=cp.chunk, chunk_ticks=ends)
    cp.close()
    old = os.getcwd()
    os.chdir(tmp_path)
    try:
        r = CliRunner().invoke(cli.app, ["recover", str(folder), "--json"])
    finally:
        os.chdir(old)
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["metrics"]["perception"] == json.loads(
        json.dumps(whole.metrics["perception"])
    )
    back = RunLog.load(tmp_path / "out" / "cam")
    for key in ("obstacle_centre_est_world_m", "obstacle_centre_true_world_m"):
        np.testing.assert_array_equal(back.arrays[key], whole.arrays[key])


def test_a_sweeps_rows_carry_the_perception_numbers_and_resume_from_them():
    """A sweep row of a camera run holds metrics.perception's numbers as perception.KEY
    columns (not a table, which a row read back refuses), and reads back as a valid row."""
    from ddarm.batch.rows import Row, row_of

    log = _run("duration_s=0.5", "perception.noise_m=0.002")
    row = row_of({"perception.noise_m": 0.002}, log.summary())
    assert row["perception.min_clearance_m"] == log.metrics["perception"]["min_clearance_m"]
    assert "perception" not in row and "perception.estimator" not in row
    row["scenario_hash"] = log.scenario_hash  # as the sweep adds it
    Row.model_validate(json.loads(json.dumps(row)), context={"point_keys": ["perception.noise_m"]})
