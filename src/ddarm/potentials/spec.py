"""An obstacle of an artificial-potential field as data, and the field it builds (thesis §7.4,
§7.6, §7.7): the one obstacle spec of the DD Arm II's potential-field law and of the planar-arm
scenarios, and the one builder from specs to :class:`~ddarm.potentials.field.Obstacle` and
:class:`~ddarm.potentials.field.Field`.

    { shape = "rectangle", centre = [0.47, 0.24], dimensions = { width = 0.12, height = 0.06 },
      orientation = [0.0, 0.0, 0.6], energy = "avoidance", A = 0.1, alpha = 20.0 }
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Annotated, Any, Literal, get_args

import numpy as np
import pydantic
from pydantic import BeforeValidator, ConfigDict, TypeAdapter, ValidationError

import ddarm.potentials.shapes as shapes
from ddarm.potentials.energies import ENERGIES, make_energy
from ddarm.potentials.field import Field, Obstacle, Well

ShapeName = Literal[
    "box", "wedge", "pyramid", "cone", "ellipsoid", "rectangle", "trapezoid", "triangle"
]
EnergyName = Literal["avoidance", "approach", "firas"]
MetricName = Literal["superquadric", "euclidean"]

SHAPES: tuple[str, ...] = get_args(ShapeName)
SHAPES_2D = ("rectangle", "trapezoid", "triangle")
SHAPES_3D = tuple(s for s in SHAPES if s not in SHAPES_2D)
METRICS: tuple[str, ...] = get_args(MetricName)


def _required(f: dataclasses.Field[Any]) -> bool:
    return f.default is dataclasses.MISSING


_DIMENSIONS_CONFIG = ConfigDict(extra="forbid", frozen=True)
#: a half-extent or full extent of a shape [the arm's length unit]: finite and positive
Extent = Annotated[float, pydantic.Field(gt=0.0, allow_inf_nan=False, strict=True)]
#: an extent that may be zero: an apex (a wedge's or trapezoid's far side, a pyramid's top)
ApexExtent = Annotated[float, pydantic.Field(ge=0.0, allow_inf_nan=False, strict=True)]


def _array(value: object) -> object:
    """A TOML array for a tuple field (strict validation takes tuples only)."""
    return tuple(value) if isinstance(value, list) else value


@dataclass(frozen=True)
class RectangleDimensions:
    """A rectangle's full width (x) and height (y), eq. 7.12."""

    __pydantic_config__ = _DIMENSIONS_CONFIG
    shape: Literal["rectangle"]
    width: Extent
    height: Extent


@dataclass(frozen=True)
class TrapezoidDimensions:
    """A trapezoid's width (x) and its heights at its left and right ends (y), eq. 7.16."""

    __pydantic_config__ = _DIMENSIONS_CONFIG
    shape: Literal["trapezoid"]
    width: Extent
    height_left: Extent
    height_right: ApexExtent


@dataclass(frozen=True)
class TriangleDimensions:
    """A triangle: a trapezoid whose right height is zero, eq. 7.19."""

    __pydantic_config__ = _DIMENSIONS_CONFIG
    shape: Literal["triangle"]
    width: Extent
    height_left: Extent


@dataclass(frozen=True)
class BoxDimensions:
    """A box's width (x), height (y) and depth (z), eq. 7.21."""

    __pydantic_config__ = _DIMENSIONS_CONFIG
    shape: Literal["box"]
    width: Extent
    height: Extent
    depth: Extent


@dataclass(frozen=True)
class WedgeDimensions:
    """A wedge: a trapezoid extruded over ``depth`` (z), eq. 7.23."""

    __pydantic_config__ = _DIMENSIONS_CONFIG
    shape: Literal["wedge"]
    width: Extent
    height_left: Extent
    height_right: ApexExtent
    depth: Extent


@dataclass(frozen=True)
class PyramidDimensions:
    """A square pyramid of ``width`` (z, its height), ``base`` side and ``top`` side, eq. 7.25."""

    __pydantic_config__ = _DIMENSIONS_CONFIG
    shape: Literal["pyramid"]
    width: Extent
    base: Extent
    top: ApexExtent = 0.0


