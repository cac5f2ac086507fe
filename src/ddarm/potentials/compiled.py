"""The pseudo-distance K and its gradient for every shape, compiled with numba.

The same mathematics as :mod:`ddarm.potentials.shapes` (eqs. 7.10-7.30), whose scipy path
stays the test oracle, one point at a time in compiled loops: K + 1 = Φ(p, K) is solved by
Newton's method on g(K) = Φ(K) − 1 − K with the analytic g'(K) = ∂Φ/∂K − 1, safeguarded by a
bracket [lo, hi] with g(lo) > 0 > g(hi): a step that would leave the bracket is replaced by
bisection, so the iteration never leaves it. The bracket starts at [0, max_i |q_i|/h_i + 1]
and its top is doubled until g < 0 there. A warm start (the previous tick's K) starts Newton
there when it lies inside the bracket. ∇K = (∂Φ/∂p) / (1 − ∂Φ/∂K) by implicit
differentiation, as the oracle.

g can change sign more than once in [0, hi], so that K + 1 = Φ has several roots there:
hypothesis found a trapezoid with roots 0.057, 0.40 and 0.44, and a thin box (0.2 × 2 × 2)
with roots 0.072 and 5.4. K is the first: a geometric scan up from the surface brackets the
first sign change before Newton. A warm start (the previous tick's K) that brackets a root
within ±10 % skips the scan and follows that root's branch; grids are not warm-started.

A shape is described to the kernels by :func:`parameters`: its half-extent profiles
(offset, slope, the coordinate they scale with), whether it is a cone (coordinates (z, r)) or
an ellipsoid (its own Φ), its fixed exponent if any, the corner normalisation and the apex
floor of sloped profiles.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from ddarm.potentials.shapes import _EPS_K, _MIN_H, Cone, Ellipsoid, Shape

#: Newton stops when a step is below this, absolute plus relative to K (the oracle's
#: Chandrupatla tolerances).
_TOL = 1e-13
_MAX_ITER = 100
#: The scan for the first root of a shape with scaled half-extents: from hi·1e-4 up to hi in
#: geometric steps.
_SCAN_POINTS = 12
_SCAN_FIRST = 1e-3
_SCAN_RATIO = (1.0 / _SCAN_FIRST) ** (1.0 / (_SCAN_POINTS - 1))
#: A warm start K_w skips the scan when [K_w (1 − span), K_w (1 + span)] brackets a root: the
#: loop's tool moves little in a tick, so it follows the root of the tick before.
_WARM_SPAN = 0.1

KIND_SUPERQUADRIC, KIND_CONE, KIND_ELLIPSOID = 0, 1, 2


class ShapeParameters(NamedTuple):
    """A shape as the kernels take it (see :func:`parameters`)."""

    kind: int
    centre: np.ndarray  # (d,)
    R: np.ndarray  # (d, d) local → world rotation (p_local = (p − centre) R)
    offset: np.ndarray  # (m,) half-extent offsets
    slope: np.ndarray  # (m,) their slopes (0: constant)
    along: np.ndarray  # (m,) int: the coordinate each slope scales with
    fixed_n: float  # the fixed exponent, or 0 for n(K) of eq. 7.15
    corner: float  # c: the number of terms, or 1
    eps_floor: float  # the apex floor ε of sloped half-extents (0: none sloped)


def parameters(shape: Shape) -> ShapeParameters:
    """The compiled kernels' description of ``shape``."""
    profs = shape.profiles()
    offset = np.array([p.offset for p in profs], dtype=float)
    slope = np.array([p.slope for p in profs], dtype=float)
    along = np.array([p.along for p in profs], dtype=np.int64)
    kind = KIND_SUPERQUADRIC
    if isinstance(shape, Cone):
        kind = KIND_CONE
    elif isinstance(shape, Ellipsoid):
        kind = KIND_ELLIPSOID
    eps = 0.05 * float(offset.max()) if np.any(slope != 0.0) else 0.0
    return ShapeParameters(
        kind,
        np.asarray(shape.centre, dtype=float),
        np.ascontiguousarray(shape._R, dtype=float),
        offset,
        slope,
        along,
        float(shape.fixed_exponent or 0.0),
        float(len(profs)) if shape.corner_norm else 1.0,
        eps,
    )


