"""§7.5.1: the smallest α that keeps a rectangle across the path free of an uphill minimum,
verified by a grid-resolution minimum finder (see ``ddarm.potentials.min_alpha``)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import Phase, given, settings
from hypothesis import strategies as st

from ddarm.potentials.min_alpha import AcrossThePath, depression, grid_minima, minimum_alpha


def _box(config: AcrossThePath) -> tuple[np.ndarray, np.ndarray]:
    r = max(config.length, config.distance) + 1.0
    return np.array([-r, -r]), np.array([r, r])


def _spurious(config: AcrossThePath, alpha: float, resolution: float, angle: float = 0.0):
    """Grid minima other than the well's own (which sits near the goal, below the obstacle)."""
    lo, hi = _box(config)
    m = grid_minima(config.field(alpha, angle), lo, hi, resolution)
    goal = np.array([0.0, -config.distance])
    return m[np.linalg.norm(m - goal, axis=1) > 0.5]


@pytest.mark.parametrize("well", ["conical", "quadratic"])
def test_minimum_alpha_removes_the_uphill_minimum(well):
    """At α_min the depression is one resolution step wide (2 x* = δ); the grid finder at
    that resolution sees only the goal's minimum, and at 0.9 α_min it sees the uphill one on
    the axis, beyond the rectangle's far side."""
    cfg = AcrossThePath(length=2.0, thickness=0.5, distance=1.75, well=well)
    delta = 0.01
    a = minimum_alpha(cfg, delta)
    assert depression(cfg, a).width == pytest.approx(delta, rel=1e-3)
    assert len(_spurious(cfg, a, delta)) == 0
    below = _spurious(cfg, 0.9 * a, delta)
    assert len(below) == 1, below
    assert abs(below[0, 0]) < delta / 2 and below[0, 1] > cfg.thickness / 2


def test_depression_narrows_as_alpha_grows():
    """x*(α) falls monotonically: α is what makes the isopotentials round at y*."""
    cfg = AcrossThePath(length=2.0, thickness=0.5, distance=1.75)
    widths = [depression(cfg, a).width for a in (5.0, 7.0, 10.0, 15.0)]
    assert all(np.diff(widths) < 0), widths


# each example costs seconds (α_min by Brent, then a 300 × 300 grid): no shrinking phase
@settings(max_examples=5, deadline=None, phases=[Phase.explicit, Phase.reuse, Phase.generate])
@given(
    length=st.floats(1.0, 2.0),
    thickness=st.floats(0.4, 0.8),
    distance=st.floats(1.5, 2.5),
    angle=st.floats(0.0, np.pi),
    well=st.sampled_from(["conical", "quadratic"]),
)
def test_no_local_minimum_at_or_above_minimum_alpha(length, thickness, distance, angle, well):
    """For a random rectangle, well distance and orientation, α_min of the worst case
    (across the path) leaves the field with the goal's minimum alone at resolution δ.

    The domain keeps thickness ≥ 0.2 length and the well ≥ 1.5 away: for a thin bar close
    to the well (2 × 0.36 at 1.25, A = ℓ = 1) no α up to 100 narrows the depression, because
    a larger α also pulls y* towards the flat face; such an obstacle needs a larger A."""
    cfg = AcrossThePath(length=length, thickness=thickness, distance=distance, well=well)
    delta = 0.02
    a = minimum_alpha(cfg, delta)
    assert len(_spurious(cfg, a, delta, angle)) == 0
