"""Obstacles seen by a camera (``ddarm reproduce perception``): each test asserts the claim
of ``ddarm.reproduce.perception`` or what its sweep found, the runs shared (cached per
process)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ddarm.reproduce import Claim, perception
from ddarm.reproduce.gallery import images_for
from ddarm.scenario import load_scenario

CLAIMS = ["perception_predictor"]


def test_every_perception_claim_is_listed_here():
    """This file asserts every claim of the perception group, and no other."""
    assert list(perception.CLAIMS) == CLAIMS


def test_the_faster_post_keeps_its_path_and_its_arrival():
    """The override makes the post ``factor`` times as fast along the same waypoints, at its
    end at the same 5.0 s; at factor 1 it is the shipped scenario's post."""
    shipped = perception.post_spec(1.0)
    fast = perception.post_spec(8.0)
    assert shipped.motion is not None and fast.motion is not None
    w0, w8 = np.asarray(shipped.motion.waypoints), np.asarray(fast.motion.waypoints)
    np.testing.assert_array_equal(w8[:, 1:], w0[:, 1:])
    assert w8[-1, 0] == w0[-1, 0] == 5.0
    np.testing.assert_allclose(w8[-1, 0] - w8[0, 0], (w0[-1, 0] - w0[0, 0]) / 8.0)
    assert perception.post_speed_m_s(8.0) == pytest.approx(8 * 0.18 / 3.5)
    rs = load_scenario("full_task_moving", [perception.post_override(1.0)])
    assert rs.gains == load_scenario("full_task_moving").gains


def test_the_claims_figure_is_its_gallery_figure():
    """perception.1's figure file is paired with it in the gallery (and no other claim's)."""
    images = [Path("perception_1_clearance.png"), Path("contact_1_x.png"), Path("fig1_1.png")]
    c = Claim("perception.1", "", "", "", True)
    assert images_for(c, images) == [images[0]]


@pytest.mark.slow
@pytest.mark.parametrize("name", CLAIMS)
def test_perception_claim(name):
    """The claim's own bound (see its docstring in ddarm.reproduce.perception)."""
    _figure, fn = perception.CLAIMS[name]
    c = fn()
    assert c.passed, f"{c.figure} {c.claim}: simulated {c.simulated}"


@pytest.mark.slow
def test_the_sweep_what_the_camera_costs_at_each_speed():
    """At the shipped 5 cm/s the camera costs nothing (all three within 2 mm of each other);
    from 0.3 m/s the raw estimate's clearance falls below the tip sphere's 10 mm radius at
    every seed and then below zero, while the predictor's mean stays above it and at least
    10 mm above the raw estimate's, the true run keeping above 20 mm throughout."""
    slow = perception.speed_row(1.0)
    assert max(slow.raw_m + slow.kalman_m) - min(slow.raw_m + slow.kalman_m) < 0.002
    assert abs(slow.raw_mean_m - slow.true_m) < 0.002
    for factor in (6.0, 8.0):
        r = perception.speed_row(factor)
        assert max(r.raw_m) < perception.TIP_RADIUS_M
        assert r.kalman_mean_m > perception.TIP_RADIUS_M
        assert r.kalman_mean_m - r.raw_mean_m > 0.01
        assert r.true_m > 0.02
    assert perception.speed_row(8.0).raw_mean_m <= 0.0
