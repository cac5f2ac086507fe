"""Superquadric shapes and their pseudo-distance K (thesis §7.4.1, eqs. 7.10-7.30).

In a shape's own frame a point p has the pseudo-distance K defined implicitly by

    K + 1 = Φ(p, K) = [ (1/c) Σ_i w_i (|p_i| / h_i)^{2n} ]^{1/(2n)},   n = 1 / (1 − e^{−α β K}),

(eqs. 7.14, 7.15): h_i(p, K) are the half-extents (constant, or the thesis' linear scaling
functions m·t/(K + 1) + d of eqs. 7.17-7.30), w_i = (h_i / h_ref)² makes the far contours
spheres (eq. 7.13's (b/a)² factor, referred to the longest constant axis:
``Shape.reference_axis``), and c (the number of terms) puts the n-ellipse through the corners
(eq. 7.12). K is 0 on the surface, where n → ∞ and the contour is the shape, and
grows outward, the contours tending to spheres far away. K is the first root, bracketed as
``_solve`` says and found by Chandrupatla's method (``scipy.optimize.elementwise``,
vectorized); this is the test oracle of the compiled evaluator. Its gradient comes by implicit
differentiation, dK/dp = (∂Φ/∂p) / (1 − ∂Φ/∂K), every partial derivative analytic.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

# The compiled kernels bake in the surface's K, the half-extents' floor and the root scan's
# points: they live in ddarm.potentials.compiled, whose changes re-compile numba's cache.
from ddarm.potentials.compiled import (
    EPS_K,
    KIND_CONE,
    KIND_ELLIPSOID,
    KIND_SUPERQUADRIC,
    MIN_H,
    SCAN_FIRST,
    SCAN_POINTS,
    SCAN_RATIO,
    ShapeParameters,
)


def _rotation(d: int, angle_rad: float | tuple[float, float, float]) -> np.ndarray:
    if d == 2:
        a = float(angle_rad)  # type: ignore[arg-type]
        return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    from scipy.spatial.transform import Rotation  # lazy: defers scipy

    angles = np.broadcast_to(np.asarray(angle_rad, dtype=float), (3,))  # 0 → (0, 0, 0)
    return Rotation.from_euler("xyz", angles).as_matrix()


@dataclass(frozen=True)
class Profile:
    """Half-extent of one axis: h = slope · p[along] / (K + 1) + offset (eqs. 7.17-7.30);
    ``slope = 0`` is a constant half-extent."""

    offset: float
    slope: float = 0.0
    along: int = 0


@dataclass(frozen=True, kw_only=True)
class Shape:
    """A superquadric obstacle placed by ``centre`` and ``orientation`` (an angle in 2D,
    x-y-z Euler angles in 3D, radians)."""

    centre: tuple[float, ...]
    orientation: float | tuple[float, float, float] = 0.0
    _R: np.ndarray = field(init=False, repr=False, compare=False)
    #: which of the compiled kernels' formulas it takes (ddarm.potentials.compiled)
    kernel_kind: ClassVar[int] = KIND_SUPERQUADRIC

    def __post_init__(self) -> None:
        object.__setattr__(self, "_R", _rotation(len(self.centre), self.orientation))

    # -- per shape ------------------------------------------------------------------------
    def profiles(self) -> list[Profile]:
        raise NotImplementedError

    def parameters(self) -> ShapeParameters:
        """The compiled kernels' description of this shape."""
        profs = self.profiles()
        offset = np.array([p.offset for p in profs], dtype=float)
        slope = np.array([p.slope for p in profs], dtype=float)
        along = np.array([p.along for p in profs], dtype=np.int64)
        eps = 0.05 * float(offset.max()) if np.any(slope != 0.0) else 0.0
        return ShapeParameters(
            self.kernel_kind,
            np.asarray(self.centre, dtype=float),
            np.ascontiguousarray(self._R, dtype=float),
            offset,
            slope,
            along,
            float(self.fixed_exponent or 0.0),
            float(len(profs)) if self.corner_norm else 1.0,
            eps,
            self.reference_axis,
        )

    def coordinates(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The superquadric's coordinates q (N, m) of local points p (N, d), and dq/dp
        (N, m, d). Most shapes use p itself; the cone uses (radius, z)."""
        n, d = p.shape
        return p, np.broadcast_to(np.eye(d), (n, d, d))

    fixed_exponent: float | None = None  # None: n = n(K) of eq. 7.15
    corner_norm: bool = True  # divide by the number of terms (corners on the n-ellipse)

    @property
    def dim(self) -> int:
        return len(self.centre)

    @property
    def reference_axis(self) -> int:
        """The axis whose half-extent the weights w_i = (h_i / h_ref)² refer to: the longest
        constant one, as the thesis puts x "along its longest dimension" (§7.5.1)
        for eq. 7.13's (b/a)². Every weight is then at most 1, and with constant half-extents
        g(K) = Φ − 1 − K strictly decreases, so K is single-valued and continuous. Referred
        to a shorter axis (a 3 × 3 × 15 cm box referred to its 3 cm side: a weight of 25),
        K + 1 = Φ has three roots beside the long faces; the first root then jumps between
        branches as a point moves, and so does the avoidance force.

        Only constant half-extents qualify: a reference that scales with K and the point
        would bend the far contours away from spheres. So a trapezoid, a pyramid and a cone
        keep their one constant axis; with their sloped weights above 1 g can still turn,
        which the first-root scan handles."""
        offsets = [pr.offset if not pr.slope else -np.inf for pr in self.profiles()]
        return int(np.argmax(offsets))

    # -- the pseudo-distance ----------------------------------------------------------------
    def to_local(self, points: np.ndarray) -> np.ndarray:
        pts = np.atleast_2d(np.asarray(points, dtype=float))
        if pts.shape[1] != self.dim:
            raise ValueError(f"expected points of shape (N, {self.dim}), got {pts.shape}")
        return (pts - np.asarray(self.centre)) @ self._R

    def _exponent(self, K: np.ndarray, alpha: float, beta: float) -> tuple[np.ndarray, np.ndarray]:
        if self.fixed_exponent is not None:
            return np.full_like(K, self.fixed_exponent), np.zeros_like(K)
        e = np.exp(-alpha * beta * np.maximum(K, EPS_K))
        n = 1.0 / (1.0 - e)
        dn = -alpha * beta * e / (1.0 - e) ** 2
        return n, dn

    def _phi(self, q, dq, K, alpha, beta, value_only=False):  # type: ignore[no-untyped-def]
        """Φ, ∂Φ/∂K (N,) and ∂Φ/∂p (N, d) at given K; with ``value_only`` (the root
        finder's calls) the derivatives are skipped and returned as None."""
        profs = self.profiles()
        m = len(profs)
        K1 = K + 1.0
        h = np.empty((len(K), m))
        dh_dK = np.zeros((len(K), m))
        dh_dq = np.zeros((len(K), m, m))  # h_i depends on q[along]
        for i, pr in enumerate(profs):
            t = q[:, pr.along]
            h[:, i] = pr.offset + pr.slope * t / K1
            if pr.slope:
                dh_dK[:, i] = -pr.slope * t / K1**2
                dh_dq[:, i, pr.along] = pr.slope / K1
        # a smooth positive floor for half-extents that a slope drives through zero (a
        # triangle's apex): h ← (h + √(h² + ε²)) / 2, ε 5 % of the shape's size; it adds
        # about ε²/4h where h ≫ ε. Constant half-extents (rectangles, boxes) are left exact
        sloped = np.array([bool(pr.slope) for pr in profs])
        if sloped.any():
            eps = 0.05 * max(pr.offset for pr in profs)
            hs = h[:, sloped]
            root = np.sqrt(hs**2 + eps**2)
            factor = 0.5 * (1.0 + hs / root)
            h[:, sloped] = 0.5 * (hs + root)
            dh_dK[:, sloped] *= factor
            dh_dq[:, sloped] *= factor[:, :, None]
        n, dn_dK = self._exponent(K, alpha, beta)
        absq = np.abs(q)
        c = float(m) if self.corner_norm else 1.0
        ref = self.reference_axis
        logw = 2.0 * (np.log(h) - np.log(h[:, ref : ref + 1]))
        with np.errstate(divide="ignore"):
            logr = np.log(absq) - np.log(h)  # −inf where q_i = 0
        logT = logw + 2.0 * n[:, None] * logr - np.log(c)
        # log-sum-exp by hand (scipy's costs more than the rest of Φ for a few terms);
        # a term with q_i = 0 is −inf and weighs nothing
        top = np.max(logT, axis=1, keepdims=True)
        ex = np.exp(logT - top)
        tot = np.sum(ex, axis=1)
        logS = top[:, 0] + np.log(tot)
        wts = ex / tot[:, None]  # T_i / S
        logphi = logS / (2.0 * n)
        phi = np.exp(logphi)
        if value_only:
            return phi, None, None
        # ∂ln T_i/∂n = 2 ln r_i; where q_i = 0 the weight is 0
        logr_f = np.where(np.isfinite(logr), logr, 0.0)
        dlnS_dn = np.sum(wts * 2.0 * logr_f, axis=1)
        # ∂ln T_i/∂h_j = 2δ_ij/h_i − 2δ_1j/h_1 − 2n δ_ij/h_i
        dlnT_dh = np.zeros((len(K), m, m))
        idx = np.arange(m)
        dlnT_dh[:, idx, idx] = (2.0 - 2.0 * n[:, None]) / h
        dlnT_dh[:, :, ref] -= 2.0 / h[:, ref : ref + 1]
        dlnS_dh = np.einsum("ni,nij->nj", wts, dlnT_dh)  # (N, m)
        # ∂ln T_i/∂q_i = 2n / q_i, taken as 0 where the weight is 0: that covers q_i = 0 and a
        # subnormal q_i, whose 2n / q_i overflows while its weight r_i^2n underflows to 0
        live = (absq > 0) & (wts > 0)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            dlnT_dq_diag = np.where(live, 2.0 * n[:, None] / np.where(live, q, 1.0), 0.0)
        dlnS_dq_direct = wts * dlnT_dq_diag
        dlnS_dq = dlnS_dq_direct + np.einsum("nj,njk->nk", dlnS_dh, dh_dq)
        dlnphi_dn = -logS / (2.0 * n**2) + dlnS_dn / (2.0 * n)
        dlnphi_dK = dlnphi_dn * dn_dK + np.sum(dlnS_dh * dh_dK, axis=1) / (2.0 * n)
        dlnphi_dp = np.einsum("nk,nkd->nd", dlnS_dq, dq) / (2.0 * n[:, None])
        return phi, phi * dlnphi_dK, phi[:, None] * dlnphi_dp

    def _inside(self, q: np.ndarray, h0: np.ndarray) -> np.ndarray:
        """On or inside the shape: the n → ∞ contour, max_i |q_i| / h_i(K = 0) ≤ 1 (to
        rounding: a point on a face is on the surface)."""
        return np.max(np.abs(q) / h0, axis=1) <= 1.0 + 1e-9

    def _solve(self, p: np.ndarray, alpha: float, beta: float) -> tuple[np.ndarray, np.ndarray]:
        """K (N,) and dK/dp in the local frame (N, d)."""
        q, dq = self.coordinates(p)
        h0 = np.column_stack(
            [np.maximum(pr.offset + pr.slope * q[:, pr.along], MIN_H) for pr in self.profiles()]
        )
        inside = self._inside(q, h0)
        # points on the surface to rounding (Φ(K → 0) − 1 ≤ 0) count as on it, K = 0
        rest = np.flatnonzero(~inside)
        if len(rest):
            phi0 = self._phi(q[rest], dq[rest], np.full(len(rest), EPS_K), alpha, beta, True)[0]
            inside[rest[phi0 - 1.0 <= 1e-12]] = True
        K = np.zeros(len(p))
        grad = np.zeros_like(p)
        out = ~inside
        if not out.any():
            return K, grad
        qo, dqo = q[out], dq[out]
        m = qo.shape[1]
        eye = np.eye(m)

        def g(k: np.ndarray, *cols: np.ndarray) -> np.ndarray:
            qq = np.column_stack([np.broadcast_to(c, k.shape).ravel() for c in cols])
            dd = np.broadcast_to(eye, (len(qq), m, m))
            kk = np.maximum(k.ravel(), EPS_K)
            return (self._phi(qq, dd, kk, alpha, beta, True)[0] - 1.0 - k.ravel()).reshape(k.shape)

        # K is the first root of g(K) = Φ − 1 − K (g(0) = Φ_∞ − 1 > 0 outside): the bracket's
        # top hi = max_i |q_i|/h_i + 1 is doubled until g(hi) < 0; below lo_0 there is no root
        # (constant half-extents: Φ ≥ L = max_j min(1, √(w_j/c)) r_j); where g can turn (a
        # first half-extent smaller than the rest, or half-extents that scale with K) a
        # geometric scan up from lo_0 brackets the first sign change. The compiled evaluator
        # (ddarm.potentials.compiled) brackets the same way, so both find the same root.
        cols = tuple(qo.T)
        h_out = h0[out]
        hi = np.max(np.abs(qo) / h_out, axis=1) + 1.0
        for _ in range(200):
            grow = g(hi, *cols) >= 0.0
            if not grow.any():
                break
            hi = np.where(grow, 2.0 * hi, hi)
        profs = self.profiles()
        sloped = any(pr.slope for pr in profs)
        c = float(m) if self.corner_norm else 1.0
        lo = np.zeros(len(qo))
        if not sloped and not isinstance(self, Ellipsoid):
            ref = self.reference_axis
            f = np.minimum(1.0, h_out / h_out[:, ref : ref + 1] / np.sqrt(c))
            floor = np.max(f * np.abs(qo) / h_out, axis=1)
            lo = np.maximum(0.0, (1.0 - 1e-12) * floor - 1.0)
        monotone = isinstance(self, Ellipsoid) or (
            not sloped and float(np.sum((h_out[0] / h_out[0, self.reference_axis]) ** 2)) <= c
        )
        if not monotone:
            # the compiled evaluator's scan (its constants live there: numba's cache of its
            # kernels is keyed on that module's source)
            lo_0, span = lo.copy(), hi - lo
            step = span * SCAN_FIRST
            open_ = np.ones(len(qo), dtype=bool)  # no sign change found yet
            for _ in range(SCAN_POINTS):
                x_j = np.where(step < span, lo_0 + step, hi)
                neg = open_ & (g(x_j, *cols) < 0.0)
                hi = np.where(neg, x_j, hi)
                lo = np.where(open_ & ~neg, x_j, lo)
                open_ &= ~neg
                step = step * SCAN_RATIO
        xl, xr = lo, hi
        # imported here: scipy.optimize costs every process that imports ddarm 0.4 s
        from scipy.optimize.elementwise import find_root  # lazy: defers scipy

        res = find_root(g, (xl, xr), args=cols, tolerances={"xatol": 1e-13, "xrtol": 1e-13})
        Ko = np.maximum(np.asarray(res.x, dtype=float), 0.0)
        _, dphi_dK, dphi_dp = self._phi(qo, dqo, np.maximum(Ko, EPS_K), alpha, beta)
        K[out] = Ko
        grad[out] = dphi_dp / (1.0 - dphi_dK)[:, None]
        return K, grad

    def euclidean_distance_gradient(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """True distance r (N,) to a rectangle or box and ∇r (N, d): the flat-sided metric of
        FIRAS (eq. 7.9). Only shapes with constant half-extents have it."""
        profs = self.profiles()
        if any(pr.slope for pr in profs) or self.fixed_exponent is not None:
            raise NotImplementedError(f"{type(self).__name__} has no Euclidean distance here")
        p = self.to_local(points)
        h = np.array([pr.offset for pr in profs])
        excess = np.maximum(np.abs(p) - h, 0.0)
        r = np.linalg.norm(excess, axis=1)
        safe = np.where(r > 0, r, 1.0)
        g_local = np.sign(p) * excess / safe[:, None]
        return r, g_local @ self._R.T

    def pseudo_distance(self, points: np.ndarray, alpha: float, beta: float = 1.0) -> np.ndarray:
        """K at (N, d) world points: 0 on and inside the shape, growing outward."""
        return self._solve(self.to_local(points), alpha, beta)[0]

    def pseudo_distance_gradient(
        self, points: np.ndarray, alpha: float, beta: float = 1.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """K (N,) and ∇K (N, d) in the world frame."""
        K, g = self._solve(self.to_local(points), alpha, beta)
        return K, g @ self._R.T


# -- 2D shapes (§7.4.1) -------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Rectangle(Shape):
    """A w × h rectangle (eqs. 7.12-7.15)."""

    width: float
    height: float

    def profiles(self) -> list[Profile]:
        return [Profile(self.width / 2), Profile(self.height / 2)]


@dataclass(frozen=True, kw_only=True)
class Trapezoid(Shape):
    """Width w along x; height h0 at x = −w/2 and h1 at x = +w/2: the half-height
    b(x) = m x/(K + 1) + d with m = (h1 − h0)/(2w), d = (h0 + h1)/4 (eqs. 7.17-7.20)."""

    width: float
    height_left: float
    height_right: float

    def profiles(self) -> list[Profile]:
        m = (self.height_right - self.height_left) / (2 * self.width)
        d = (self.height_left + self.height_right) / 4
        return [Profile(self.width / 2), Profile(d, m, 0)]


@dataclass(frozen=True, kw_only=True)
class Triangle(Trapezoid):
    """An isosceles triangle: a trapezoid whose right height is zero (apex at x = +w/2)."""

    height_right: float = 0.0


# -- 3D shapes (the thesis' future work, eqs. 7.21-7.30) ------------------------------------------
@dataclass(frozen=True, kw_only=True)
class Box(Shape):
    """A w × h × d box."""

    width: float
    height: float
    depth: float

    def profiles(self) -> list[Profile]:
        return [Profile(self.width / 2), Profile(self.height / 2), Profile(self.depth / 2)]


@dataclass(frozen=True, kw_only=True)
class Wedge(Shape):
    """Eqs. 7.21-7.23: constant x and z half-extents, y half-extent linear in x."""

    width: float
    height_left: float
    height_right: float
    depth: float

    def profiles(self) -> list[Profile]:
        m = (self.height_right - self.height_left) / (2 * self.width)
        d = (self.height_left + self.height_right) / 4
        return [Profile(self.width / 2), Profile(d, m, 0), Profile(self.depth / 2)]


@dataclass(frozen=True, kw_only=True)
class Pyramid(Shape):
    """Eqs. 7.24-7.26: a square-based pyramid along x, base ``base`` at x = −w/2, apex
    (size ``top``) at x = +w/2; y and z half-extents linear in x."""

    width: float
    base: float
    top: float = 0.0

    def profiles(self) -> list[Profile]:
        m = (self.top - self.base) / (2 * self.width)
        d = (self.base + self.top) / 4
        return [Profile(self.width / 2), Profile(d, m, 0), Profile(d, m, 0)]


@dataclass(frozen=True, kw_only=True)
class Cone(Shape):
    """Eqs. 7.27-7.30: round cross-section (n = 1 in x-y) of radius linear in z, base radius
    ``radius`` at z = −height/2, apex radius ``top_radius`` at z = +height/2. The pseudo-distance
    is taken in (r, z), r = √(x² + y²)."""

    kernel_kind: ClassVar[int] = KIND_CONE
    radius: float
    height: float
    top_radius: float = 0.0

    def profiles(self) -> list[Profile]:
        m = (self.top_radius - self.radius) / (2 * self.height)
        d = (self.radius + self.top_radius) / 2
        # q = (z, r): z first (its half-extent is the constant one), r's radius linear in z
        return [Profile(self.height / 2), Profile(d, m, 0)]

    def coordinates(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r = np.hypot(p[:, 0], p[:, 1])
        q = np.column_stack([p[:, 2], r])
        dq = np.zeros((len(p), 2, 3))
        dq[:, 0, 2] = 1.0
        with np.errstate(invalid="ignore", divide="ignore"):
            dq[:, 1, 0] = np.where(r > 0, p[:, 0] / np.where(r > 0, r, 1.0), 0.0)
            dq[:, 1, 1] = np.where(r > 0, p[:, 1] / np.where(r > 0, r, 1.0), 0.0)
        return q, dq


@dataclass(frozen=True, kw_only=True)
class Ellipsoid(Shape):
    """Semi-axes (a, b, c); n = 1 throughout, and the semi-axes blend into the largest one
    away from the surface, h_i = h_max + (h_i − h_max)/(K + 1), so far contours are spheres."""

    kernel_kind: ClassVar[int] = KIND_ELLIPSOID
    semi_axes: tuple[float, float, float]
    fixed_exponent: float | None = 1.0
    corner_norm: bool = False

    def profiles(self) -> list[Profile]:
        return [Profile(a) for a in self.semi_axes]

    def _inside(self, q: np.ndarray, h0: np.ndarray) -> np.ndarray:
        return np.sum((q / h0) ** 2, axis=1) <= 1.0 + 1e-9

    def _phi(self, q, dq, K, alpha, beta, value_only=False):  # type: ignore[no-untyped-def]
        hmax = max(self.semi_axes)
        K1 = K + 1.0
        h = np.array(self.semi_axes)[None, :]
        hk = hmax + (h - hmax) / K1[:, None]  # (N, 3)
        dhk = -(h - hmax) / K1[:, None] ** 2
        u = q / hk
        phi = np.sqrt(np.sum(u**2, axis=1))
        safe = np.where(phi > 0, phi, 1.0)
        dphi_dK = np.sum(-(u**2) * dhk / hk, axis=1) / safe
        dphi_dp = np.einsum("nk,nkd->nd", u / hk, dq) / safe[:, None]
        return phi, dphi_dK, dphi_dp
