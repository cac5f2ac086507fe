"""The chapter-7 figure helpers write their figures."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ddarm.potentials import Avoidance, Field, Obstacle, Rectangle
from ddarm.viz.planar_plots import contour_figure, surface_figure, tool_path_figure


def test_contour_surface_and_tool_path_figures(tmp_path: Path):
    ob = Obstacle(Rectangle(centre=(0.0, 0.0), width=2.0, height=1.0), Avoidance(1.0), 1.5)
    field = Field((ob,))
    paths = [
        contour_figure(field, (-3.0, -3.0), (3.0, 3.0), "contours", tmp_path / "c.png"),
        surface_figure(field, (-3.0, -3.0), (3.0, 3.0), "surface", tmp_path / "s.png"),
        tool_path_figure(
            np.column_stack([np.linspace(-2, 2, 600), np.full(600, 1.5)]),
            field,
            np.array([2.0, 1.5]),
            "path",
            tmp_path / "p.png",
        ),
    ]
    assert all(p.stat().st_size > 10_000 for p in paths)