@numba.njit(cache=True)
def _phi(
    q: np.ndarray, s: ShapeParameters, K: float, alpha: float, beta: float, dphi_dq: np.ndarray
) -> tuple[float, float]:
    """Φ and ∂Φ/∂K at K (> 0), and ∂Φ/∂q into ``dphi_dq`` (m,)."""
    offset, slope, along, eps_floor = s.offset, s.slope, s.along, s.eps_floor
    m = q.shape[0]
    K1 = K + 1.0
    if s.kind == KIND_ELLIPSOID:
        hmax = offset.max()
        u2 = 0.0
        dK = 0.0
        for i in range(m):
            hk = hmax + (offset[i] - hmax) / K1
            dhk = -(offset[i] - hmax) / (K1 * K1)
            u = q[i] / hk
            u2 += u * u
            dK += -(u * u) * dhk / hk
            dphi_dq[i] = u / hk
        phi = np.sqrt(u2)
        safe = phi if phi > 0.0 else 1.0
        for i in range(m):
            dphi_dq[i] /= safe
        return phi, dK / safe
    h = np.empty(m)
    dh_dK = np.zeros(m)
    dh_dq = np.zeros(m)  # ∂h_i/∂q[along_i]
    for i in range(m):
        t = q[along[i]]
        h[i] = offset[i] + slope[i] * t / K1
        if slope[i] != 0.0:
            dh_dK[i] = -slope[i] * t / (K1 * K1)
            dh_dq[i] = slope[i] / K1
            if eps_floor > 0.0:  # the smooth apex floor, h ← (h + √(h² + ε²)) / 2
                root = np.sqrt(h[i] * h[i] + eps_floor * eps_floor)
                factor = 0.5 * (1.0 + h[i] / root)
                h[i] = 0.5 * (h[i] + root)
                dh_dK[i] *= factor
                dh_dq[i] *= factor
    if s.fixed_n > 0.0:
        n = s.fixed_n
        dn = 0.0
    else:
        e = np.exp(-alpha * beta * max(K, _EPS_K))
        n = 1.0 / (1.0 - e)
        dn = -alpha * beta * e / ((1.0 - e) * (1.0 - e))
    log_c = np.log(s.corner)
    logr = np.empty(m)
    logT = np.empty(m)
    top = -np.inf
    for i in range(m):
        a = abs(q[i])
        logr[i] = np.log(a) - np.log(h[i]) if a > 0.0 else -np.inf
        logT[i] = 2.0 * (np.log(h[i]) - np.log(h[0])) + 2.0 * n * logr[i] - log_c
        top = max(top, logT[i])
    tot = 0.0
    w = np.empty(m)
    for i in range(m):
        w[i] = np.exp(logT[i] - top)
        tot += w[i]
    logS = top + np.log(tot)
    for i in range(m):
        w[i] /= tot  # T_i / S
    phi = np.exp(logS / (2.0 * n))
    dlnS_dn = 0.0
    for i in range(m):
        if np.isfinite(logr[i]):
            dlnS_dn += w[i] * 2.0 * logr[i]
    # ∂ln S/∂h_j = w_j (2 − 2n)/h_j, and − 2/h_0 (Σ w = 1) on j = 0
    dlnS_dh = np.empty(m)
    for j in range(m):
        dlnS_dh[j] = w[j] * (2.0 - 2.0 * n) / h[j]
    dlnS_dh[0] -= 2.0 / h[0]
    dlnphi_dn = -logS / (2.0 * n * n) + dlnS_dn / (2.0 * n)
    dlnS_dK = 0.0
    for j in range(m):
        dlnS_dK += dlnS_dh[j] * dh_dK[j]
    dlnphi_dK = dlnphi_dn * dn + dlnS_dK / (2.0 * n)
    for k in range(m):
        # ∂ln T_k/∂q_k = 2n/q_k, 0 where the weight is 0 (q_k = 0, or subnormal q_k)
        d = w[k] * 2.0 * n / q[k] if (q[k] != 0.0 and w[k] > 0.0) else 0.0
        dphi_dq[k] = d
    for j in range(m):
        dphi_dq[along[j]] += dlnS_dh[j] * dh_dq[j]
    for k in range(m):
        dphi_dq[k] *= phi / (2.0 * n)
    return phi, phi * dlnphi_dK