@dataclass(frozen=True)
class ConeDimensions:
    """A cone of base ``radius``, ``height`` and apex radius ``top_radius``, eq. 7.27."""

    __pydantic_config__ = _DIMENSIONS_CONFIG
    shape: Literal["cone"]
    radius: Extent
    height: Extent
    top_radius: ApexExtent = 0.0


@dataclass(frozen=True)
class EllipsoidDimensions:
    """An ellipsoid's three semi-axes (x, y, z), eq. 7.29."""

    __pydantic_config__ = _DIMENSIONS_CONFIG
    shape: Literal["ellipsoid"]
    semi_axes: Annotated[tuple[Extent, Extent, Extent], BeforeValidator(_array)]


#: the dimensions of every shape, one member per shape, told apart by ``shape``
Dimensions = Annotated[
    RectangleDimensions
    | TrapezoidDimensions
    | TriangleDimensions
    | BoxDimensions
    | WedgeDimensions
    | PyramidDimensions
    | ConeDimensions
    | EllipsoidDimensions,
    pydantic.Field(discriminator="shape"),
]
_DIMENSIONS_ADAPTER: TypeAdapter[Any] = TypeAdapter(Dimensions)
_MEMBERS: dict[str, type] = {
    "rectangle": RectangleDimensions,
    "trapezoid": TrapezoidDimensions,
    "triangle": TriangleDimensions,
    "box": BoxDimensions,
    "wedge": WedgeDimensions,
    "pyramid": PyramidDimensions,
    "cone": ConeDimensions,
    "ellipsoid": EllipsoidDimensions,
}
#: each shape's dimensions, the keywords of its class in :mod:`ddarm.potentials.shapes`:
#: (required, optional), read from the union's members
DIMENSIONS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    name: (
        tuple(f.name for f in dataclasses.fields(c) if f.name != "shape" and _required(f)),
        tuple(f.name for f in dataclasses.fields(c) if not _required(f)),
    )
    for name, c in _MEMBERS.items()
}
_EUCLIDEAN = ("rectangle", "box")  # constant half-extents: the shapes with a true distance

_CLASSES: dict[str, Callable[..., shapes.Shape]] = {
    "box": shapes.Box,
    "wedge": shapes.Wedge,
    "pyramid": shapes.Pyramid,
    "cone": shapes.Cone,
    "ellipsoid": shapes.Ellipsoid,
    "rectangle": shapes.Rectangle,
    "trapezoid": shapes.Trapezoid,
    "triangle": shapes.Triangle,
}


@dataclass(frozen=True)
class ObstacleMotion:
    """How an obstacle's centre moves (thesis §8.3: the obstacle's position updated in real
    time for the potential), in the arm's length unit and seconds. Either ``waypoints``,
    ``[[t_s, x, y(, z)], …]`` with times rising from 0: the centre is the first waypoint's
    until its time, linear between waypoints, the last's after it; or a constant
    ``velocity`` [unit/s] from ``start_s`` to ``stop_s`` (None: to the end), the centre
    being the obstacle's ``centre`` at ``start_s``."""

    __pydantic_config__ = ConfigDict(extra="forbid")

    waypoints: tuple[tuple[float, ...], ...] = ()
    velocity: tuple[float, ...] | None = None
    start_s: float = 0.0
    stop_s: float | None = None

    def __post_init__(self) -> None:
        if self.waypoints and self.velocity is not None:
            raise ValueError("motion takes waypoints or a velocity, not both")
        if not self.waypoints and self.velocity is None:
            raise ValueError("motion needs waypoints = [[t_s, x, y(, z)], …] or a velocity")
        _check_range("motion.start_s", self.start_s, 0.0, math.inf)
        if self.stop_s is not None:
            _check_range("motion.stop_s", self.stop_s, self.start_s, math.inf)
        for i, w in enumerate(self.waypoints):
            if not all(math.isfinite(v) for v in w):
                raise ValueError(f"motion.waypoints[{i}] must be finite numbers, got {list(w)}")
        times = [w[0] for w in self.waypoints]
        if times and (times[0] < 0 or any(b <= a for a, b in itertools.pairwise(times))):
            raise ValueError(f"motion.waypoints' times must rise from 0, got {times}")
        if self.velocity is not None and not all(math.isfinite(v) for v in self.velocity):
            raise ValueError(f"motion.velocity must be finite, got {list(self.velocity)}")

    def check_dimension(self, dim: int) -> None:
        """Every waypoint is (t, d coordinates) and the velocity has d components."""
        for i, w in enumerate(self.waypoints):
            if len(w) != dim + 1:
                raise ValueError(
                    f"motion.waypoints[{i}] needs {dim + 1} values (t_s and {dim} coordinates), "
                    f"got {list(w)}"
                )
        if self.velocity is not None and len(self.velocity) != dim:
            raise ValueError(f"motion.velocity needs {dim} values, got {list(self.velocity)}")

    def centre_at(self, t_s: float, centre: Sequence[float]) -> np.ndarray:
        """The centre (d,) at time ``t_s`` of an obstacle whose spec's centre is ``centre``."""
        if self.velocity is not None:
            stop = math.inf if self.stop_s is None else self.stop_s
            moving = min(max(t_s, self.start_s), stop) - self.start_s
            return np.asarray(centre, dtype=float) + moving * np.asarray(self.velocity)
        w = np.asarray(self.waypoints, dtype=float)
        return np.array([np.interp(t_s, w[:, 0], w[:, 1 + i]) for i in range(w.shape[1] - 1)])


