"""Superquadric potentials: pseudo-distance properties and analytic gradients against finite
differences over random shapes, poses and points (hypothesis)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ddarm.potentials import (
    Approach,
    Avoidance,
    Box,
    Cone,
    ConicalWell,
    Ellipsoid,
    Field,
    Firas,
    Obstacle,
    Pyramid,
    QuadraticWell,
    Rectangle,
    Trapezoid,
    Triangle,
    Wedge,
)

size = st.floats(0.2, 2.0)
angle = st.floats(-np.pi, np.pi)
centre2 = st.tuples(st.floats(-1, 1), st.floats(-1, 1))
centre3 = st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1))
euler = st.tuples(angle, st.floats(-1.2, 1.2), angle)


@st.composite
def shapes(draw):  # type: ignore[no-untyped-def]
    kind = draw(st.sampled_from(["rect", "trap", "tri", "box", "wedge", "pyr", "cone", "ell"]))
    if kind in ("rect", "trap", "tri"):
        c, o = draw(centre2), draw(angle)
        if kind == "rect":
            return Rectangle(centre=c, orientation=o, width=draw(size), height=draw(size))
        if kind == "trap":
            return Trapezoid(
                centre=c,
                orientation=o,
                width=draw(size),
                height_left=draw(size),
                height_right=draw(size),
            )
        return Triangle(centre=c, orientation=o, width=draw(size), height_left=draw(size))
    c, o = draw(centre3), draw(euler)
    if kind == "box":
        return Box(centre=c, orientation=o, width=draw(size), height=draw(size), depth=draw(size))
    if kind == "wedge":
        return Wedge(
            centre=c,
            orientation=o,
            width=draw(size),
            height_left=draw(size),
            height_right=draw(size),
            depth=draw(size),
        )
    if kind == "pyr":
        return Pyramid(centre=c, orientation=o, width=draw(size), base=draw(size))
    if kind == "cone":
        return Cone(centre=c, orientation=o, radius=draw(size), height=draw(size))
    return Ellipsoid(centre=c, orientation=o, semi_axes=(draw(size), draw(size), draw(size)))


def _fd_gradient(f, pts: np.ndarray, h: float = 1e-6) -> np.ndarray:  # type: ignore[no-untyped-def]
    return np.column_stack(
        [(f(pts + h * e) - f(pts - h * e)) / (2 * h) for e in np.eye(pts.shape[1])]
    )


@settings(max_examples=60, deadline=None)
@given(shape=shapes(), alpha=st.floats(1.0, 10.0), seed=st.integers(0, 2**31))
def test_pseudo_distance_gradient_matches_finite_differences(shape, alpha, seed):
    """∇K (implicit differentiation, analytic partials) equals central differences to 1e-5,
    away from the surface (K > 0.01), for random shapes, poses, α and points."""
    rng = np.random.default_rng(seed)
    pts = np.asarray(shape.centre) + rng.uniform(-4, 4, (40, shape.dim))
    K, g = shape.pseudo_distance_gradient(pts, alpha)
    keep = K > 0.01
    fd = _fd_gradient(lambda p: shape.pseudo_distance(p, alpha), pts[keep])
    np.testing.assert_allclose(g[keep], fd, atol=1e-5 * max(1.0, np.abs(fd).max()))


@settings(max_examples=40, deadline=None)
@given(shape=shapes(), alpha=st.floats(1.0, 10.0))
def test_pseudo_distance_is_zero_inside_and_grows_outward(shape, alpha):
    """K = 0 at the centre, K ≥ 0 everywhere, and K grows along any ray far from the shape."""
    d = shape.dim
    assert shape.pseudo_distance(np.asarray([shape.centre]), alpha)[0] == 0.0
    rng = np.random.default_rng(0)
    u = rng.normal(size=(8, d))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    r = np.array([3.0, 6.0, 12.0])
    K = np.array([shape.pseudo_distance(np.asarray(shape.centre) + ri * u, alpha) for ri in r])
    assert np.all(K >= 0) and np.all(np.diff(K, axis=0) > 0)


@settings(max_examples=30, deadline=None)
@given(shape=shapes())
def test_far_contours_are_spheres(shape):
    """Far away K depends on the distance only: along 50 random directions at radius 200 the
    spread of K is below 2 % of its mean (the first attribute of §7.3)."""
    rng = np.random.default_rng(1)
    u = rng.normal(size=(50, shape.dim))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    K = shape.pseudo_distance(np.asarray(shape.centre) + 200.0 * u, alpha=5.0)
    assert np.ptp(K) < 0.02 * K.mean()


def test_surface_contour_is_the_shape():
    """Points on a rectangle's faces and corners have K = 0; just outside, small K > 0."""
    r = Rectangle(centre=(0.0, 0.0), width=2.0, height=1.0)
    on = np.array([[1.0, 0.0], [-1.0, 0.3], [0.4, 0.5], [1.0, 0.5]])
    assert np.all(r.pseudo_distance(on, 5.0) == 0.0)
    out = r.pseudo_distance(np.array([[1.02, 0.0], [0.0, 0.52], [1.02, 0.52]]), 5.0)
    assert np.all((out > 0) & (out < 0.05))


