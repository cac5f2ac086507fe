"""Identification that works on any environment the schema allows (issue 14, part 2): the ring
after a tap is a damped sinusoid fitted by least squares, the spectrum only its start; a
window with no ring exits 1; c1 is the law's K_v; the summary's frequencies use the same
estimator and never report the DC bin."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from scipy import signal, stats
from typer.testing import CliRunner

from ddarm.cli.app import app
from ddarm.errors import IdentificationError
from ddarm.results.ringdown import fit_ring, spectral_peak_rad_s
from ddarm.run import loop
from ddarm.run.models import params_from_scenario, sampled_loop
from ddarm.scenario import load_scenario
from ddarm.studies.identify import IDENTIFY_NOTES, THESIS_TAP, identify_tap

K2 = 5e5  # the sensor slides' stiffness [N/m] (models/ddarm2.xml)


@pytest.mark.parametrize(
    ("omega", "sigma"), [(90.0, -11.3), (156.6, -20.0), (30.0, -1.0), (250.0, -30.0)]
)
def test_a_damped_sinusoid_is_recovered_through_noise(omega, sigma):
    """A synthetic ring sampled at 300 Hz with noise a fiftieth of its amplitude: ω within
    1 % and σ within 5 % (the fastest, 250 rad/s, has 7.5 samples a cycle and about 40 in
    its window of four decay times)."""
    rng = np.random.default_rng(3)
    t = np.arange(0, 0.8, 1 / 300)
    y = 5 * np.exp(sigma * t) * np.cos(omega * t + 0.7) + 20 + 0.1 * rng.normal(size=t.size)
    ring = fit_ring(t, y)
    assert ring is not None
    assert ring.omega_rad_s == pytest.approx(omega, rel=0.01)
    assert ring.sigma_per_s == pytest.approx(sigma, rel=0.05)


def test_no_ring_is_no_ring_and_never_the_dc_bin():
    """Noise, a ramp or a step have no ring: None; the spectral start never picks the DC
    bin of a signal with an offset."""
    rng = np.random.default_rng(0)
    t = np.arange(0, 1.0, 1 / 300)
    assert fit_ring(t, 20 + 0.1 * rng.normal(size=t.size)) is None
    assert fit_ring(t, np.linspace(0, 5, t.size)) is None
    assert fit_ring(t, np.where(t > 0.5, 1.0, 0.0)) is None
    w = spectral_peak_rad_s(t, 100 + np.cos(40 * t))
    assert w == pytest.approx(40, rel=0.02)


def _truth(log, t_tap: float, window_s: float = 0.8) -> tuple[float, float]:
    """The simulated ring itself, by methods independent of the fit, on the noise-free true
    force (not sampled, not held): low-passed at 2.5 times its spectral peak (a heavy surface
    adds a fast sensor mode above the ring), ω from the mean spacing of its zero crossings,
    σ from the slope of the log of its Hilbert envelope."""
    t, f = log.arrays["t_s"], log.arrays["force_true_N"]
    w = (t >= t_tap + 0.02) & (t < t_tap + 0.02 + window_s)
    tw, fw = t[w], f[w] - f[(t > t_tap - 0.3) & (t < t_tap - 0.02)].mean()
    peak = spectral_peak_rad_s(tw, fw)
    fs = 1.0 / float(t[1] - t[0])
    cut = min(2.5 * peak / (2 * math.pi), 0.45 * fs)
    fw = signal.sosfiltfilt(signal.butter(4, cut, fs=fs, output="sos"), fw)
    idx, _ = signal.find_peaks(np.abs(fw))
    idx = idx[np.abs(fw[idx]) > 0.05 * np.abs(fw).max()]
    s = np.sign(fw[idx[0] : idx[-1] + 1])
    cross = np.flatnonzero(np.diff(s) != 0) + idx[0]
    # the crossing instants by linear interpolation
    tc = tw[cross] - fw[cross] * (tw[cross + 1] - tw[cross]) / (fw[cross + 1] - fw[cross])
    omega = math.pi / float(np.mean(np.diff(tc)))
    # σ: the slope of the log of the analytic signal's envelope, away from the window's
    # edges and while the ring is well above the noise
    env = np.abs(signal.hilbert(fw))
    n = len(env)
    keep = np.zeros(n, dtype=bool)
    keep[n // 10 : n // 2] = True
    keep &= env > 0.05 * env.max()
    fit = stats.linregress(tw[keep], np.log(env[keep]))
    return omega, float(fit.slope)


# k3 with c3 keeping the soft mount's damping ratio, two K_v, two surface masses
MATRIX = list(itertools.product((5000.0, 13000.0, 40000.0, 100000.0), (10.0, 20.0), (0.04, 0.1)))


@pytest.mark.parametrize(("k3", "kv", "m_surface"), MATRIX)
def test_the_identification_matrix(k3, kv, m_surface):
    """Over k3 5000-100 000 N/m, K_v 10 and 20, surface 0.04 and 0.1 kg: ω within 2 % of the
    simulated ring and σ within 10 %; the push's stiffness within 10 % of the series
    stiffness k2 k3 / (k2 + k3); c1 is the law's K_v. m_A + m_B: eq. 2.53's uncorrected
    k_e / ω² is 7-20 % low (the loop's sampling stiffens the ring, and at stiff surfaces the
    two-mass ring is not k_e / (m_A + m_B)); corrected by the sampled-data loop it is within
    10 % of the plant's (most of what is left is k_e's own error, which it inherits)."""
    c3 = 26.3 * math.sqrt(k3 / 13000.0)
    sets = [
        f"plant.environment_params.stiffness_N_per_m={k3}",
        f"plant.environment_params.damping_Ns_per_m={c3}",
        f"plant.environment_params.mass_kg={m_surface}",
        f"controller.gains.kv_Ns_per_m={kv}",
    ]
    log = loop.run(loop.build(load_scenario("ch2_tap_test", sets)))
    ident = identify_tap(log, loop_model=sampled_loop("ch2_tap_test", sets))
    omega, sigma = _truth(log, 1.01)
    assert ident.omega_rad_s == pytest.approx(omega, rel=0.02)
    assert ident.sigma_per_s == pytest.approx(sigma, rel=0.10)
    series = K2 * k3 / (K2 + k3)
    assert ident.k_quasi_static_N_per_m == pytest.approx(series, rel=0.10)
    assert ident.c1_Ns_per_m == kv
    plant = params_from_scenario("ch2_tap_test", sets)
    total = plant.mA + plant.mB
    assert ident.mass_total_kg == pytest.approx(ident.k_quasi_static_N_per_m / ident.omega_rad_s**2)
    assert ident.mass_total_kg < 0.95 * total  # uncorrected: low, as the issue found
    assert ident.mass_total_corrected_kg == pytest.approx(total, rel=0.10)
    assert ident.mass_correction == pytest.approx(
        ident.mass_total_corrected_kg / ident.mass_total_kg
    )


def test_a_stiff_damped_surface_is_identified_where_the_spectrum_failed():
    """The issue's case: k3 = 40 000, c3 = 60. The tapered spectrum said 1.35 rad/s and
    19 515 kg with exit 0; the ring is at 156.6 rad/s."""
    r = CliRunner().invoke(
        app,
        ["identify", "ch2_tap_test", "--json",
         "--set", "plant.environment_params.stiffness_N_per_m=40000",
         "--set", "plant.environment_params.damping_Ns_per_m=60"],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    import json

    d = json.loads(r.stdout)
    assert d["omega_rad_s"] == pytest.approx(156.6, rel=0.01)
    assert -25 < d["sigma_per_s"] < -15
    assert 1.0 < d["mass_total_kg"] < 2.0
    assert d["mass_total_corrected_kg"] == pytest.approx(1.60, rel=0.10)  # the plant's m_A + m_B
    assert d["mass_correction"] > 1.0


def test_a_tap_with_no_ring_exits_1_with_the_reason(tmp_path, monkeypatch):
    """A tap on an arm so heavily damped that nothing rings: no number, exit 1."""
    sets = ["controller.gains.kv_Ns_per_m=900", "plant.environment_params.damping_Ns_per_m=3000"]
    log = loop.run(loop.build(load_scenario("ch2_tap_test", sets)))
    with pytest.raises(IdentificationError, match="no decaying ring"):
        identify_tap(log)
    monkeypatch.chdir(tmp_path)
    args = ["identify", "ch2_tap_test", *(a for s in sets for a in ("--set", s))]
    r = CliRunner().invoke(app, args)
    assert r.exit_code == 1 and "no decaying ring" in r.output


def test_summary_frequencies_use_the_ring_and_never_the_dc_bin():
    """``dominant_freq_rad_s`` of the flagship (no ring in its force error) is null, not the
    DC bin's 0.17 rad/s; the tap test's ``oscillation_freq_rad_s`` agrees with identify."""
    log = loop.run(loop.build(load_scenario("full_task", ["duration_s=3"])))
    assert log.metrics["dominant_freq_rad_s"] is None or log.metrics["dominant_freq_rad_s"] > 5
    tap = loop.run(loop.build(load_scenario("ch2_tap_test")))
    assert tap.metrics["oscillation_freq_rad_s"] == pytest.approx(
        identify_tap(tap).omega_rad_s, rel=0.05
    )


def test_the_identify_table_says_where_c_prime_differs_from_the_thesis(monkeypatch, tmp_path):
    """ddarm's C′ is negative where the thesis reports +66 (its convention takes the
    magnitude): the table's note says so on that row, and only there."""
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(app, ["identify", "ch2_tap_test"])
    assert r.exit_code == 0, r.output
    text = " ".join(r.output.split())
    assert "sign differs" in text and "C′ < 0" in text
    c_prime = json.loads(CliRunner().invoke(app, ["identify", "ch2_tap_test", "--json"]).stdout)
    assert c_prime["C_prime_Ns_per_m"] < 0 < THESIS_TAP["C_prime_Ns_per_m"]
    assert set(IDENTIFY_NOTES) == {"C_prime_Ns_per_m"}
