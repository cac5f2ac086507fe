"""The camera of the moving obstacles (thesis §8.3) and its two estimators: frame times and
delivery, the noise's statistics, the dropout rate and its bursts, the held frame's lag and the
constant-velocity Kalman predictor's error on a constant-velocity target, checked against
closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import solve_discrete_are, solve_discrete_lyapunov

from ddarm.sensing.camera import Camera, CameraParams
from ddarm.sensing.obstacle_estimate import (
    ConstantVelocityKalman,
    HeldFrame,
    KalmanParams,
    process_covariance,
    transition,
)

TICK_S = 1.0 / 300.0  # the control loop's period
V_M_S = np.array([0.4, -0.1, 0.0])  # a constant-velocity target
X0_M = np.array([0.3, 0.2, 0.36])


def target(t_s: float) -> np.ndarray:
    return X0_M + V_M_S * t_s


def frames_of(params: CameraParams, duration_s: float, seed: int = 3) -> list:
    """Every frame delivered within ``duration_s``, asked for at each 300 Hz tick."""
    cam = Camera(params, target, seed)
    out = []
    for k in range(round(duration_s / TICK_S)):
        out += cam.delivered_until(k * TICK_S)
    return out


def errors(estimator, params: CameraParams, n_ticks: int, seed: int = 3) -> np.ndarray:
    """The estimate's error (n_ticks, 3) [m] at each tick, the camera feeding it."""
    cam = Camera(params, target, seed)
    out = np.empty((n_ticks, 3))
    for k in range(n_ticks):
        t = k * TICK_S
        for f in cam.delivered_until(t):
            estimator.update(f)
        out[k] = estimator.estimate(t) - target(t)
    return out


def test_frames_are_taken_at_the_rate_and_delivered_after_the_latency():
    """Frame j is taken at j/30 s, measures the target then, and is first handed over at the
    first 300 Hz tick at or after j/30 + 0.05 s, i.e. tick 10 j + 15, in order."""
    cam = Camera(CameraParams(noise_m=0.0), target, seed=1)
    for k in range(300):
        got = cam.delivered_until(k * TICK_S)
        due = [j for j in range(40) if 10 * j + 15 == k]
        assert [f.index for f in got] == due
        for f in got:
            assert f.captured_s == pytest.approx(f.index / 30.0, abs=1e-15)
            np.testing.assert_allclose(f.centre_world_m, target(f.captured_s), atol=1e-15)
    assert cam.taken == 29 and cam.lost == 0  # frames 0..28 are due by t = 299/300 s


def test_the_noise_is_gaussian_per_axis_with_the_given_deviation_and_reproducible():
    """σ = 2 mm per axis: 30 000 frames' errors have mean 0 (within 4 σ/√N) and standard
    deviation 2 mm (within 1.5 %: its standard error is σ/√(2N), 0.4 % per axis), the axes
    uncorrelated (|ρ| < 4/√N); the same seed gives the same frames, another seed others."""
    params = CameraParams(noise_m=0.002, latency_s=0.0)
    cam = Camera(params, target, seed=11)
    frames = cam.delivered_until(999.99)
    n = len(frames)
    assert n == 30000
    e = np.array([f.centre_world_m - target(f.captured_s) for f in frames])
    assert np.all(np.abs(e.mean(axis=0)) < 4 * 0.002 / math.sqrt(n))
    np.testing.assert_allclose(e.std(axis=0), 0.002, rtol=0.015)
    rho = np.corrcoef(e.T)
    assert np.all(np.abs(rho[np.triu_indices(3, 1)]) < 4 / math.sqrt(n))
    again = Camera(params, target, seed=11).delivered_until(1.0)
    np.testing.assert_array_equal(again[5].centre_world_m, frames[5].centre_world_m)
    other = Camera(params, target, seed=12).delivered_until(1.0)
    assert not np.array_equal(other[5].centre_world_m, frames[5].centre_world_m)


def test_independent_dropouts_lose_the_given_share():
    """p = 0.3, frames lost independently: the lost share of 60 000 frames is 0.3 within 4
    standard errors √(p (1 − p) / N) = 0.0019 each, and one loss says nothing of the next
    (lag-1 correlation |ρ| < 4/√N); a kept frame has the noise it has without dropouts."""
    p = 0.3
    lossy = CameraParams(noise_m=0.002, latency_s=0.0, dropout_p=p)
    cam = Camera(lossy, target, seed=5)
    kept = cam.delivered_until(1999.99)
    n = cam.taken
    assert n == 60000
    lost = np.ones(n, dtype=bool)
    lost[[f.index for f in kept]] = False
    assert abs(lost.mean() - p) < 4 * math.sqrt(p * (1 - p) / n)
    assert cam.lost == lost.sum()
    assert abs(np.corrcoef(lost[:-1], lost[1:])[0, 1]) < 4 / math.sqrt(n)
    whole = Camera(CameraParams(noise_m=0.002, latency_s=0.0), target, seed=5)
    by_index = {f.index: f for f in whole.delivered_until(10.0)}
    for f in kept[:100]:
        np.testing.assert_array_equal(f.centre_world_m, by_index[f.index].centre_world_m)