#: The most obstacles a field may hold (a potential-field law's gains, a planar scenario): the
#: compiled superquadric K costs about 25 µs per obstacle per point evaluated, so 100 obstacles
#: take 2.5 ms of each 300 Hz tick (a run then goes at about real time, 0.75 s a simulated
#: second); far more would not finish a sweep.
MAX_OBSTACLES = 100


@dataclass(frozen=True)
class ObstacleSpec:
    """One obstacle: a 3D shape (``box``, ``wedge``, ``pyramid``, ``cone``, ``ellipsoid``,
    eqs. 7.21-7.30) or a 2D one (``rectangle``, ``trapezoid``, ``triangle``, eqs. 7.12-7.20:
    the planar arms' plane, or the DD Arm II's horizontal plane as a prism along z, §7.7).

    ``centre`` and ``dimensions`` are in the arm's length unit ([m] on the DD Arm II, the
    model's unit on the planar arms), ``centre`` (x, y) for a 2D shape; ``dimensions`` holds
    the shape's own keywords (:data:`DIMENSIONS`). ``orientation`` [rad] is x-y-z Euler
    angles; a 2D shape turns only in its plane, by the z angle. ``energy`` is ``avoidance``
    (eq. 7.31), ``approach`` (eq. 7.32) or ``firas`` (eq. 7.9), of height ``A`` [J on the arm]
    and with FIRAS' reach ``r0``; ``alpha`` is the α of eqs. 7.15 and 7.31. ``metric`` is the
    distance the energy is taken of: the superquadric pseudo-distance K or the true,
    flat-sided ``euclidean`` one (rectangles and boxes only); unset, it is the true one for
    FIRAS on a rectangle or a box (its own, eq. 7.9) and K otherwise. ``motion``
    (:class:`ObstacleMotion`) moves the centre over the run; the field follows it every
    tick."""

    __pydantic_config__ = ConfigDict(extra="forbid")

    shape: ShapeName
    centre: tuple[float, ...]
    dimensions: dict[str, Any]  # validated per shape as a member of Dimensions
    orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    energy: EnergyName = "avoidance"
    A: float = 0.1
    alpha: float = 7.0
    r0: float = 1.5
    metric: MetricName | None = None
    motion: ObstacleMotion | None = None

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"shape must be one of {', '.join(SHAPES)}, got {self.shape!r}")
        if self.energy not in ENERGIES:
            raise ValueError(f"energy must be one of {', '.join(ENERGIES)}, got {self.energy!r}")
        if self.metric is not None and self.metric not in METRICS:
            raise ValueError(f"metric must be one of {', '.join(METRICS)}, got {self.metric!r}")
        dim = 2 if self.planar else 3
        if len(self.centre) != dim:
            raise ValueError(f"centre of a {self.shape} needs {dim} values, got {self.centre}")
        if len(self.orientation) != 3:
            raise ValueError(f"orientation needs 3 angles (x-y-z), got {self.orientation}")
        if self.planar and any(self.orientation[:2]):
            raise ValueError(
                f"a {self.shape} turns only in its plane: orientation = [0, 0, angle], "
                f"got {self.orientation}"
            )
        self._check_dimensions()
        if isinstance(self.motion, dict):  # built from a scenario's raw table
            object.__setattr__(self, "motion", ObstacleMotion(**self.motion))
        if self.motion is not None:
            self.motion.check_dimension(dim)
        _check_range("A", self.A, 0.0, 1e4)
        _check_range("alpha", self.alpha, 0.0, 100.0, open_low=True)
        _check_range("r0", self.r0, 0.0, math.inf, open_low=True)
        if self.metric == "euclidean" and self.shape not in _EUCLIDEAN:
            raise ValueError(
                f"metric euclidean needs a shape with a true distance ({', '.join(_EUCLIDEAN)}), "
                f"got {self.shape}"
            )

    def _check_dimensions(self) -> None:
        """``dimensions`` validated as the shape's member of :data:`Dimensions` (each key
        present, known, a finite number in its range), and stored as that member's values
        (optional ones filled in)."""
        if not isinstance(self.dimensions, dict):
            raise ValueError(f"dimensions must be a table, got {self.dimensions!r}")
        required, optional = DIMENSIONS[self.shape]
        missing = [k for k in required if k not in self.dimensions]
        unknown = sorted(set(self.dimensions) - {*required, *optional})
        if missing or unknown:
            allowed = ", ".join([*required, *(f"{k} (optional)" for k in optional)])
            wrong = [f"missing {', '.join(missing)}"] if missing else []
            wrong += [f"unknown {', '.join(unknown)}"] if unknown else []
            raise ValueError(
                f"dimensions of a {self.shape} are {allowed}: {'; '.join(wrong)} "
                f"(got {', '.join(self.dimensions) or 'none'})"
            )
        try:
            member = _DIMENSIONS_ADAPTER.validate_python({**self.dimensions, "shape": self.shape})
        except ValidationError as e:
            raise ValueError("; ".join(_dimension_problem(err) for err in e.errors())) from None
        values = dataclasses.asdict(member)
        del values["shape"]
        object.__setattr__(self, "dimensions", values)

    @property
    def planar(self) -> bool:
        """A 2D shape: it acts in a plane (x, y)."""
        return self.shape in SHAPES_2D

    @property
    def distance_metric(self) -> str:
        """The metric in force: ``metric``, or its default (see the class)."""
        if self.metric is not None:
            return self.metric
        return (
            "euclidean" if self.energy == "firas" and self.shape in _EUCLIDEAN else "superquadric"
        )


