"""Chapter 7: FIRAS traps, the superquadric potential does not (Figs. 7.13-7.15)."""

from __future__ import annotations

from ddarm.reproduce import ch7


def test_firas_traps_superquadric_reaches_the_goal():
    """In Figs. 7.13-7.15's field FIRAS holds the point mass approaching normal to the face
    in an uphill minimum, not the one from the side; the superquadric avoidance potential
    lets both reach the goal (see the claim's docstring)."""
    c = ch7.CLAIMS["firas_trap"][1]()
    assert c.passed, c.simulated


def test_euclidean_distance_is_flat_sided():
    """FIRAS's metric: the true distance to the rectangle, with its gradient."""
    import numpy as np

    from ddarm.reproduce.ch7 import RECT

    c = np.array(RECT.centre)
    r, g = RECT.euclidean_distance_gradient(c + np.array([[1.75, 0.0], [0.0, 1.0], [1.75, 1.0]]))
    np.testing.assert_allclose(r, [1.0, 0.5, np.hypot(1.0, 0.5)])
    np.testing.assert_allclose(g[0], [1.0, 0.0])
