"""The one obstacle spec and field builder (``ddarm.potentials.spec``): both scenario kinds, the
planar arms' and the DD Arm II's potential-field law, use the same spec type and build through
the same builder; the spec validates its own fields."""

from __future__ import annotations

import ast
import typing
from pathlib import Path

import numpy as np
import pytest
from pydantic import TypeAdapter, ValidationError

import ddarm
from ddarm import planar
from ddarm.control.potential_field import PotentialFieldController, PotentialFieldGains
from ddarm.potentials import ConicalWell, Obstacle, QuadraticWell, spec
from ddarm.potentials.spec import ObstacleSpec
from ddarm.scenario import load_planar_scenario, load_scenario
from ddarm.scenario.planar import PlanarScenario

SRC = Path(ddarm.__file__).parent


def test_both_scenario_kinds_hold_the_one_spec_type():
    """The planar scenario's obstacles and the potential-field gains' obstacles are both
    ``ddarm.potentials.spec.ObstacleSpec``, as declared and as loaded."""
    assert PlanarScenario.model_fields["obstacles"].annotation == tuple[ObstacleSpec, ...]
    hints = typing.get_type_hints(PotentialFieldGains)
    assert hints["obstacles"] == tuple[ObstacleSpec, ...]
    planar_ob = load_planar_scenario("ch7_fig7_18_four_obstacles").obstacles[0]
    arm_ob = load_scenario("ch7_fig7_23_two_obstacles").gains.obstacles[0]
    approach_ob = load_scenario("full_task").gains.approach_gains["obstacles"][0]
    assert type(planar_ob) is ObstacleSpec and type(arm_ob) is ObstacleSpec
    assert type(TypeAdapter(ObstacleSpec).validate_python(approach_ob)) is ObstacleSpec


def test_both_kinds_build_through_the_one_builder(monkeypatch: pytest.MonkeyPatch):
    """Every obstacle of a planar scenario's field and of the potential-field law's fields is
    made by ``spec.build_obstacle``, each spec once, in order."""
    seen: list[tuple[ObstacleSpec, Obstacle]] = []
    original = spec.build_obstacle

    def recording(o: ObstacleSpec) -> Obstacle:
        seen.append((o, original(o)))
        return seen[-1][1]

    monkeypatch.setattr(spec, "build_obstacle", recording)
    sc = load_planar_scenario("ch7_fig7_18_four_obstacles")
    field = planar.scenario_field(sc)
    assert [o for o, _ in seen] == list(sc.obstacles)
    assert all(a is b for a, (_, b) in zip(field.obstacles, seen, strict=True))
    assert isinstance(field.wells[0], ConicalWell)

    seen.clear()
    gains = load_scenario("ch7_fig7_23_two_obstacles").gains
    ctrl = PotentialFieldController(gains)
    assert [o for o, _ in seen] == [o for o in gains.obstacles if not o.planar] + [
        o for o in gains.obstacles if o.planar
    ]
    built = (*ctrl.field.obstacles, *ctrl.field_xy.obstacles)
    assert all(a is b for a, (_, b) in zip(built, seen, strict=True))


def _defines(tree: ast.AST) -> set[str]:
    return {n.name for n in ast.walk(tree) if isinstance(n, ast.ClassDef | ast.FunctionDef)}


def test_no_second_schema_or_builder_and_no_planar_viz_import():
    """Only ``potentials/spec.py`` defines an obstacle spec or a spec-to-obstacle builder, and
    ``ddarm.planar`` imports nothing of ``ddarm.viz`` (no planar ↔ viz cycle)."""
    names = {"ObstacleSpec", "ObstacleConfig", "build_obstacle", "obstacle_field", "build_field"}
    for path in SRC.rglob("*.py"):
        if path == SRC / "potentials" / "spec.py":
            continue
        clash = _defines(ast.parse(path.read_text())) & names
        assert not clash, f"{path.relative_to(SRC)} defines {clash}"
    tree = ast.parse((SRC / "planar.py").read_text())
    imported = {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)} | {
        a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names
    }
    assert not any(m == "ddarm.viz" or m.startswith("ddarm.viz.") for m in imported)


