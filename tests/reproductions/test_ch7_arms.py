"""Chapter 7 on arms: the planar two- and three-link arms of §7.6 (Figs. 7.13-7.21) and the
DD Arm II in its horizontal plane (§7.7, Figs. 7.22-7.23, teleoperation)."""

from __future__ import annotations

import numpy as np
import pytest

from ddarm.reproduce import ch7


@pytest.mark.parametrize(
    "name",
    [
        "firas_arm",
        "superquadric_arm",
        "four_obstacles",
        "approach",
        "ddarm_one_obstacle",
        "ddarm_two_obstacles",
        "teleoperation",
    ],
)
def test_chapter7_claim(name):
    c = ch7.CLAIMS[name][1]()
    assert c.passed, c.simulated


def test_smallest_avoiding_alpha_two_link():
    """Fig. 7.16: not reproduced in value. The thesis' 4.4 belongs to an arm and obstacle
    whose dimensions it does not give; on this geometry (5-unit links, a 1.5 × 1 rectangle,
    A = 1, k = 3) the bisection finds α* = 1.51. The test asserts that value (to the
    bisection's 0.02 and a margin for the integration), the trap just below it, and the
    geometric stop just above it (the claim)."""
    a = ch7.smallest_avoiding_alpha("ch7_fig7_16_min_alpha_two_link")
    assert a == pytest.approx(1.51, abs=0.06)
    assert ch7.CLAIMS["min_alpha_two_link"][1]().passed


def test_smallest_avoiding_alpha_three_link():
    """Fig. 7.17: the three-link arm's α* is 1.83 here (thesis 3.76, geometry not given);
    just above it the redundant arm snakes round to the goal."""
    a = ch7.smallest_avoiding_alpha("ch7_fig7_17_min_alpha_three_link")
    assert a == pytest.approx(1.83, abs=0.06)
    assert ch7.CLAIMS["min_alpha_three_link"][1]().passed


def test_approach_contact_speed_is_energy_conservation():
    """With the surface potential at a fraction f of the energy the contact speed is
    √(1 − f) of the initial speed: the mechanism, checked over f."""
    for f in (0.5, 0.9, 0.99):
        _, r = ch7.planar_run("ch7_fig7_20_approach_rectangle", f"approach.energy_fraction={f}")
        assert r.contact_speed / r.initial_speed == pytest.approx(np.sqrt(1 - f), rel=0.03)
