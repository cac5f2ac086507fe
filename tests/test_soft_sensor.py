"""A soft sensor and PD force control (issue 16, part 3): the law ``pd`` (eq. 3.4, the
derivative by differencing), the sampled-data model's PD laws, read off their controllers,
and the claim's pieces. The claim itself is tests/reproductions/test_ch8_beyond.py."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ddarm.control.pd import PDForceController, PDGains
from ddarm.control.pd_filtered import PDFilteredForceController, PDFilteredGains
from ddarm.run import loop
from ddarm.run.models import sampled_loop
from ddarm.scenario import load_scenario
from ddarm.sensing import Observation

T = 1 / 300


def _obs(f_m: float, xd: float = 0.0) -> Observation:
    z = np.zeros(3)
    return Observation(0.0, np.zeros(6), np.zeros(6), z, np.array([0.0, 0.0, xd]),
                       np.array([0.0, 0.0, f_m]), 0.0, None)  # type: ignore[arg-type]  # fmt: skip


def test_pd_differences_the_error_over_one_period():
    """f = f_c + K_fp e + K_fd (e_k − e_{k−1}) / T − K_v ẋ: the first tick has no derivative,
    the second's is the errors' difference over T; a reset forgets the last error."""
    c = PDForceController(PDGains(k_fp=2.0, k_fd=0.01, kv_Ns_per_m=10.0), T)
    f_c = np.array([0.0, 0.0, 20.0])
    first = c.force_command(_obs(15.0, 0.01), None, f_c)[2]  # type: ignore[arg-type]
    assert first == pytest.approx(20.0 + 2.0 * 5.0 - 10.0 * 0.01)
    second = c.force_command(_obs(17.0), None, f_c)[2]  # type: ignore[arg-type]
    assert second == pytest.approx(20.0 + 2.0 * 3.0 + 0.01 * (3.0 - 5.0) / T)
    c.reset()
    assert c.previous_error_N is None
    assert c.force_command(_obs(17.0), None, f_c)[2] == pytest.approx(26.0)  # type: ignore[arg-type]


def test_pd_gains_are_checked():
    with pytest.raises(ValueError, match="k_fd"):
        PDGains(k_fd=-0.01)


@pytest.mark.parametrize("law", ["pd", "pd_filtered"])
def test_the_models_pd_law_is_its_controllers_tick_for_tick(law):
    """The model's PD tick (read off the controller's own force_command) against the
    controller run on 200 ticks of random samples and velocities: the same commands."""
    if law == "pd":
        ctrl = PDForceController(PDGains(k_fp=1.5, k_fd=0.02), T)
    else:
        ctrl = PDFilteredForceController(PDFilteredGains(k_fp=1.5, k_fd=0.02), T)
    m = replace(sampled_loop("ch8_soft_sensor"), k_fd_s=0.02, filter_a_rad_s=10.0)
    d = m.law(law, 1.5)
    rng = np.random.default_rng(3)
    h, v = rng.normal(0, 20, 200), rng.normal(0, 0.05, 200)
    z = np.zeros(1)
    for k in range(200):
        obs = Observation(0.0, np.zeros(6), np.zeros(6), np.zeros(3), np.array([v[k], 0, 0]),
                          np.array([h[k], 0, 0]), 0.0, None)  # type: ignore[arg-type]  # fmt: skip
        theirs = ctrl.force_command(obs, None, np.zeros(3))[0]  # type: ignore[arg-type]
        ours = d.meas * h[k] + d.vel * v[k] + d.out @ z
        z = d.state @ z + d.inp * h[k]
        if law == "pd" and k == 0:
            continue  # the controller's first tick has no last error; the model's state is 0
        assert ours == pytest.approx(theirs, rel=1e-10, abs=1e-9)


def test_pd_without_a_derivative_is_p():
    """K_fd = 0 leaves P: the same limit to the bisection's tolerance; a derivative raises
    it on the stock sensor."""
    m = sampled_loop("ch8_soft_sensor", ["plant.sensor_stiffness_N_per_m=5e5"])
    p = m.stability_limit_gain("proportional")
    assert replace(m, k_fd_s=0.0).stability_limit_gain("pd") == pytest.approx(p, rel=1e-8)
    assert (replace(m, k_fd_s=0.01).stability_limit_gain("pd") or 0.0) > 2 * (p or 0.0)


def test_the_soft_scenario_reads_its_cover_and_its_derivative_gain():
    """The scenario's cover is on the plant and in the model; its K_fd is the model's."""
    rs = load_scenario("ch8_soft_sensor")
    sim = loop.build(rs)
    assert sim.plant.layout.sensor_stiffness_N_per_m == 2e4
    m = sampled_loop("ch8_soft_sensor")
    assert m.plant.k2 == 2e4 and m.k_fd_s == rs.gains.k_fd == 0.005