@numba.njit(cache=True)
def _solve(
    q: np.ndarray, s: ShapeParameters, alpha: float, beta: float, K_warm: float, dK_dq: np.ndarray
) -> tuple[float, int]:
    """K at local coordinates q (m,) and dK/dq into ``dK_dq``; also the iterations used."""
    offset, slope, along = s.offset, s.slope, s.along
    m = q.shape[0]
    scratch = np.empty(m)
    # inside, or on the surface to rounding: K = 0, ∇K = 0
    ratio = 0.0
    total = 0.0
    for i in range(m):
        h0 = max(offset[i] + slope[i] * q[along[i]], _MIN_H)
        r = abs(q[i]) / h0
        ratio = max(ratio, r)
        total += r * r
    for i in range(m):
        dK_dq[i] = 0.0
    inside = total <= 1.0 + 1e-9 if s.kind == KIND_ELLIPSOID else ratio <= 1.0 + 1e-9
    if inside:
        return 0.0, 0
    g0 = _phi(q, s, _EPS_K, alpha, beta, scratch)[0] - 1.0
    if g0 <= 1e-12:
        return 0.0, 0
    hi = ratio + 1.0
    for _ in range(200):  # grow the bracket's top until g < 0 there
        if _phi(q, s, max(hi, _EPS_K), alpha, beta, scratch)[0] - 1.0 - hi < 0.0:
            break
        hi *= 2.0
    # g can have several roots in [0, hi] (scaled half-extents; a thin plate's weights); K is
    # the first, the first contour through q as K grows from the surface: a geometric scan up
    # from the surface brackets it before Newton
    lo = 0.0
    a, b = (1.0 - _WARM_SPAN) * K_warm, (1.0 + _WARM_SPAN) * K_warm
    if (  # a warm start brackets its own root nearby: follow that branch, no scan
        K_warm > 0.0
        and b < hi
        and _phi(q, s, max(a, _EPS_K), alpha, beta, scratch)[0] - 1.0 - a > 0.0
        and _phi(q, s, b, alpha, beta, scratch)[0] - 1.0 - b < 0.0
    ):
        lo, hi = a, b
    else:
        x_j = hi * _SCAN_FIRST
        for _ in range(_SCAN_POINTS):
            if _phi(q, s, max(x_j, _EPS_K), alpha, beta, scratch)[0] - 1.0 - x_j < 0.0:
                hi = x_j
                break
            lo = x_j
            x_j *= _SCAN_RATIO
    x = K_warm if lo < K_warm < hi else 0.5 * (lo + hi)
    iterations = 0
    for _ in range(_MAX_ITER):
        iterations += 1
        phi, dphi_dK = _phi(q, s, max(x, _EPS_K), alpha, beta, scratch)
        gx = phi - 1.0 - x
        if gx == 0.0:
            break
        if gx > 0.0:
            lo = x
        else:
            hi = x
        dg = dphi_dK - 1.0
        xn = x - gx / dg if dg != 0.0 else np.nan
        if not (lo < xn < hi):  # a step out of the bracket: bisect instead
            xn = 0.5 * (lo + hi)
        done = abs(xn - x) <= _TOL + _TOL * abs(x)
        x = xn
        if done or hi - lo <= _TOL + _TOL * abs(x):
            break
    K = max(x, 0.0)
    _, dphi_dK = _phi(q, s, max(K, _EPS_K), alpha, beta, scratch)
    for i in range(m):
        dK_dq[i] = scratch[i] / (1.0 - dphi_dK)
    return K, iterations


@numba.njit(cache=True)
def pseudo_distance_gradient_kernel(
    points: np.ndarray,
    kind: int,
    centre: np.ndarray,
    R: np.ndarray,
    offset: np.ndarray,
    slope: np.ndarray,
    along: np.ndarray,
    fixed_n: float,
    corner: float,
    eps_floor: float,
    alpha: float,
    beta: float,
    K_warm: np.ndarray,
    K_out: np.ndarray,
    grad_out: np.ndarray,
) -> int:
    """K (N,) and ∇K (N, d) in the world frame at world points (N, d), warm-started from
    ``K_warm`` (N,) (negative: none); returns the Newton iterations used in all.

    The shape comes as the fields of :class:`ShapeParameters` in order (call it with
    ``points, *params, ...``): flat arguments dispatch faster than a named tuple, which the
    kernel builds once for the inner functions."""
    s = ShapeParameters(kind, centre, R, offset, slope, along, fixed_n, corner, eps_floor)
    d = points.shape[1]
    m = offset.shape[0]
    p = np.empty(d)
    q = np.empty(m)
    dK_dq = np.empty(m)
    g_local = np.empty(d)
    total = 0
    for n in range(points.shape[0]):
        for j in range(d):  # p_local = (p − centre) R
            acc = 0.0
            for i in range(d):
                acc += (points[n, i] - centre[i]) * R[i, j]
            p[j] = acc
        if s.kind == KIND_CONE:  # q = (z, r)
            r = np.hypot(p[0], p[1])
            q[0], q[1] = p[2], r
        else:
            for j in range(m):
                q[j] = p[j]
        K, it = _solve(q, s, alpha, beta, K_warm[n], dK_dq)
        total += it
        K_out[n] = K
        if s.kind == KIND_CONE:
            r = q[1]
            g_local[0] = dK_dq[1] * p[0] / r if r > 0.0 else 0.0
            g_local[1] = dK_dq[1] * p[1] / r if r > 0.0 else 0.0
            g_local[2] = dK_dq[0]
        else:
            for j in range(d):
                g_local[j] = dK_dq[j]
        for i in range(d):  # ∇K_world = R ∇K_local
            acc = 0.0
            for j in range(d):
                acc += R[i, j] * g_local[j]
            grad_out[n, i] = acc
    return total


def pseudo_distance_gradient(
    shape: Shape | ShapeParameters,
    points: np.ndarray,
    alpha: float,
    beta: float = 1.0,
    K_warm: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """K (N,) and ∇K (N, d) at world points (N, d): the compiled path of
    :meth:`~ddarm.potentials.shapes.Shape.pseudo_distance_gradient`."""
    prm = shape if isinstance(shape, ShapeParameters) else parameters(shape)
    pts = np.ascontiguousarray(np.atleast_2d(np.asarray(points, dtype=float)))
    if pts.shape[1] != len(prm.centre):
        raise ValueError(f"expected points of shape (N, {len(prm.centre)}), got {pts.shape}")
    n = len(pts)
    K = np.empty(n)
    grad = np.empty_like(pts)
    warm = np.full(n, -1.0) if K_warm is None else np.asarray(K_warm, dtype=float)
    pseudo_distance_gradient_kernel(pts, *prm, float(alpha), float(beta), warm, K, grad)
    return K, grad
