"""Chapter 7: FIRAS traps, the superquadric potential does not (Figs. 7.14-7.15)."""

from __future__ import annotations

from ddarm.reproduce import ch7


def test_firas_traps_superquadric_reaches_the_goal():
    """From the same start FIRAS holds the point mass in an uphill minimum and the
    superquadric avoidance potential lets it reach the goal (see the claim's docstring)."""
    c = ch7.CLAIMS["firas_trap"][1]()
    assert c.passed, c.simulated


def test_euclidean_distance_is_flat_sided():
    """FIRAS's metric: the true distance to the rectangle, with its gradient."""
    import numpy as np

    from ddarm.reproduce.ch7 import RECT

    r, g = RECT.euclidean_distance_gradient(np.array([[1.25, 0.0], [0.0, 1.5], [1.25, 1.5]]))
    np.testing.assert_allclose(r, [1.0, 0.5, np.hypot(1.0, 0.5)])
    np.testing.assert_allclose(g[0], [1.0, 0.0])