def test_dropout_bursts_have_the_share_and_the_mean_length():
    """p = 0.3 in bursts of mean length L = 5 frames (the two-state chain): the lost share
    of 60 000 frames is 0.3 within 0.02 (4 standard errors of a chain whose lag-1
    correlation ρ = 1 − 1/(L (1 − p)) = 0.71 inflates the variance (1 + ρ)/(1 − ρ) = 6
    times), and the bursts' mean length is 5 within 6 % (4 standard errors of a geometric
    length, √(L (L − 1)) / √(about 3600 bursts))."""
    p, L = 0.3, 5.0
    cam = Camera(CameraParams(latency_s=0.0, dropout_p=p, dropout_burst_frames=L), target, 9)
    kept = cam.delivered_until(1999.99)
    lost = np.ones(cam.taken, dtype=bool)
    lost[[f.index for f in kept]] = False
    assert abs(lost.mean() - p) < 0.02
    edges = np.diff(np.concatenate([[0], lost.astype(int), [0]]))
    lengths = np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)
    assert abs(lengths.mean() - L) < 0.06 * L


@pytest.mark.parametrize(
    ("params", "message"),
    [
        ({"rate_hz": 0.0}, "rate_hz"),
        ({"latency_s": -0.01}, "latency_s"),
        ({"noise_m": float("nan")}, "noise_m"),
        ({"dropout_p": 1.0}, "dropout_p"),
        ({"dropout_burst_frames": 0.5}, "dropout_burst_frames"),
        ({"dropout_p": 0.9, "dropout_burst_frames": 2.0}, "at least p / \\(1 - p\\) = 9"),
    ],
)
def test_bad_camera_parameters_are_refused_naming_them(params, message):
    """Each parameter out of its physical range raises ValueError naming it."""
    with pytest.raises(ValueError, match=message):
        CameraParams(**params)


def test_the_held_frame_lags_by_the_speed_times_latency_and_age():
    """Noise-free, the held frame's error at every tick after the first frame is exactly
    −v (latency + age), the age being the tick's time since the frame's delivery: on average
    over a frame's ten ticks −v (0.05 + 4.5/300) s."""
    params = CameraParams(noise_m=0.0)
    e = errors(HeldFrame(target(0.0)), params, 3000)
    k = np.arange(15, 3000)  # from the first delivery (tick 15)
    age = ((k - 15) % 10) * TICK_S
    expected = -np.outer(params.latency_s + age, V_M_S)
    np.testing.assert_allclose(e[15:], expected, atol=1e-12)
    np.testing.assert_allclose(e[15:2995].mean(axis=0), -V_M_S * (0.05 + 4.5 / 300), atol=1e-12)


def test_the_kalman_predictor_is_exact_on_a_noise_free_constant_velocity_target():
    """With no noise the constant-velocity model is the target's own: each frame's position
    is exact, and the velocity's error shrinks by a constant factor per frame (the steady
    gain's), so after a second (30 frames) the predictor's centre at every tick's time is
    the target's to 1e-9 m, latency and age compensated; then to rounding."""
    kalman = ConstantVelocityKalman(KalmanParams(3.0, 0.0), target(0.0))
    e = np.abs(errors(kalman, CameraParams(noise_m=0.0), 900)).max(axis=1)
    assert e[300:].max() < 1e-9
    assert e[600:].max() < 1e-13


def test_the_kalman_predictors_steady_state_error_against_the_held_frames_lag():
    """σ = 2 mm, q = 3 m²/s³, a target at 0.41 m/s: the predictor's error at the ticks has
    mean 0 and the RMS of the closed form, while the held frame lags by v (L + 4.5/300).

    The closed form: the filter's steady gain K from the discrete Riccati equation of its
    model; its actual error e at each frame (the target has no acceleration) obeys
    e⁺ = (I − K H) F e + K σ n, whose covariance E solves the Lyapunov equation
    E = A E Aᵀ + σ² K Kᵀ, A = (I − K H) F; at a tick τ after the frame was taken the error's
    variance is [1 τ] E [1 τ]ᵀ, averaged over the ten ticks' τ = L + a/300 (7.4 mm: the
    velocity's noise times the 50-83 ms lead, 3.7 σ). A's poles are at |0.2|, so the errors
    of 6000 frames are about 6000 independent ones: the RMS is within 5 % (its relative
    standard error is 1/√(2 · 6000) = 0.9 %) and the mean within 4 σ_RMS/√6000 of 0."""
    sigma, q = 0.002, 3.0
    params = CameraParams(noise_m=sigma)
    T, L = params.period_s, params.latency_s
    F, H = transition(T), np.array([[1.0, 0.0]])
    P_prior = solve_discrete_are(F.T, H.T, process_covariance(q, T), np.array([[sigma**2]]))
    K = P_prior @ H.T / (H @ P_prior @ H.T + sigma**2)  # (2, 1)
    A = (np.eye(2) - K @ H) @ F
    E = solve_discrete_lyapunov(A, sigma**2 * (K @ K.T))
    leads = L + np.arange(10) * TICK_S
    rms = math.sqrt(np.mean([[1.0, tau] @ E @ [1.0, tau] for tau in leads]))

    n = 60300
    kalman = errors(ConstantVelocityKalman(KalmanParams(q, sigma), target(0.0)), params, n)
    steady = kalman[300:]  # after a second: the start forgotten
    got = np.sqrt(np.mean(steady**2, axis=0))
    np.testing.assert_allclose(got, rms, rtol=0.05)
    assert np.all(np.abs(steady.mean(axis=0)) < 4 * rms / math.sqrt(6000))

    held = errors(HeldFrame(target(0.0)), params, n)[305:60295]  # 5999 whole frames
    lag = -V_M_S * (L + 4.5 / 300)
    np.testing.assert_allclose(held.mean(axis=0), lag, atol=4 * sigma / math.sqrt(6000))
    assert np.all(np.abs(steady.mean(axis=0)) < 0.05 * np.abs(lag[0]))  # the lag compensated