def test_controller_well_is_the_potentials_well():
    """The law's conical well is ``ConicalWell`` (eq. 7.8): its force at an offset dx from the
    goal is −∇U, 2 k dx inside s and bounded at 2 k s outside; a quadratic one is −k dx."""
    g = PotentialFieldGains(well_k_N_per_m=150.0, well_s_m=0.1)
    ctrl = PotentialFieldController(g)
    assert isinstance(ctrl.well, ConicalWell)
    dx = np.array([[0.03, -0.04, 0.0], [0.3, 0.4, 0.0]])
    G = ctrl.well.potential_gradient_of_offset(dx)[1]
    np.testing.assert_allclose(G[0], 2 * 150.0 * dx[0])
    np.testing.assert_allclose(np.linalg.norm(G[1]), 2 * 150.0 * 0.1)
    goal = (0.1, 0.2, 0.3)
    well, points = ConicalWell(goal, k=150.0, s=0.1), dx + goal
    np.testing.assert_array_equal(
        well.potential_gradient(points)[1], well.potential_gradient_of_offset(points - goal)[1]
    )
    quad = PotentialFieldController(PotentialFieldGains(well="quadratic")).well
    assert isinstance(quad, QuadraticWell)
    assert PotentialFieldController(PotentialFieldGains(well="none")).well is None


@pytest.mark.parametrize(
    ("shape", "dimensions", "energy", "metric"),
    [
        ("rectangle", {"width": 1.0, "height": 0.5}, "firas", "euclidean"),
        ("box", {"width": 1.0, "height": 0.5, "depth": 0.2}, "firas", "euclidean"),
        ("triangle", {"width": 1.0, "height_left": 0.5}, "firas", "superquadric"),
        ("rectangle", {"width": 1.0, "height": 0.5}, "avoidance", "superquadric"),
    ],
)
def test_default_metric(shape, dimensions, energy, metric):
    """Unset, the metric is the true distance for FIRAS (eq. 7.9) where the shape has one
    (rectangle, box), the superquadric K otherwise."""
    centre = (0.0, 0.0) if shape != "box" else (0.0, 0.0, 0.0)
    o = ObstacleSpec(shape=shape, centre=centre, dimensions=dimensions, energy=energy)
    assert o.distance_metric == metric
    assert spec.build_obstacle(o).metric == metric


@pytest.mark.parametrize(
    ("raw", "words"),
    [
        ({"shape": "rectangle", "centre": [0, 0], "dimensions": {"width": 1}}, "missing height"),
        (
            {"shape": "rectangle", "centre": [0, 0], "dimensions": {"width": 1, "height": 1}}
            | {"orientation": [0.1, 0.0, 0.0]},
            "turns only in its plane",
        ),
        ({"shape": "box", "centre": [0, 0], "dimensions": {}}, "needs 3 values"),
        (
            {"shape": "triangle", "centre": [0, 0], "metric": "euclidean"}
            | {"dimensions": {"width": 1, "height_left": 1}},
            "true distance",
        ),
        (
            {"shape": "rectangle", "centre": [0, 0], "dimensions": {"width": -1, "height": 1}},
            "dimensions.width",
        ),
        ({"shape": "rectangle", "centre": [0, 0], "dimensions": {}, "colour": 1}, "colour"),
    ],
)
def test_spec_validates_its_fields(raw, words):
    """A wrong spec is refused by pydantic with a message naming what is wrong."""
    with pytest.raises(ValidationError, match=words):
        TypeAdapter(ObstacleSpec).validate_python(raw)


def test_planar_scenario_refuses_a_3d_obstacle():
    """A planar arm's scenario takes only 2D obstacles."""
    raw = {
        "kind": "planar",
        "name": "x",
        "start_joints_rad": [0.0, 1.0],
        "obstacles": [
            {
                "shape": "box",
                "centre": [0, 5, 0],
                "dimensions": {"width": 1, "height": 1, "depth": 1},
            }
        ],
    }
    with pytest.raises(ValidationError, match="obstacles are 2D"):
        PlanarScenario.model_validate(raw)
