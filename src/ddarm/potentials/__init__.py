"""Superquadric artificial potentials (thesis chapter 7): shapes, energies, wells, fields."""

from ddarm.potentials.energies import Approach, Avoidance, ConicalWell, Firas, QuadraticWell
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
    "Pyramid",
    "QuadraticWell",
    "Rectangle",
    "Shape",
    "Trapezoid",
    "Triangle",
    "Wedge",
]
