"""The compiled pseudo-distance (ddarm.potentials.compiled) against the scipy path it replaces,
which stays the oracle: 1e-10 relative in K and 1e-8 in ∇K over hypothesis-generated shapes,
poses and points, the surface and subnormal coordinates included.

Shapes whose half-extents scale with K can have several roots of K + 1 = Φ at a point. There
the compiled K is the first root; the oracle's bracketing may settle on a later one, and the
test then checks that both are roots and the compiled one is the first (see the note in
ddarm.potentials.compiled)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from test_potentials import shapes

from ddarm.potentials import Box, Rectangle
from ddarm.potentials.compiled import parameters, pseudo_distance_gradient


def _g(prm, q: np.ndarray, K: np.ndarray, alpha: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    """g(K) = Φ(q, K) − 1 − K at local coordinates q, for each K."""
    from ddarm.potentials.compiled import _phi

    scratch = np.empty(len(q))
    return np.array([_phi(q, prm, max(k, 1e-9), alpha, 1.0, scratch)[0] - 1.0 - k for k in K])


def _local_q(prm, p: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    x = (p - prm.centre) @ prm.R
    return np.array([x[2], np.hypot(x[0], x[1])]) if prm.kind == 1 else x


def _agree(shape, pts: np.ndarray, alpha: float, rare: bool = True) -> None:  # type: ignore[no-untyped-def]
    """K and ∇K equal the oracle's; where they differ, g has several roots there, both Ks are
    roots, and the compiled K is the first (the scipy path may bracket a later one)."""
    K0, g0 = shape.pseudo_distance_gradient(pts, alpha)
    K1, g1 = pseudo_distance_gradient(shape, pts, alpha)
    same = np.abs(K1 - K0) <= 1e-10 * np.maximum(1.0, np.abs(K0))
    prm = parameters(shape)
    for i in np.flatnonzero(~same):
        q = _local_q(prm, pts[i])
        grid = np.linspace(0.0, max(K0[i], K1[i]) * 1.2, 4001)
        g = _g(prm, q, grid, alpha)
        changes = np.flatnonzero(np.sign(g[1:]) != np.sign(g[:-1]))
        assert len(changes) >= 2, (shape, pts[i], K0[i], K1[i])  # a genuine multi-root point
        assert abs(K1[i] - grid[changes[0]]) <= grid[1], "the compiled K is the first root"
        assert np.abs(_g(prm, q, np.array([K0[i], K1[i]]), alpha)).max() < 1e-9  # both roots
    scale = np.maximum(1.0, np.linalg.norm(g0, axis=1))[:, None]
    np.testing.assert_allclose(g1[same] / scale[same], g0[same] / scale[same], rtol=0, atol=1e-8)
    assert not rare or same.mean() >= 0.9  # multi-root points are rare where sampled


@settings(max_examples=300, deadline=None)
@given(shape=shapes(), alpha=st.floats(1.0, 20.0), seed=st.integers(0, 2**31))
def test_compiled_k_and_gradient_equal_the_scipy_oracle(shape, alpha, seed):
    """Random shapes, poses, α and points, near and far (inside too)."""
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
    cold = pseudo_distance_gradient_kernel(pts, *prm, 7.0, 1.0, np.full(2, -1.0), K_cold, g_cold)
    K_warm, g_warm = np.empty(2), np.empty((2, 3))
    warm = pseudo_distance_gradient_kernel(pts + 1e-4, *prm, 7.0, 1.0, K_cold, K_warm, g_warm)
    K_ref, g_ref = pseudo_distance_gradient(box, pts + 1e-4, 7.0)
    np.testing.assert_allclose(K_warm, K_ref, rtol=1e-12)
    np.testing.assert_allclose(g_warm, g_ref, rtol=1e-10)
    assert warm < cold


def test_the_first_of_several_roots_is_k():
    """Cases hypothesis found with several roots: a trapezoid whose g has three (0.057, 0.40,
    0.44) at a point, K the first, the oracle's; and a thin box."""
    from ddarm.potentials import Trapezoid

    trap = Trapezoid(
        centre=(0.0, 0.0), orientation=1.875, width=0.53125, height_left=1.0, height_right=1.625
    )
    pts = np.random.default_rng(24170).uniform(-1.5, 1.5, (30, 2))[:1]
    K, _ = pseudo_distance_gradient(trap, pts, 1.875)
    assert abs(K[0] - 0.0571905) < 1e-6
    _agree(trap, pts, 1.875)
    # a thin box, constant half-extents: its far-field weights (h_i/h_1)² = 100 give g several
    # roots near it; at this point the scipy path settles on 1.411, the first root is 0.110
    plate = Box(centre=(0.0, 0.0, 0.0), orientation=(0.0, 1.0, 2.375), width=0.203125,
                height=2.0, depth=2.0)  # fmt: skip
    pts = np.array([[0.4126, 0.2205, 0.0568], [-0.203, 0.7397, 0.289], [3.0, 2.0, 1.0]])
    K, _ = pseudo_distance_gradient(plate, pts, 2.0)
    assert abs(K[0] - 0.1103) < 1e-3 and plate.pseudo_distance(pts[:1], 2.0)[0] > 1.4
    _agree(plate, pts, 2.0, rare=False)


def test_steep_and_flat_exponents_agree_with_the_oracle():
    """At high α, just off the surface, at a corner and far away (where the exponent is
    steepest or flattest), K stays ≥ 0 and equals the oracle's."""
    rect = Rectangle(centre=(0.0, 0.0), width=1.0, height=0.2)
    pts = np.array([[0.5 + 1e-6, 0.0], [0.5001, 0.0999], [3.0, 0.0], [0.0, 40.0]])
    K, _ = pseudo_distance_gradient(rect, pts, 50.0)
    assert np.all(K >= 0)
    _agree(rect, pts, 50.0)
