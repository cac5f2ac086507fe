"""The planar arms of §7.6: models, link torques, scenario validation and `ddarm run`."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from ddarm.errors import ScenarioError
from ddarm.planar import PlanarArm, influence_radius, load_planar_scenario, simulate_avoidance
from ddarm.potentials import Avoidance, Field, Obstacle, QuadraticWell, Rectangle


@pytest.mark.parametrize(("name", "links", "reach"), [("planar2", 2, 10.0), ("planar3", 3, 10.0)])
def test_models_reach_and_links(name, links, reach):
    """Fully stretched along x the tip is at the arm's reach; one link body per joint."""
    arm = PlanarArm.load(name)
    d = mujoco.MjData(arm.model)
    mujoco.mj_forward(arm.model, d)
    assert arm.n_links == links
    np.testing.assert_allclose(arm.joints_xy(d)[-1], [reach, 0.0], atol=1e-12)


def test_free_arm_goes_to_the_goal_in_a_well():
    """No obstacle: the tip settles at the well's centre (τ = Jᵀ F with damping)."""
    arm = PlanarArm.load("planar2")
    goal = np.array([3.0, 6.0])
    run = simulate_avoidance(arm, Field((), (QuadraticWell(tuple(goal), k=3.0),)), [0.3, 1.0], goal)
    assert run.final_distance < 1e-3


def test_influence_radius_bounds_the_force():
    """Outside the radius the obstacle's force is below the tolerance."""
    ob = Obstacle(Rectangle(centre=(0.0, 6.0), width=1.5, height=1.0), Avoidance(1.0), alpha=5.0)
    r = influence_radius(ob)
    ang = np.linspace(0, 2 * np.pi, 50)
    pts = np.array([0.0, 6.0]) + 1.01 * r * np.column_stack([np.cos(ang), np.sin(ang)])
    assert np.linalg.norm(ob.potential_gradient(pts)[1], axis=1).max() < 1e-4


def test_planar_scenario_errors_name_the_key(tmp_path: Path):
    """A wrong joint count and an obstacle's missing dimension are reported together, each
    under its key."""
    f = tmp_path / "bad.toml"
    f.write_text(
        'kind = "planar"\nname = "bad"\narm = "planar3"\nstart_joints_rad = [0.0, 1.0]\n'
        '[[obstacles]]\nshape = "rectangle"\ncentre = [0.0, 5.0]\ndimensions = { width = 1.0 }\n'
    )
    with pytest.raises(ScenarioError) as exc:
        load_planar_scenario(f)
    msg = str(exc.value)
    assert "start_joints_rad" in msg and "expected 3 angles" in msg
    assert "obstacles.0" in msg and "missing height" in msg


def test_cli_runs_a_planar_scenario(tmp_path: Path):
    r = subprocess.run(
        [
            *(sys.executable, "-m", "ddarm", "run", "ch7_fig7_20_approach_rectangle"),
            *("--out", str(tmp_path), "--json"),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["kind"] == "planar" and 0 < s["contact_speed_ratio"] < 1
    assert (tmp_path / "run.npz").is_file() and (tmp_path / "plots" / "path.png").is_file()
