"""The compiled pseudo-distance (ddarm.potentials.compiled) against the scipy path it replaces,
which stays the oracle: 1e-10 relative in K and 1e-8 in ∇K over hypothesis-generated shapes,
poses and points, the surface and subnormal coordinates included.

Some shapes have several roots of K + 1 = Φ at a point (half-extents that scale with K; a thin
plate). K is the first root, the first contour through the point as K grows from the surface:
both paths bracket it the same way, and the tests check that it is a root and the first."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from test_potentials import shapes

from ddarm.potentials import Box, Rectangle
from ddarm.potentials.compiled import parameters, pseudo_distance_gradient


def _g(prm, q: np.ndarray, K: np.ndarray, alpha: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    """g(K) = Φ(q, K) − 1 − K at local coordinates q, for each K."""
    from ddarm.potentials.compiled import g_at

    return g_at(np.asarray(q, dtype=float), prm, np.asarray(K, dtype=float), alpha, 1.0)


def _local_q(prm, p: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    x = (p - prm.centre) @ prm.R
    return np.array([x[2], np.hypot(x[0], x[1])]) if prm.kind == 1 else x


def _agree(shape, pts: np.ndarray, alpha: float) -> None:  # type: ignore[no-untyped-def]
    """K and ∇K equal the oracle's (1e-10 relative in K, 1e-8 in ∇K relative to max(1, |∇K|)),
    and K is a root of g with no sign change of g on a fine grid below it: the first root."""
    K0, g0 = shape.pseudo_distance_gradient(pts, alpha)
    K1, g1 = pseudo_distance_gradient(shape, pts, alpha)
    np.testing.assert_allclose(K1, K0, rtol=1e-10, atol=1e-10)
    scale = np.maximum(1.0, np.linalg.norm(g0, axis=1))[:, None]
    np.testing.assert_allclose(g1 / scale, g0 / scale, rtol=0, atol=1e-8)
    prm = parameters(shape)
    for i in np.flatnonzero(K1 > 1e-6):
        q = _local_q(prm, pts[i])
        grid = np.linspace(0.0, K1[i], 401)[:-1]
        assert (_g(prm, q, grid, alpha) > 0).all(), "a root below K"
        assert abs(_g(prm, q, K1[i : i + 1], alpha)[0]) < 1e-9


@settings(max_examples=300, deadline=None, derandomize=True)
@given(shape=shapes(), alpha=st.floats(1.0, 20.0), seed=st.integers(0, 2**31))
def test_compiled_k_and_gradient_equal_the_scipy_oracle(shape, alpha, seed):
    """Random shapes, poses, α and points, near and far (inside too). The examples are drawn
    the same way on every run (derandomized), so that CI is reproducible."""
    rng = np.random.default_rng(seed)
    near = np.asarray(shape.centre) + rng.uniform(-1.5, 1.5, (30, shape.dim))
    far = np.asarray(shape.centre) + rng.uniform(-20, 20, (10, shape.dim))
    _agree(shape, np.vstack([near, far]), alpha)


@settings(max_examples=40, deadline=None)
@given(shape=shapes(), alpha=st.floats(1.0, 20.0), seed=st.integers(0, 2**31))
def test_points_on_the_surface_and_subnormal_coordinates(shape, alpha, seed):
    """Points on a face (K = 0 to rounding) and points with a subnormal local coordinate
    (whose 2n/q overflows while its weight underflows) agree with the oracle."""
    rng = np.random.default_rng(seed)
    prm = parameters(shape)
    d = shape.dim
    local = np.zeros((6, d))
    local[:, 0] = prm.offset[0]  # on the +x face's plane, at the centre line
    local[3:, 0] = prm.offset[0] * (1 + rng.uniform(0.01, 2.0, 3))
    local[3:, 1:] = 5e-324  # subnormal
    pts = local @ prm.R.T + prm.centre
    _agree(shape, pts, alpha)


def test_a_warm_start_finds_the_same_k_in_fewer_iterations():
    """Started from a nearby K (the last tick's), Newton needs fewer steps, and lands on the
    same K and ∇K."""
    from ddarm.potentials.compiled import pseudo_distance_gradient_kernel

    box = Box(centre=(0.0, 0.0, 0.0), orientation=(0.1, 0.2, 0.3), width=1, height=0.4, depth=0.7)
    prm = parameters(box)
    pts = np.array([[1.5, 0.3, 0.2], [0.2, 2.0, -1.0]])
    K_cold, g_cold = np.empty(2), np.empty((2, 3))
    cold = pseudo_distance_gradient_kernel(pts, *prm, 7.0, 1.0, np.full(2, -1.0), K_cold, g_cold, 1)
    K_warm, g_warm = np.empty(2), np.empty((2, 3))
    warm = pseudo_distance_gradient_kernel(pts + 1e-4, *prm, 7.0, 1.0, K_cold, K_warm, g_warm, 1)
    K_ref, g_ref = pseudo_distance_gradient(box, pts + 1e-4, 7.0)
    np.testing.assert_allclose(K_warm, K_ref, rtol=1e-12)
    np.testing.assert_allclose(g_warm, g_ref, rtol=1e-10)
    assert warm < cold


def _roots(prm, q: np.ndarray, alpha: float, top: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The sign changes of g on a fine grid over [0, top]: the roots of K + 1 = Φ."""
    grid = np.linspace(0.0, top, 30001)
    return grid[np.flatnonzero(np.diff(np.sign(_g(prm, q, grid, alpha))))]


def test_a_narrow_dip_below_zero_is_found():
    """Hypothesis found this cone point: g < 0 only on [0.0179, 0.0241], which the 12-point
    scan stepped over (to a root at 0.436); the 24-point scan brackets it."""
    from ddarm.potentials import Cone

    cone = Cone(centre=(0.0, 0.0, 0.0), orientation=(0.703125, 0.0, 2.046875), radius=1.78125,
                height=1.09765625, top_radius=0.0)  # fmt: skip
    prm = parameters(cone)
    q = np.array([-0.59814802, 0.94201099])
    p = (np.array([q[1], 0.0, q[0]]) @ prm.R.T + prm.centre)[None, :]  # r = q[1], z = q[0]
    assert np.allclose(_local_q(prm, p[0]), q)
    roots = _roots(prm, q, 16.0, 0.5)
    assert len(roots) == 3 and roots[0] < 0.02
    K, _ = pseudo_distance_gradient(cone, p, 16.0)
    assert abs(K[0] - roots[0]) < 1e-4
    _agree(cone, p, 16.0)


def test_the_first_of_several_roots_is_k():
    """Where g has several roots the scan brackets the first. Half-extents that scale with K
    can still give several (3 of 4500 random points over sloped shapes): a trapezoid
    hypothesis found has three at a point (0.057, 0.40 and 0.44). K is the first, on both
    paths."""
    from ddarm.potentials import Trapezoid

    trap = Trapezoid(
        centre=(0.0, 0.0), orientation=1.875, width=0.53125, height_left=1.0, height_right=1.625
    )
    prm = parameters(trap)
    p = np.random.default_rng(24170).uniform(-1.5, 1.5, (30, 2))[:1]
    roots = _roots(prm, _local_q(prm, p[0]), 1.875, 2.0)
    assert len(roots) == 3
    K, _ = pseudo_distance_gradient(prm, p, 1.875)
    assert abs(K[0] - 0.0571905) < 1e-6 and abs(K[0] - roots[0]) < 1e-4
    assert abs(_g(prm, _local_q(prm, p[0]), K, 1.875)[0]) < 1e-12
    _agree(trap, p, 1.875)


@settings(max_examples=60, deadline=None)
@given(
    dims=st.lists(st.floats(0.02, 2.0), min_size=3, max_size=3),
    alpha=st.floats(1.0, 20.0),
    seed=st.integers(0, 2**31),
)
def test_constant_half_extents_give_one_root(dims, alpha, seed):
    """Boxes and rectangles of any proportions: with the weights referred to the longest axis
    every weight is at most 1 and g strictly falls, so K + 1 = Φ has exactly one root at
    every point outside: K is continuous."""
    rng = np.random.default_rng(seed)
    for shape in (
        Box(centre=(0.0, 0.0, 0.0), width=dims[0], height=dims[1], depth=dims[2]),
        Rectangle(centre=(0.0, 0.0), width=dims[0], height=dims[1]),
    ):
        prm = parameters(shape)
        pts = rng.uniform(-1.5, 1.5, (20, shape.dim)) * max(dims)
        K, _ = pseudo_distance_gradient(shape, pts, alpha)
        for p, k in zip(pts, K, strict=True):
            if k > 1e-6:
                roots = _roots(prm, _local_q(prm, p), alpha, 2.0 * k + 1.0)
                assert len(roots) == 1 and abs(roots[0] - k) < 2e-4 * (2 * k + 1), (p, roots)


def test_the_flagship_box_had_three_roots_referred_to_its_short_side():
    """The cause of full_task's chatter (issue 12): its 6 × 6 × 30 cm box, with the weights
    referred to its first (6 cm) axis as before, has three roots beside its long faces where
    the tool passed, and the first jumps from 0.35 to 0.08 over half a millimetre. Referred
    to the longest axis it has one, and K changes by less than 0.001 between the points."""
    box = Box(centre=(0.52, 0.12, 0.36), width=0.06, height=0.06, depth=0.3)
    prm = parameters(box)
    before, after = np.array([0.545, 0.0795, 0.414]), np.array([0.545, 0.0800, 0.414])
    old = prm._replace(ref=0)  # the weights (h_i / h_x)²: 1, 1 and 25
    for p in (before, after):
        q = _local_q(prm, p)
        assert len(_roots(prm, q, 10.0, 3.0)) == 1
    old_roots = [_roots(old, _local_q(old, p), 10.0, 3.0) for p in (before, after)]
    assert max(len(r) for r in old_roots) == 3
    assert abs(old_roots[1][0] - old_roots[0][0]) > 0.2  # the first root jumps
    K = pseudo_distance_gradient(box, np.stack([before, after]), 10.0)[0]
    assert abs(K[1] - K[0]) < 0.001


def test_steep_and_flat_exponents_agree_with_the_oracle():
    """At high α, just off the surface, at a corner and far away (where the exponent is
    steepest or flattest), K stays ≥ 0 and equals the oracle's."""
    rect = Rectangle(centre=(0.0, 0.0), width=1.0, height=0.2)
    pts = np.array([[0.5 + 1e-6, 0.0], [0.5001, 0.0999], [3.0, 0.0], [0.0, 40.0]])
    K, _ = pseudo_distance_gradient(rect, pts, 50.0)
    assert np.all(K >= 0)
    _agree(rect, pts, 50.0)
