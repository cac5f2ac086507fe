"""Superquadric artificial potentials (thesis chapter 7): shapes, energies, wells, fields, and
the obstacle spec that builds them."""

from ddarm.potentials.energies import (
    Approach,
    Avoidance,
    ConicalWell,
    Firas,
    QuadraticWell,
    make_energy,
    make_well,
)
from ddarm.potentials.field import Field, Obstacle
from ddarm.potentials.shapes import (
    Box,
    Cone,
    Ellipsoid,
    Pyramid,
    Rectangle,
    Shape,
    Trapezoid,
    Triangle,
    Wedge,
)
from ddarm.potentials.spec import ObstacleSpec, build_field, build_obstacle

__all__ = [
    "Approach",
    "Avoidance",
    "Box",
    "Cone",
    "ConicalWell",
    "Ellipsoid",
    "Field",
    "Firas",
    "Obstacle",
    "ObstacleSpec",
    "Pyramid",
    "QuadraticWell",
    "Rectangle",
    "Shape",
    "Trapezoid",
    "Triangle",
    "Wedge",
    "build_field",
    "build_obstacle",
    "make_energy",
    "make_well",
]
