"""A ring's frequency and decay: a damped sinusoid fitted to a signal (issue 14, part 2).

    y(t) ≈ e^{σ τ} (a cos ω τ + b sin ω τ) + c,   τ = t − t₀

fitted by scipy's least squares, the spectrum serving only as a starting value. It replaces a
Hann-tapered spectral peak, which a fast-decaying ring (σ ≈ −20 s⁻¹ over a 0.8 s window) loses
to a low-frequency bin, and which reported the DC bin of a signal with no ring at all.

:func:`fit_ring` fits a window that starts at the signal's largest excursion (a ring decays
from there) and lasts a few of its decay times; it returns ``None`` where no ring explains the
signal: fewer than :data:`MIN_CYCLES` cycles in the window, a frequency at Nyquist, a fit
that explains less than :data:`MIN_EXPLAINED` of the variance, or (fitted from the largest
excursion) one that grows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

#: A ring must show this many cycles in its window.
MIN_CYCLES = 2.0
#: The share of the window's variance the fit must explain.
MIN_EXPLAINED = 0.5
#: The window: at most this many cycles, and at most this many decay times 1/|σ|.
WINDOW_CYCLES = 12.0
WINDOW_DECAYS = 4.0


@dataclass(frozen=True)
class Ring:
    """A fitted ring: frequency ω [rad/s], decay rate σ [1/s] (negative: decaying), the
    amplitude at the window's start, the offset, the window (t₀, t₁), the share of the
    window's variance explained, and the residual's RMS (the noise the fit leaves)."""

    omega_rad_s: float
    sigma_per_s: float
    amplitude: float
    offset: float
    window_s: tuple[float, float]
    explained: float
    residual_rms: float

    def envelope(self, t: np.ndarray) -> np.ndarray:
        """The ring's envelope |A| e^{σ (t − t₀)} about its offset."""
        return self.amplitude * np.exp(self.sigma_per_s * (np.asarray(t) - self.window_s[0]))


def spectral_peak_rad_s(
    t: np.ndarray, y: np.ndarray, min_cycles: float = MIN_CYCLES
) -> float | None:
    """The largest peak of ``y``'s spectrum (mean removed, no taper, zero-padded, refined by
    a parabola) among frequencies of at least ``min_cycles`` cycles over the signal: never
    the DC bin. ``None`` for fewer than 16 samples."""
    if len(y) < 16:
        return None
    dt = float(t[1] - t[0])
    nfft = 8 * int(2 ** np.ceil(np.log2(len(y))))
    spec = np.abs(np.fft.rfft(y - y.mean(), nfft))
    freq = np.fft.rfftfreq(nfft, dt)
    low = min_cycles / (len(y) * dt)
    spec[freq < low] = 0.0
    i = int(np.argmax(spec))
    if spec[i] == 0.0:
        return None
    if 0 < i < len(spec) - 1:
        a, b, c = spec[i - 1], spec[i], spec[i + 1]
        denom = a - 2 * b + c
        i_f = i + (0.5 * (a - c) / denom if denom != 0 else 0.0)
    else:
        i_f = float(i)
    return float(2 * np.pi * i_f / (nfft * dt))


def _model(p: np.ndarray, tau: np.ndarray) -> np.ndarray:
    a, b, sigma, omega, c = p
    # the exponent bounded: the optimizer may try a σ no ring has (e^50 over a window is
    # already no ring), and the residuals must stay finite
    grow = np.exp(np.clip(sigma * tau, -700.0, 50.0))
    return grow * (a * np.cos(omega * tau) + b * np.sin(omega * tau)) + c