@settings(max_examples=40, deadline=None)
@given(
    shape=shapes(),
    seed=st.integers(0, 2**31),
    which=st.sampled_from(["avoid", "approach", "firas"]),
)
def test_field_force_is_minus_gradient(shape, seed, which):
    """A field of an obstacle and a well: force = −∇U, checked against central differences."""
    energy = {"avoid": Avoidance(0.5), "approach": Approach(0.5), "firas": Firas(0.2, 1.5)}[which]
    goal = tuple(float(c) + 3.0 for c in shape.centre)
    well = ConicalWell(goal, k=2.0, s=0.5) if seed % 2 else QuadraticWell(goal, k=2.0)
    field = Field((Obstacle(shape, energy, alpha=4.0),), (well,))
    rng = np.random.default_rng(seed)
    pts = np.asarray(shape.centre) + rng.uniform(-4, 4, (30, shape.dim))
    K = shape.pseudo_distance(pts, 4.0)
    pts = pts[(K > 0.05) & (np.abs(K - 1.0) > 0.05) & (np.abs(K - 1.5) > 0.05)]  # off the kinks
    fd = -_fd_gradient(field.potential, pts)
    np.testing.assert_allclose(field.force(pts), fd, atol=1e-5 * max(1.0, np.abs(fd).max()))


def test_energies_match_the_thesis_forms():
    """Eq. 7.31 at K = 1: A e^{−α}; eq. 7.32 is continuous at K = 1 and equals A at the
    surface; eq. 7.9 vanishes at r0."""
    K = np.array([1.0 - 1e-12, 1.0, 1e-9, 1.5])
    U, _ = Avoidance(2.0)(np.array([1.0]), 3.0)
    assert U[0] == np.float64(2.0 * np.exp(-3.0))
    Ua, _ = Approach(2.0)(K, 3.0)
    assert abs(Ua[0] - Ua[1]) < 1e-9 and abs(Ua[2] - 2.0) < 1e-6
    Uf, _ = Firas(1.0, 1.5)(K, 0.0)
    assert Uf[3] == 0.0


def test_rectangle_surface_is_exact():
    """A point 1e-4 outside a rectangle's face has K > 0 (the smooth floor that guards a
    triangle's apex must not inflate constant half-extents), and K grows with the gap."""
    r = Rectangle(centre=(0.0, 0.0), width=2.0, height=0.5)
    K = r.pseudo_distance(np.array([[0.0, 0.2501], [0.0, 0.251], [0.0, 0.2499]]), 0.5)
    assert 0 < K[0] < K[1]
    assert K[2] == 0.0
