"""The pseudo-distance K and its gradient for every shape, compiled with numba.

The same mathematics as :mod:`ddarm.potentials.shapes` (eqs. 7.10-7.30), whose scipy path
stays the test oracle, one point at a time in compiled loops: K + 1 = Φ(p, K) is solved by
Newton's method on g(K) = Φ(K) − 1 − K with the analytic g'(K) = ∂Φ/∂K − 1, safeguarded by a
bracket [lo, hi] with g(lo) > 0 > g(hi): a step that would leave the bracket is replaced by
bisection, so the iteration never leaves it. The bracket's top, max_i |q_i|/h_i + 1, is
doubled until g < 0 there; its floor is a K below which g > 0 (:func:`_first_root_floor`),
close to K far from the shape, where Newton starts. ∇K = (∂Φ/∂p) / (1 − ∂Φ/∂K) by implicit
differentiation, as the oracle.

With constant half-extents and the weights referred to the longest axis g strictly falls
(:func:`_monotone`): one root. Half-extents that scale with K can give g several roots at a
point (hypothesis found a trapezoid with roots 0.057, 0.40 and 0.44); K is the first, the first
contour through the point as K grows from the surface: there a geometric scan up from the
floor brackets the first sign change before Newton, as the oracle's bracketing does. A warm
start (the previous tick's K) starts Newton where it lies in the bracket; where g can turn it
skips the scan only if it brackets a root within ±10 %, following that root's branch.

A shape is described to the kernels by :func:`parameters`: its half-extent profiles
(offset, slope, the coordinate they scale with), whether it is a cone (coordinates (z, r)) or
an ellipsoid (its own Φ), its fixed exponent if any, the corner normalisation, the apex floor
of sloped profiles and the weights' reference axis. The inner functions share one work array
per point (no allocation per evaluation); the batch kernels spread
large batches over numba's threads; :func:`obstacle_gradient_point` is the loop's call: K, the
energy and ∇U at one point.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Protocol

import numba
import numpy as np

#: Newton stops when a step is below this, absolute plus relative to K (the oracle's
#: Chandrupatla tolerances).
_TOL = 1e-13
_MAX_ITER = 100
#: The scan for the first root where g can turn: SCAN_POINTS points from lo_0 + 1e-3 of the
#: bracket up to its top, in geometric steps of 1.35 (the oracle's too: it imports these). A dip of
#: g below 0 narrower than a step can be missed: with 12 points (steps of 1.87) hypothesis
#: found a cone whose g is negative on [0.0179, 0.0241] only, between two scan points.
SCAN_POINTS = 24
SCAN_FIRST = 1e-3
SCAN_RATIO = (1.0 / SCAN_FIRST) ** (1.0 / (SCAN_POINTS - 1))
# The kernels bake these in when they compile, and numba re-compiles its cached kernels only
# when this file changes: they live here, and the oracle (ddarm.potentials.shapes) imports them.
EPS_K = 1e-9  # below this K a point is on the surface
MIN_H = 1e-9  # half-extents are kept above this for the inside test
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
    ref: int  # the weights' reference axis (Shape.reference_axis)


class Parametrized(Protocol):
    """A shape the kernels can take (:class:`ddarm.potentials.shapes.Shape` is one)."""

    def parameters(self) -> ShapeParameters: ...


def parameters(shape: Parametrized) -> ShapeParameters:
    """The compiled kernels' description of ``shape`` (:meth:`~ddarm.potentials.shapes.Shape.
    parameters`)."""
    return shape.parameters()


#: Rows of the work array (m columns) the inner functions share: no allocation per call.
#: ``_LOGQ`` (ln |q_i|) and, for constant half-extents, ``_LOGH`` (ln h_i) are set once a point.
_H, _DH_DK, _DH_DQ, _LOGR, _W, _LOGQ, _LOGH = 0, 1, 2, 3, 4, 5, 6
_WORK_ROWS = 8  # the last row is ∂Φ/∂q's scratch


@numba.njit(cache=True, inline="always")
def _exponent(s: ShapeParameters, K: float, alpha: float, beta: float) -> tuple[float, float]:
    """n(K) of eq. 7.15 and dn/dK (or the fixed exponent and 0)."""
    if s.fixed_n > 0.0:
        return s.fixed_n, 0.0
    e = np.exp(-alpha * beta * max(K, EPS_K))
    return 1.0 / (1.0 - e), -alpha * beta * e / ((1.0 - e) * (1.0 - e))


@numba.njit(cache=True, inline="always")
def _half_extents(q: np.ndarray, s: ShapeParameters, K: float, wk: np.ndarray) -> None:
    """h_i, ∂h_i/∂K and ∂h_i/∂q[along_i] at K into ``wk`` (the smooth apex floor of sloped
    profiles, h ← (h + √(h² + ε²)) / 2, applied)."""
    offset, slope, along, eps_floor = s.offset, s.slope, s.along, s.eps_floor
    K1 = K + 1.0
    for i in range(offset.shape[0]):
        t = q[along[i]]
        h = offset[i] + slope[i] * t / K1
        dh_dK = 0.0
        dh_dq = 0.0
        if slope[i] != 0.0:
            dh_dK = -slope[i] * t / (K1 * K1)
            dh_dq = slope[i] / K1
            if eps_floor > 0.0:
                root = np.sqrt(h * h + eps_floor * eps_floor)
                factor = 0.5 * (1.0 + h / root)
                h = 0.5 * (h + root)
                dh_dK *= factor
                dh_dq *= factor
        wk[_H, i] = h
        wk[_DH_DK, i] = dh_dK
        wk[_DH_DQ, i] = dh_dq


@numba.njit(cache=True, inline="always")
def _phi_value(
    q: np.ndarray, s: ShapeParameters, K: float, alpha: float, beta: float, wk: np.ndarray
) -> float:
    """Φ at K (> 0) alone: the bracket's and the scan's evaluations."""
    m = q.shape[0]
    K1 = K + 1.0
    if s.kind == KIND_ELLIPSOID:
        hmax = s.offset.max()
        u2 = 0.0
        for i in range(m):
            u = q[i] / (hmax + (s.offset[i] - hmax) / K1)
            u2 += u * u
        return np.sqrt(u2)
    sloped = s.eps_floor > 0.0
    if sloped:
        _half_extents(q, s, K, wk)
    n, _ = _exponent(s, K, alpha, beta)
    log_c = np.log(s.corner)
    ref = s.ref
    log_h0 = np.log(wk[_H, ref]) if sloped else wk[_LOGH, ref]
    top = -np.inf
    for i in range(m):  # ln T_i, kept in the ln r row as scratch
        log_h = np.log(wk[_H, i]) if sloped else wk[_LOGH, i]
        lt = 2.0 * (log_h - log_h0) + 2.0 * n * (wk[_LOGQ, i] - log_h) - log_c
        wk[_LOGR, i] = lt
        top = max(top, lt)
    tot = 0.0
    for i in range(m):
        tot += np.exp(wk[_LOGR, i] - top)
    return np.exp((top + np.log(tot)) / (2.0 * n))


@numba.njit(cache=True, inline="always")
def _phi(
    q: np.ndarray,
    s: ShapeParameters,
    K: float,
    alpha: float,
    beta: float,
    wk: np.ndarray,
    dphi_dq: np.ndarray,
) -> tuple[float, float]:
    """Φ and ∂Φ/∂K at K (> 0), and ∂Φ/∂q into ``dphi_dq`` (m,)."""
    offset, along = s.offset, s.along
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
    sloped = s.eps_floor > 0.0
    if sloped:
        _half_extents(q, s, K, wk)
    n, dn = _exponent(s, K, alpha, beta)
    log_c = np.log(s.corner)
    ref = s.ref
    log_h0 = np.log(wk[_H, ref]) if sloped else wk[_LOGH, ref]
    top = -np.inf
    for i in range(m):
        log_h = np.log(wk[_H, i]) if sloped else wk[_LOGH, i]
        logr = wk[_LOGQ, i] - log_h
        wk[_LOGR, i] = logr
        lt = 2.0 * (log_h - log_h0) + 2.0 * n * logr - log_c
        wk[_W, i] = lt
        top = max(top, lt)
    tot = 0.0
    for i in range(m):
        w = np.exp(wk[_W, i] - top)
        wk[_W, i] = w
        tot += w
    logS = top + np.log(tot)
    dlnS_dn = 0.0
    for i in range(m):
        wk[_W, i] /= tot  # T_i / S
        if np.isfinite(wk[_LOGR, i]):
            dlnS_dn += wk[_W, i] * 2.0 * wk[_LOGR, i]
    phi = np.exp(logS / (2.0 * n))
    dlnphi_dn = -logS / (2.0 * n * n) + dlnS_dn / (2.0 * n)
    # ∂ln S/∂h_j = w_j (2 − 2n)/h_j, and − 2/h_ref (Σ w = 1) on j = ref
    dlnS_dK = 0.0
    for k in range(m):
        # ∂ln T_k/∂q_k = 2n/q_k, 0 where the weight is 0 (q_k = 0, or subnormal q_k)
        w = wk[_W, k]
        dphi_dq[k] = w * 2.0 * n / q[k] if (q[k] != 0.0 and w > 0.0) else 0.0
    for j in range(m):
        dlnS_dh = wk[_W, j] * (2.0 - 2.0 * n) / wk[_H, j]
        if j == ref:
            dlnS_dh -= 2.0 / wk[_H, ref]
        dlnS_dK += dlnS_dh * wk[_DH_DK, j]
        dphi_dq[along[j]] += dlnS_dh * wk[_DH_DQ, j]
    for k in range(m):
        dphi_dq[k] *= phi / (2.0 * n)
    return phi, phi * (dlnphi_dn * dn + dlnS_dK / (2.0 * n))


@numba.njit(cache=True, inline="always")
def _g(q: np.ndarray, s: ShapeParameters, x: float, alpha: float, beta: float, wk: np.ndarray):  # type: ignore[no-untyped-def]
    """g(x) = Φ(q, x) − 1 − x."""
    return _phi_value(q, s, max(x, EPS_K), alpha, beta, wk) - 1.0 - x


@numba.njit(cache=True, inline="always")
def _first_root_floor(q: np.ndarray, s: ShapeParameters, wk: np.ndarray) -> float:
    """A K below which g > 0, for constant half-extents: Φ(K) ≥ (w_j / c)^{1/2n} r_j for every
    term j, and (w_j / c)^{1/2n} ≥ min(1, √(w_j / c)) for n ≥ 1, so Φ ≥ L = max_j min(1,
    √(w_j / c)) r_j and g(x) = Φ(x) − 1 − x > 0 for x < L − 1. Far from the shape L − 1 is
    close to K, and the scan for the first root starts there."""
    L = 0.0
    h0 = wk[_H, s.ref]
    for j in range(q.shape[0]):
        h = wk[_H, j]
        f = min(1.0, h / h0 / np.sqrt(s.corner))  # √(w_j / c), w_j = (h_j / h_0)²
        L = max(L, f * abs(q[j]) / h)
    return max(0.0, (1.0 - 1e-12) * L - 1.0)


@numba.njit(cache=True, inline="always")
def _prepare(q: np.ndarray, s: ShapeParameters, wk: np.ndarray) -> None:
    """The work rows a point's evaluations share: ln |q_i|, and for constant half-extents
    h_i and ln h_i."""
    for i in range(q.shape[0]):
        wk[_LOGQ, i] = np.log(abs(q[i])) if q[i] != 0.0 else -np.inf
    if s.eps_floor == 0.0:
        _half_extents(q, s, 0.0, wk)
        for i in range(q.shape[0]):
            wk[_LOGH, i] = np.log(wk[_H, i])


@numba.njit(cache=True)
def g_at(q: np.ndarray, s: ShapeParameters, K: np.ndarray, alpha: float, beta: float) -> np.ndarray:
    """g(K) = Φ(q, K) − 1 − K at local coordinates q (m,) for each K (for tests and plots)."""
    wk = np.empty((_WORK_ROWS, q.shape[0]))
    _prepare(q, s, wk)
    out = np.empty(K.shape[0])
    for i in range(K.shape[0]):
        out[i] = _g(q, s, K[i], alpha, beta, wk)
    return out


@numba.njit(cache=True, inline="always")
def _monotone(s: ShapeParameters, wk: np.ndarray) -> bool:
    """Whether g(K) = Φ − 1 − K is strictly decreasing, so that its root is unique.

    An ellipsoid's blended semi-axes grow with K, so Φ falls. With constant half-extents Φ is
    V^{1/2n} times the power mean of order 2n of the r_i with weights v_i / V, v_i = w_i / c,
    V = Σ v_i: the mean does not fall as n grows, and neither does V^{1/2n} where V ≤ 1, so Φ
    does not rise as K grows (n falls) and g' ≤ −1. Where V > 1 (a first half-extent smaller
    than the rest: a thin plate) or the half-extents scale with K, g can turn."""
    if s.kind == KIND_ELLIPSOID:
        return True
    if s.eps_floor > 0.0:
        return False
    h0 = wk[_H, s.ref]
    V = 0.0
    for i in range(s.offset.shape[0]):
        V += (wk[_H, i] / h0) ** 2
    return s.corner >= V


@numba.njit(cache=True)
def _solve(
    q: np.ndarray,
    s: ShapeParameters,
    alpha: float,
    beta: float,
    K_warm: float,
    dK_dq: np.ndarray,
    wk: np.ndarray,
) -> tuple[float, int]:
    """K at local coordinates q (m,) and dK/dq into ``dK_dq``; also the iterations used."""
    offset, slope, along = s.offset, s.slope, s.along
    m = q.shape[0]
    scratch = wk[_WORK_ROWS - 1]
    # inside, or on the surface to rounding: K = 0, ∇K = 0
    ratio = 0.0
    total = 0.0
    for i in range(m):
        h0 = max(offset[i] + slope[i] * q[along[i]], MIN_H)
        r = abs(q[i]) / h0
        ratio = max(ratio, r)
        total += r * r
    for i in range(m):
        dK_dq[i] = 0.0
    inside = total <= 1.0 + 1e-9 if s.kind == KIND_ELLIPSOID else ratio <= 1.0 + 1e-9
    if inside:
        return 0.0, 0
    sloped = s.eps_floor > 0.0
    _prepare(q, s, wk)
    # below lo_0 there is no root (see _first_root_floor); g(lo_0) > 0 where lo_0 > 0
    lo_0 = 0.0 if sloped or s.kind == KIND_ELLIPSOID else _first_root_floor(q, s, wk)
    if lo_0 == 0.0 and _phi_value(q, s, EPS_K, alpha, beta, wk) - 1.0 <= 1e-12:
        return 0.0, 0
    hi = ratio + 1.0
    monotone = _monotone(s, wk)
    # with constant half-extents and Σ w_i ≤ c (monotone), Φ ≤ max_i r_i = ratio, so g(hi) < 0
    # as it stands; otherwise grow the bracket's top until g < 0 there
    if not monotone or sloped or s.kind == KIND_ELLIPSOID:
        for _ in range(200):
            if _g(q, s, hi, alpha, beta, wk) < 0.0:
                break
            hi *= 2.0
    lo = lo_0
    if not monotone:
        # g can have several roots in [lo_0, hi] (scaled half-extents; a thin plate's
        # weights); K is the first, the first contour through q as K grows from the surface: a
        # geometric scan up from lo_0 brackets it before Newton, unless a warm start (the tick
        # before's K) brackets a root within ±_WARM_SPAN: that branch is followed
        a, b = (1.0 - _WARM_SPAN) * K_warm, (1.0 + _WARM_SPAN) * K_warm
        if (
            K_warm > 0.0
            and lo_0 <= a
            and b < hi
            and _g(q, s, a, alpha, beta, wk) > 0.0
            and _g(q, s, b, alpha, beta, wk) < 0.0
        ):
            lo, hi = a, b
        else:
            span = hi - lo_0
            step = span * SCAN_FIRST
            for _ in range(SCAN_POINTS):
                x_j = lo_0 + step if step < span else hi
                if _g(q, s, x_j, alpha, beta, wk) < 0.0:
                    hi = x_j
                    break
                lo = x_j
                step *= SCAN_RATIO
    # from the warm start, else the floor where it is close (far away), else the middle
    x = K_warm if lo < K_warm < hi else (lo if lo > 0.0 else 0.5 * (lo + hi))
    iterations = 0
    dphi_dK = 0.0
    for _ in range(_MAX_ITER):
        iterations += 1
        phi, dphi_dK = _phi(q, s, max(x, EPS_K), alpha, beta, wk, scratch)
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
    # ∇K from the last evaluation's partial derivatives: it was within the tolerance of K
    K = max(x, 0.0)
    for i in range(m):
        dK_dq[i] = scratch[i] / (1.0 - dphi_dK)
    return K, iterations


@numba.njit(cache=True)
def _points(
    points: np.ndarray,
    s: ShapeParameters,
    alpha: float,
    beta: float,
    K_warm: np.ndarray,
    K_out: np.ndarray,
    grad_out: np.ndarray,
    first: int,
    stop: int,
) -> int:
    """K and ∇K of points[first:stop] (world frame); the Newton iterations used."""
    centre, R = s.centre, s.R
    d = points.shape[1]
    m = s.offset.shape[0]
    p = np.empty(d)
    q = np.empty(m)
    dK_dq = np.empty(m)
    g_local = np.empty(d)
    wk = np.empty((_WORK_ROWS, m))
    total = 0
    for n in range(first, stop):
        for j in range(d):  # p_local = (p − centre) R
            acc = 0.0
            for i in range(d):
                acc += (points[n, i] - centre[i]) * R[i, j]
            p[j] = acc
        if s.kind == KIND_CONE:  # q = (z, r)
            q[0], q[1] = p[2], np.hypot(p[0], p[1])
        else:
            for j in range(m):
                q[j] = p[j]
        K, it = _solve(q, s, alpha, beta, K_warm[n], dK_dq, wk)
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


@numba.njit(cache=True, parallel=True)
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
    ref: int,
    alpha: float,
    beta: float,
    K_warm: np.ndarray,
    K_out: np.ndarray,
    grad_out: np.ndarray,
    chunks: int,
) -> int:
    """K (N,) and ∇K (N, d) in the world frame at world points (N, d), warm-started from
    ``K_warm`` (N,) (negative: none), in ``chunks`` spread over numba's threads (one chunk:
    the calling thread alone, :func:`_chunks` picks); returns the Newton iterations used.

    The shape comes as the fields of :class:`ShapeParameters` in order (call it with
    ``points, *params, ...``): flat arguments dispatch faster than a named tuple, which the
    kernel builds once for the inner functions."""
    s = ShapeParameters(kind, centre, R, offset, slope, along, fixed_n, corner, eps_floor, ref)
    n = points.shape[0]
    total = 0
    for c in numba.prange(chunks):
        first = c * n // chunks
        stop = (c + 1) * n // chunks
        total += _points(points, s, alpha, beta, K_warm, K_out, grad_out, first, stop)
    return total


#: Points a thread takes at least, in a batch: below this the threads cost more than they save.
_BATCH_CHUNK = 2048
#: From this many points the kernels spread a batch over numba's threads.
BATCH_MIN = 4 * _BATCH_CHUNK


def _chunks(n: int) -> int:
    """How many chunks a batch of ``n`` points is cut into: 1 (the calling thread) below
    BATCH_MIN, else up to four a thread of at least _BATCH_CHUNK points each."""
    if n < BATCH_MIN:
        return 1
    return max(1, min(n // _BATCH_CHUNK, 4 * numba.get_num_threads()))


def pseudo_distance_gradient(
    shape: Parametrized | ShapeParameters,
    points: np.ndarray,
    alpha: float,
    beta: float = 1.0,
    K_warm: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """K (N,) and ∇K (N, d) in the world frame at world points (N, d): the compiled path of
    :meth:`~ddarm.potentials.shapes.Shape.pseudo_distance_gradient` (the scipy oracle), the same
    numbers to 1e-10 in K and 1e-8 in ∇K.

    ``shape`` is a :class:`~ddarm.potentials.shapes.Shape` or its :func:`parameters`; ``alpha``
    and ``beta`` are the α and β_n of eq. 7.15. ``K_warm`` (N,), optional, is a K per point to
    start Newton from (the loop passes the tick before's); a negative entry means none. Batches
    of :data:`BATCH_MIN` points or more are spread over numba's threads."""
    prm = shape if isinstance(shape, ShapeParameters) else shape.parameters()
    pts = np.ascontiguousarray(np.atleast_2d(np.asarray(points, dtype=float)))
    if pts.shape[1] != len(prm.centre):
        raise ValueError(f"expected points of shape (N, {len(prm.centre)}), got {pts.shape}")
    n = len(pts)
    K = np.empty(n)
    grad = np.empty_like(pts)
    warm = np.full(n, -1.0) if K_warm is None else np.asarray(K_warm, dtype=float)
    pseudo_distance_gradient_kernel(pts, *prm, float(alpha), float(beta), warm, K, grad, _chunks(n))
    return K, grad


# -- one point in the loop: K, the energy and ∇U in one call --------------------------------------
ENERGY_AVOIDANCE, ENERGY_APPROACH, ENERGY_FIRAS = 0, 1, 2
_K_MIN = 1e-6  # as ddarm.potentials.energies: the potential is held there on the surface


@numba.njit(cache=True)
def _energy(kind: int, A: float, r0: float, alpha: float, K: float) -> tuple[float, float]:
    """U and dU/dK of :mod:`ddarm.potentials.energies`' Avoidance (eq. 7.31), Approach (eq.
    7.32) or Firas (eq. 7.9), at one K: the same expressions, term by term."""
    if kind == ENERGY_AVOIDANCE:
        k = max(K, _K_MIN)
        e = np.exp(-alpha * k)
        dU = -A * e * (alpha / k + 1.0 / (k * k)) if K > _K_MIN else 0.0
        return A * e / k, dU
    if kind == ENERGY_APPROACH:
        k = max(K, 0.0)
        if k >= 1.0:
            e = np.exp(-alpha * k)
            return A * e / k, -A * e * (alpha / k + 1.0 / (k * k))
        p = 1.0 + 1.0 / alpha
        e = np.exp(-alpha * k**p)
        return A * e, (-A * alpha * p * k ** (p - 1.0) * e if k > 0.0 else -0.0)
    r = max(K, _K_MIN)
    if r >= r0:
        return 0.0, 0.0
    d = 1.0 / r - 1.0 / r0
    return 0.5 * A * d * d, (-A * d / (r * r) if K > _K_MIN else 0.0)


@numba.njit(cache=True)
def obstacle_gradient_point(
    point: np.ndarray,
    kind: int,
    centre: np.ndarray,
    R: np.ndarray,
    offset: np.ndarray,
    slope: np.ndarray,
    along: np.ndarray,
    fixed_n: float,
    corner: float,
    eps_floor: float,
    ref: int,
    alpha: float,
    beta: float,
    energy: int,
    A: float,
    r0: float,
    K_warm: np.ndarray,
    grad_out: np.ndarray,
) -> float:
    """One obstacle at one world point (d,): ∇U into ``grad_out`` (d,), the potential U
    returned, and K written into ``K_warm`` (1,), from which it was warm-started: the loop's
    tick in one call (the energies as :func:`_energy`)."""
    s = ShapeParameters(kind, centre, R, offset, slope, along, fixed_n, corner, eps_floor, ref)
    pts = point.reshape(1, point.shape[0])
    K_out = np.empty(1)
    grad = grad_out.reshape(1, point.shape[0])
    _points(pts, s, alpha, beta, K_warm, K_out, grad, 0, 1)
    U, dU = _energy(energy, A, r0, alpha, K_out[0])
    for i in range(point.shape[0]):
        grad_out[i] *= dU
    K_warm[0] = K_out[0]
    return U


# -- the potential-field law's tick in one call ---------------------------------------------------
#: Columns of :func:`pack` 's float rows: centre (3), R (3 × 3), offset (3), slope (3), then
#: fixed_n, corner, eps_floor, alpha, beta, A, r0; and of its int rows: kind, d, m, ref,
#: energy, along (3). Shapes of fewer dimensions or terms leave the rest 0.
_F_CENTRE, _F_R, _F_OFFSET, _F_SLOPE, _F_SCALARS = 0, 3, 12, 15, 18
_F_COLUMNS, _I_COLUMNS = 25, 8
WELL_QUADRATIC, WELL_CONICAL = 0, 1


def pack(
    obstacles: list[tuple[ShapeParameters, float, float, int, float, float]],
) -> tuple[np.ndarray, np.ndarray]:
    """Float (n, 25) and int (n, 8) rows of obstacles given as (shape parameters, α, β, energy
    kind, A, r0), for :func:`potential_field_force`."""
    F = np.zeros((len(obstacles), _F_COLUMNS))
    ints = np.zeros((len(obstacles), _I_COLUMNS), dtype=np.int64)
    for o, (s, alpha, beta, energy, A, r0) in enumerate(obstacles):
        d, m = len(s.centre), len(s.offset)
        F[o, _F_CENTRE : _F_CENTRE + d] = s.centre
        F[o, _F_R : _F_R + 9].reshape(3, 3)[:d, :d] = s.R
        F[o, _F_OFFSET : _F_OFFSET + m] = s.offset
        F[o, _F_SLOPE : _F_SLOPE + m] = s.slope
        F[o, _F_SCALARS:] = (s.fixed_n, s.corner, s.eps_floor, alpha, beta, A, r0)
        ints[o, :5] = (s.kind, d, m, s.ref, energy)
        ints[o, 5 : 5 + m] = s.along
    return F, ints


@numba.njit(cache=True)
def potential_field_force(
    x: np.ndarray,
    xd: np.ndarray,
    goal: np.ndarray,
    damping: np.ndarray,
    well: int,
    well_k: float,
    well_s: float,
    max_force: float,
    F: np.ndarray,
    ints: np.ndarray,
    K_warm: np.ndarray,
    f_out: np.ndarray,
) -> None:
    """The potential-field law's force at the tool x (3,) moving at ẋ (3,): f = −∇U_well(x −
    goal) − D ẋ − Σ ∇U_obstacle(x), limited to ``max_force`` in norm, into ``f_out`` (3,).
    The well is quadratic (∇U = k dx, eq. 7.4) or conical (2k dx inside s, 2ks dx/|dx|
    outside, eq. 7.8); the obstacles come packed by :func:`pack` (a 2D one acts on x, y), each
    warm-started from its ``K_warm`` entry, which takes its new K. The same arithmetic as
    the law's numpy path, term by term."""
    g = np.empty(3)  # ∇U + D ẋ, negated at the end
    dx = np.empty(3)
    r2 = 0.0
    for i in range(3):
        g[i] = damping[i] * xd[i]
        dx[i] = x[i] - goal[i]
        r2 += dx[i] * dx[i]
    if well == WELL_QUADRATIC:
        for i in range(3):
            g[i] += well_k * dx[i]
    else:
        r = np.sqrt(r2)
        scale = 2.0 * well_k if r < well_s else 2.0 * well_k * well_s / r
        for i in range(3):
            g[i] += scale * dx[i]
    K_out = np.empty(1)
    for o in range(F.shape[0]):
        d, m = ints[o, 1], ints[o, 2]
        R = np.empty((d, d))
        for i in range(d):
            for j in range(d):
                R[i, j] = F[o, _F_R + 3 * i + j]
        s = ShapeParameters(
            ints[o, 0],
            F[o, _F_CENTRE : _F_CENTRE + d].copy(),
            R,
            F[o, _F_OFFSET : _F_OFFSET + m].copy(),
            F[o, _F_SLOPE : _F_SLOPE + m].copy(),
            ints[o, 5 : 5 + m].copy(),
            F[o, _F_SCALARS],
            F[o, _F_SCALARS + 1],
            F[o, _F_SCALARS + 2],
            ints[o, 3],
        )
        pts = np.empty((1, d))
        for i in range(d):
            pts[0, i] = x[i]
        gr = np.empty((1, d))
        warm = np.empty(1)
        warm[0] = K_warm[o]
        alpha, beta = F[o, _F_SCALARS + 3], F[o, _F_SCALARS + 4]
        _points(pts, s, alpha, beta, warm, K_out, gr, 0, 1)
        _, dU = _energy(ints[o, 4], F[o, _F_SCALARS + 5], F[o, _F_SCALARS + 6], alpha, K_out[0])
        for i in range(d):
            g[i] += dU * gr[0, i]
        K_warm[o] = K_out[0]
    n2 = 0.0
    for i in range(3):
        n2 += g[i] * g[i]
    limit = max_force / np.sqrt(n2) if n2 > max_force * max_force else 1.0
    for i in range(3):
        f_out[i] = -g[i] * limit


@numba.njit(cache=True)
def _obstacle_points(
    points: np.ndarray,
    s: ShapeParameters,
    alpha: float,
    beta: float,
    energy: int,
    A: float,
    r0: float,
    K_warm: np.ndarray,
    K_out: np.ndarray,
    U_out: np.ndarray,
    G_out: np.ndarray,
    first: int,
    stop: int,
) -> None:
    """K, U and ∇U of points[first:stop]: :func:`_points`, then the energy (:func:`_energy`)."""
    _points(points, s, alpha, beta, K_warm, K_out, G_out, first, stop)
    for n in range(first, stop):
        U, dU = _energy(energy, A, r0, alpha, K_out[n])
        U_out[n] = U
        for i in range(points.shape[1]):
            G_out[n, i] *= dU


@numba.njit(cache=True, parallel=True)
def obstacle_batch(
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
    ref: int,
    alpha: float,
    beta: float,
    energy: int,
    A: float,
    r0: float,
    K_warm: np.ndarray,
    K_out: np.ndarray,
    U_out: np.ndarray,
    G_out: np.ndarray,
    chunks: int,
) -> None:
    """An obstacle's K (N,), U (N,) and ∇U (N, d) at world points (N, d) in ``chunks`` spread
    over numba's threads (one chunk: the calling thread alone): the field's path, the energy
    included, as :meth:`~ddarm.potentials.field.Obstacle.evaluate` gives it."""
    s = ShapeParameters(kind, centre, R, offset, slope, along, fixed_n, corner, eps_floor, ref)
    n = points.shape[0]
    for c in numba.prange(chunks):
        first = c * n // chunks
        stop = (c + 1) * n // chunks
        _obstacle_points(
            points, s, alpha, beta, energy, A, r0, K_warm, K_out, U_out, G_out, first, stop
        )


def obstacle_evaluate(
    args: tuple[Any, ...], points: np.ndarray, K_warm: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """K, U and ∇U of an obstacle given as its compiled arguments (its shape's
    :class:`ShapeParameters`, α, β, the energy kind, A and r0) at (N, d) points."""
    pts = np.ascontiguousarray(np.atleast_2d(np.asarray(points, dtype=float)))
    d = len(args[1])
    if pts.shape[1] != d:
        raise ValueError(f"expected points of shape (N, {d}), got {pts.shape}")
    n = len(pts)
    K, U, G = np.empty(n), np.empty(n), np.empty_like(pts)
    warm = np.full(n, -1.0) if K_warm is None else np.asarray(K_warm, dtype=float)
    obstacle_batch(pts, *args, warm, K, U, G, _chunks(n))  # type: ignore[call-arg]
    return K, U, G