def _fit(tau: np.ndarray, y: np.ndarray, omega0: float, sigma0: float) -> np.ndarray:
    c0 = float(np.median(y[len(y) // 2 :]))
    # the linear parameters at the starting ω, σ by least squares, then all five together
    grow = np.exp(np.clip(sigma0 * tau, -700.0, 50.0))
    basis = np.column_stack([grow * np.cos(omega0 * tau), grow * np.sin(omega0 * tau)])
    (a0, b0), *_ = np.linalg.lstsq(basis, y - c0, rcond=None)
    p0 = np.array([a0, b0, sigma0, omega0, c0])
    res = least_squares(lambda p: _model(p, tau) - y, p0, method="lm", x_scale="jac")
    return np.asarray(res.x)


def _best(t: np.ndarray, y: np.ndarray, start: int, stop: int, omega0: float,
          sigmas: tuple[float, ...]) -> tuple[float, np.ndarray]:  # fmt: skip
    """The lowest-cost fit of the window from each starting σ: (mean squared residual, p)."""
    tau, yw = t[start:stop] - t[start], y[start:stop]
    out: tuple[float, np.ndarray] | None = None
    for sigma0 in sigmas:
        p = _fit(tau, yw, omega0, sigma0)
        cost = float(np.mean((_model(p, tau) - yw) ** 2))
        if out is None or cost < out[0]:
            out = (cost, p)
    assert out is not None
    return out


def fit_ring(t: np.ndarray, y: np.ndarray, from_excursion: bool = True) -> Ring | None:
    """:func:`_fit_ring`; a fit that breaks down numerically (a singular basis, an ω of 0)
    is no ring either."""
    try:
        with np.errstate(all="ignore"):
            return _fit_ring(t, y, from_excursion)
    except (np.linalg.LinAlgError, ValueError, ZeroDivisionError, FloatingPointError):
        return None


def _fit_ring(t: np.ndarray, y: np.ndarray, from_excursion: bool = True) -> Ring | None:
    """The damped sinusoid that best explains ``y`` from its largest excursion on (see the
    module), or ``None`` where no ring does. ``from_excursion=False`` fits from the first
    sample instead, over at most :data:`WINDOW_CYCLES` cycles: a ring that may grow (a
    hold's growth rate), whose largest excursion is its end."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if len(y) < 32 or not np.all(np.isfinite(y)):
        return None
    dt = float(t[1] - t[0])
    start = int(np.argmax(np.abs(y - np.median(y)))) if from_excursion else 0
    end = len(y)
    omega0 = spectral_peak_rad_s(t[start:], y[start:])
    if omega0 is None or end - start < 32:
        return None

    def window(omega: float, sigma: float | None) -> int:
        cycles = int(WINDOW_CYCLES * 2 * np.pi / omega / dt)
        if sigma is not None and sigma < 0:
            least = int(1.5 * MIN_CYCLES * 2 * np.pi / omega / dt)
            cycles = min(cycles, max(int(WINDOW_DECAYS / -sigma / dt), least))
        return min(end, start + max(cycles, 32))

    stop = window(omega0, None)
    starts: tuple[float, ...] = (-0.01 * omega0, -0.05 * omega0, -0.2 * omega0)
    if not from_excursion:  # a hold's ring may grow
        starts = (*starts, 0.01 * omega0)
    _, p = _best(t, y, start, stop, omega0, starts)
    if not abs(float(p[3])) > 1e-9:
        return None
    # the ring proper: one period past the excursion (the impulse that started it leaves a
    # fast transient there, which biases σ), over a window of its own decay
    if from_excursion:
        period = round(2 * np.pi / abs(float(p[3])) / dt)
        if end - (start + period) >= 32:
            start += period
        stop = window(abs(float(p[3])), float(p[2]))
        _, p = _best(t, y, start, stop, abs(float(p[3])), (float(p[2]),))
    a, b, sigma, omega, c = (float(v) for v in p)
    tau, yw = t[start:stop] - t[start], y[start:stop]
    resid = _model(p, tau) - yw
    var = float(np.var(yw))
    explained = 1.0 - float(np.mean(resid**2)) / var if var > 0 else 0.0
    omega = abs(omega)
    if from_excursion and sigma > 0:
        return None  # fitted from its largest excursion, a ring cannot grow: noise was fitted
    if (
        not np.isfinite(omega)
        or omega * float(tau[-1]) / (2 * np.pi) < MIN_CYCLES
        or omega >= 0.95 * np.pi / dt
        or explained < MIN_EXPLAINED
    ):
        return None
    return Ring(
        omega_rad_s=omega,
        sigma_per_s=sigma,
        amplitude=float(np.hypot(a, b)),
        offset=c,
        window_s=(float(t[start]), float(t[stop - 1])),
        explained=explained,
        residual_rms=float(np.sqrt(np.mean(resid**2))),
    )
