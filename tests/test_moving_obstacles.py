"""Moving obstacles (thesis §8.3, issue 12): an obstacle follows timed waypoints or a
velocity, the field is updated from its pose every tick, and in ``full_task_moving`` the arm
keeps clear of a post that crosses its path, then completes the contact task."""

from __future__ import annotations

import numpy as np
import pytest

from ddarm.potentials.moving import MovingObstacle
from ddarm.potentials.spec import ObstacleMotion, ObstacleSpec, build_obstacle
from ddarm.reproduce.claims import run_cached
from ddarm.scenario import load_scenario


def test_motion_by_waypoints_and_by_velocity():
    w = ObstacleMotion(waypoints=((1.0, 0.0, 0.0, 0.3), (3.0, 0.2, 0.4, 0.3)))
    np.testing.assert_allclose(w.centre_at(0.0, (9, 9, 9)), [0.0, 0.0, 0.3])  # first, held
    np.testing.assert_allclose(w.centre_at(2.0, (9, 9, 9)), [0.1, 0.2, 0.3])  # linear
    np.testing.assert_allclose(w.centre_at(5.0, (9, 9, 9)), [0.2, 0.4, 0.3])  # last, held
    v = ObstacleMotion(velocity=(0.1, 0.0), start_s=1.0, stop_s=2.0)
    np.testing.assert_allclose(v.centre_at(0.5, (1.0, 2.0)), [1.0, 2.0])
    np.testing.assert_allclose(v.centre_at(1.5, (1.0, 2.0)), [1.05, 2.0])
    np.testing.assert_allclose(v.centre_at(9.0, (1.0, 2.0)), [1.1, 2.0])


@pytest.mark.parametrize(
    ("motion", "message"),
    [
        ({}, "needs waypoints"),
        ({"velocity": (0.1, 0.0, 0.0), "waypoints": ((0.0, 1.0, 1.0, 1.0),)}, "not both"),
        ({"waypoints": ((1.0, 0.0, 0.0, 0.0), (0.5, 0.0, 0.0, 0.0))}, "rise from 0"),
        ({"waypoints": ((0.0, 0.0, 0.0),)}, "needs 4 values"),
        ({"velocity": (0.1, 0.0)}, "velocity needs 3"),
        ({"velocity": (float("nan"), 0.0, 0.0)}, "finite"),
    ],
)
def test_a_bad_motion_is_refused_with_its_key(motion, message):
    with pytest.raises(ValueError, match=message):
        ObstacleSpec(
            shape="box",
            centre=(0.5, 0.1, 0.3),
            dimensions={"width": 0.1, "height": 0.1, "depth": 0.2},
            motion=ObstacleMotion(**motion),
        )


def test_the_field_follows_the_obstacle_every_tick():
    """The moving obstacle's force at a tick equals that of a fixed obstacle placed at the
    tick's centre (the oracle path), at several times of its crossing."""
    spec = ObstacleSpec(
        shape="box",
        centre=(0.28, 0.20, 0.36),
        dimensions={"width": 0.05, "height": 0.05, "depth": 0.3},
        alpha=10.0,
        motion=ObstacleMotion(waypoints=((1.5, 0.28, 0.20, 0.36), (5.0, 0.46, 0.20, 0.36))),
    )
    assert spec.motion is not None
    mov = MovingObstacle(build_obstacle(spec), spec.motion)
    x = np.array([0.39, 0.12, 0.36])
    warm = np.full(1, -1.0)
    for t in (0.0, 2.0, 3.5, 4.4, 6.0):
        placed = mov.at(t)
        K, dK = placed.shape.pseudo_distance_gradient(x[None, :], placed.alpha)  # scipy oracle
        _, dU = placed.energy(K, placed.alpha)
        np.testing.assert_allclose(mov.gradient_at(x, t, warm), dU[0] * dK[0], rtol=1e-8)


def test_full_task_moving_keeps_clear_and_completes_the_contact_task():
    """The post crosses the tool's way up to the well: K of the post, at its place at each
    tick, stays above 0 along the tool's path (and the fixed box's too), the tool passes
    within 10 cm of the post (it does cross the path), and the contact task completes as in
    full_task: impact, blend, force, no contact lost, 30 N held."""
    sc = load_scenario("full_task_moving")
    log = run_cached("full_task_moving")
    a = log.arrays
    specs = [ObstacleSpec(**o) for o in sc.gains.approach_gains["obstacles"]]
    fixed, post = specs
    assert post.motion is not None
    mov = MovingObstacle(build_obstacle(post), post.motion)
    t, x = a["t_s"], a["x_tool_world_m"]
    K_post = np.array([mov.at(ti).distance(xi[None, :])[0] for ti, xi in zip(t, x, strict=True)])
    assert K_post.min() > 0.0
    gap = min(np.abs(xi[:2] - mov.centre_at(ti)[:2]).max() for ti, xi in zip(t, x, strict=True))
    assert gap < 0.1
    assert build_obstacle(fixed).distance(x).min() > 0.0
    assert [s["to"] for s in log.switches] == ["impact", "blend", "force"]
    m = log.metrics
    assert m["contact_losses"] == 0 and m["peak_impact_force_N"] < 45.0
    assert abs(m["steady_force_meas_N"] - 30.0) < 1.0


def test_a_scenario_with_a_bad_motion_names_the_key_and_the_valid_ones(tmp_path):
    """An unknown key inside an obstacle's motion is named with its path and the motion's own
    keys; a waypoint of the wrong length says what a waypoint holds."""
    from ddarm.core.paths import find
    from ddarm.errors import ScenarioError

    text = find("scenario", "full_task_moving").read_text()
    good = "motion = { waypoints = [[1.5, 0.28, 0.20, 0.36], [5.0, 0.46, 0.20, 0.36]] }"
    assert good in text
    for bad, expected in (
        ("motion = { speed = 3.0 }", "expected one of: start_s, stop_s, velocity, waypoints"),
        ("motion = { waypoints = [[1.5, 0.28, 0.20]] }", "needs 4 values (t_s and 3 coordinates)"),
    ):
        path = tmp_path / "s.toml"
        path.write_text(text.replace(good, bad))
        with pytest.raises(ScenarioError) as err:
            load_scenario(str(path))
        assert "controller.gains.approach_gains.obstacles.1" in str(err.value)
        assert expected in str(err.value)
