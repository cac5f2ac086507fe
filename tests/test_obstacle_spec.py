"""The one obstacle spec and field builder (``ddarm.potentials.spec``): both scenario kinds, the
planar arms' and the DD Arm II's potential-field law, use the same spec type and build through
the same builder; the spec validates its own fields."""

from __future__ import annotations

import ast
import math
import typing
from pathlib import Path

import numpy as np
import pytest
from pydantic import TypeAdapter, ValidationError

import ddarm
from ddarm import planar
from ddarm.control.potential_field import PotentialFieldController, PotentialFieldGains
from ddarm.planar import load_planar_scenario
from ddarm.planar.scenario import PlanarScenario
from ddarm.potentials import ConicalWell, Obstacle, QuadraticWell, spec
from ddarm.potentials.spec import ObstacleSpec
from ddarm.scenario import load_scenario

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
    for path in (SRC / "planar").glob("*.py"):
        tree = ast.parse(path.read_text())
        imported = {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)} | {
            a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names
        }
        assert not any(m == "ddarm.viz" or m.startswith("ddarm.viz.") for m in imported), path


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


_VALID_DIMENSIONS = {
    "rectangle": {"width": 0.2, "height": 0.1},
    "trapezoid": {"width": 0.2, "height_left": 0.1, "height_right": 0.05},
    "triangle": {"width": 0.2, "height_left": 0.1},
    "box": {"width": 0.2, "height": 0.1, "depth": 0.3},
    "wedge": {"width": 0.2, "height_left": 0.1, "height_right": 0.0, "depth": 0.3},
    "pyramid": {"width": 0.2, "base": 0.1},
    "cone": {"radius": 0.1, "height": 0.2},
    "ellipsoid": {"semi_axes": [0.1, 0.2, 0.3]},
}


def _spec(shape, dimensions):
    centre = [0.0, 0.0] if shape in spec.SHAPES_2D else [0.0, 0.0, 0.0]
    raw = {"shape": shape, "centre": centre, "dimensions": dimensions}
    return TypeAdapter(ObstacleSpec).validate_python(raw)


def test_every_shape_has_a_member_of_the_dimensions_union():
    """The union has one member per shape, told apart by its ``shape`` tag, and the table of
    keys is read from the members."""
    members = typing.get_args(typing.get_args(spec.Dimensions)[0])
    assert sorted(m.__name__.removesuffix("Dimensions").lower() for m in members) == sorted(
        spec.SHAPES
    )
    assert set(_VALID_DIMENSIONS) == set(spec.SHAPES)
    for shape, dims in _VALID_DIMENSIONS.items():
        required, _ = spec.DIMENSIONS[shape]
        assert set(required) <= set(dims), shape


@pytest.mark.parametrize("shape", sorted(_VALID_DIMENSIONS))
def test_dimensions_are_stored_as_their_members_values(shape):
    """Valid dimensions come back as floats (integers taken), optional ones filled in."""
    o = _spec(shape, _VALID_DIMENSIONS[shape])
    required, optional = spec.DIMENSIONS[shape]
    assert set(o.dimensions) == {*required, *optional}
    flat = [v for d in o.dimensions.values() for v in (d if isinstance(d, tuple) else (d,))]
    assert all(type(v) is float for v in flat)
    assert spec.build_obstacle(o).shape is not None


_WRONG = [
    ("a string", "0.1", "must be a valid number"),
    ("a boolean", True, "must be a valid number"),
    ("NaN", math.nan, "must be a finite number"),
    ("infinity", math.inf, "must be a finite number"),
    ("a negative", -0.1, "must be greater than"),
    ("a table", {"x": 1}, "must be a valid number"),
]


@pytest.mark.parametrize(("what", "value", "words"), _WRONG, ids=[w[0] for w in _WRONG])
@pytest.mark.parametrize("shape", sorted(_VALID_DIMENSIONS))
def test_each_dimension_is_validated_by_its_shapes_member(shape, what, value, words):
    """Every key of every shape refuses a wrong value, naming the key and what it must be."""
    for key in _VALID_DIMENSIONS[shape]:
        wrong = [value, 0.1, 0.1] if key == "semi_axes" else value
        with pytest.raises(ValidationError, match=rf"dimensions\.{key}(\.0)? {words}"):
            _spec(shape, {**_VALID_DIMENSIONS[shape], key: wrong})


@pytest.mark.parametrize("shape", sorted(_VALID_DIMENSIONS))
def test_dimensions_missing_or_unknown_keys_are_named(shape):
    dims = _VALID_DIMENSIONS[shape]
    first = next(iter(dims))
    with pytest.raises(ValidationError, match=f"missing {first}"):
        _spec(shape, {k: v for k, v in dims.items() if k != first})
    with pytest.raises(ValidationError, match="unknown colour"):
        _spec(shape, {**dims, "colour": 0.1})


@pytest.mark.parametrize("axes", [[0.1, 0.2], [0.1, 0.2, 0.3, 0.4]])
def test_an_ellipsoid_needs_three_semi_axes(axes):
    with pytest.raises(ValidationError, match=r"semi_axes needs 3 values"):
        _spec("ellipsoid", {"semi_axes": axes})


def test_an_apex_may_be_zero_but_a_base_may_not():
    assert _spec("wedge", _VALID_DIMENSIONS["wedge"]).dimensions["height_right"] == 0.0
    with pytest.raises(ValidationError, match=r"height_left must be greater than 0,"):
        _spec("wedge", {**_VALID_DIMENSIONS["wedge"], "height_left": 0.0})