def _dimension_problem(err: Any) -> str:
    """One of the union's errors as "dimensions.KEY must …, got VALUE"."""
    loc = [str(p) for p in err["loc"][1:]]  # the first is the member's tag, the shape
    if err["type"] in ("missing", "too_long") and len(loc) >= 1 and loc[0] == "semi_axes":
        return f"dimensions.semi_axes needs 3 values, got {list(err['input'])}"
    msg = str(err["msg"])
    msg = msg.replace("Input should be", "must be").replace("Input should", "must")
    if not msg.startswith("must"):
        msg = f"is wrong: {msg[:1].lower()}{msg[1:]}"
    return f"dimensions.{'.'.join(loc)} {msg}, got {err['input']!r}"


def _check_range(name: str, value: float, lo: float, hi: float, open_low: bool = False) -> None:
    ok = math.isfinite(value) and (lo < value if open_low else lo <= value) and value <= hi
    if not ok:
        raise ValueError(f"{name} must be in {'(' if open_low else '['}{lo}, {hi}], got {value}")


def build_obstacle(spec: ObstacleSpec) -> Obstacle:
    """The potentials' obstacle of ``spec``: its shape placed and turned (a 2D shape by the z
    angle), its energy (eqs. 7.9, 7.31, 7.32), α and metric."""
    orientation = spec.orientation[2] if spec.planar else spec.orientation
    shape = _CLASSES[spec.shape](centre=spec.centre, orientation=orientation, **spec.dimensions)
    energy = make_energy(spec.energy, spec.A, spec.r0)
    return Obstacle(shape, energy, alpha=spec.alpha, metric=spec.distance_metric)


def build_field(specs: Sequence[ObstacleSpec], wells: Sequence[Well] = ()) -> Field:
    """The field U = Σ obstacles + Σ wells of the specs' obstacles and ``wells``."""
    return Field(tuple(build_obstacle(o) for o in specs), tuple(wells))
