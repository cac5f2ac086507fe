"""Control laws: discretization, the explicit force law, impedance ≡ P, the supervisor."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from ddarm.control import ExplicitForceLaw, ImpedanceController, ImpedanceGains, Mode
from ddarm.control.controller import ReferenceSample
from ddarm.control.filters import DiscreteFilter
from ddarm.dynamics import ArmModel
from ddarm.run import loop
from ddarm.scenario import load_scenario
from ddarm.sensing import Observation


def test_discrete_filter_matches_scipy_lfilter(rng):
    """The per-tick filter equals scipy.signal.lfilter on the cont2discrete coefficients."""
    T = 1 / 300
    u = rng.normal(size=(200, 3))
    for num, den in (([20.0], [1.0, 20.0]), ([500.0], [1.0, 45.0, 0.0]), ([1.0], [1.0, 0.0])):
        f = DiscreteFilter(num, den, T)
        y = np.array([f.step(x) for x in u])
        b, a, _ = signal.cont2discrete((num, den), T, method="zoh")
        np.testing.assert_allclose(y, signal.lfilter(np.squeeze(b), a, u, axis=0), atol=1e-12)


def test_integral_of_a_constant_error_is_ramp():
    """K_fi ∫e: a constant 1 N error integrates at K_fi N/s; anti-windup holds the bound."""
    law = ExplicitForceLaw(0.0, 0.0, 15.0, 0.0, 1 / 300)
    fc, fm, v = np.full(3, 1.0), np.zeros(3), np.zeros(3)
    out = [law(fc, fm, v)[2] for _ in range(301)]
    assert abs(out[-1] - 15.0) < 1e-9  # ZOH: one sample late, exactly 1 s of integration
    capped = ExplicitForceLaw(0.0, 0.0, 15.0, 0.0, 1 / 300, anti_windup_N=5.0)
    assert max(capped(fc, fm, v)[2] for _ in range(600)) == pytest.approx(5.0)


def test_impedance_without_dynamics_is_proportional_control():
    """With x at the reference, eq. 6.5 equals eq. 6.1 with K_fp = Λ M⁻¹ − 1 (eq. 6.6)."""
    arm = ArmModel()
    q = arm.inverse_kinematics(np.array([0.4, 0.35, 0.30]))
    kin = arm.kinematics(q)
    r = 0.4
    ctrl = ImpedanceController(ImpedanceGains(mass_ratio=r, damping_Ns_per_m=0.0))
    n = np.array([0.0, 0.0, -1.0])
    f_m = np.array([0.0, 0.0, -13.0])
    obs = Observation(0.0, q, np.zeros(6), kin.x_tool_world_m, np.zeros(3), f_m, 0.0, kin)
    ref = ReferenceSample(
        0.0, 20.0, n, np.array([0, 0, 1.0]), kin.x_tool_world_m, np.zeros(3), np.zeros(3)
    )
    f = ctrl.compute(obs, ref).force_world_N[2]
    f_c = -20.0
    assert f == pytest.approx(f_c + (r - 1.0) * (f_c - f_m[2]))


def test_supervisor_switches_and_logs(tmp_path):
    """Position → impact at > 2 N, blend after 0.15 s, force after 0.3 s; every switch
    has its time and force in the summary, and the mode array follows them."""
    log = loop.run(loop.build(load_scenario("ch6_fig6_13_impact_transition")))
    sw = log.switches
    assert [s["to"] for s in sw] == ["impact", "blend", "force"]
    assert sw[0]["force_N"] > 2.0
    assert sw[1]["t_s"] - sw[0]["t_s"] == pytest.approx(0.15, abs=1 / 300 + 1e-9)
    assert sw[2]["t_s"] - sw[0]["t_s"] == pytest.approx(0.30, abs=1 / 300 + 1e-9)
    mode, t = log.arrays["mode"], log.arrays["t_s"]
    assert mode[t < sw[0]["t_s"] - 0.01].max() == Mode.POSITION
    assert set(mode[(t > sw[0]["t_s"] + 0.01) & (t < sw[1]["t_s"] - 0.01)]) == {Mode.IMPACT}
    assert mode[-1] == Mode.FORCE
    assert log.summary()["switches"] == sw


def test_supervisor_goes_back_to_position_below_1_N():
    """Bidirectional switching returns to position control when the force drops below 1 N."""
    rs = load_scenario(
        "ch6_fig6_10_integral_impact", ["controller.gains.bidirectional=true", "duration_s=1.0"]
    )
    log = loop.run(loop.build(rs))
    back = [s for s in log.switches if s["to"] == "position"]
    assert back and all(s["force_N"] < 1.0 for s in back)


def test_torque_is_continuous_at_switches():
    """At each switch tick the torques of the joints the law change does not touch (1, 2 and
    the wrist) move no more than in the ticks around it; the force axis changes law and the
    transition's blend starts and ends where the neighbouring laws are."""
    log = loop.run(loop.build(load_scenario("ch6_fig6_13_impact_transition")))
    tau, t = log.arrays["tau_Nm"], log.arrays["t_s"]
    dtau = np.abs(np.diff(tau, axis=0))
    f_cmd = log.arrays["force_cmd_world_N"][:, 2]
    for s in log.switches:
        k = round(s["t_s"] * 300)
        around = np.r_[dtau[k - 10 : k - 1], dtau[k + 1 : k + 10]]
        untouched = [0, 1, 3, 4, 5]
        assert np.all(dtau[k - 1, untouched] <= around[:, untouched].max(axis=0) + 1e-6)
        if s["to"] in ("blend", "force"):  # blend ends: the law is continuous
            jumps = np.abs(np.diff(f_cmd[k - 10 : k + 10]))
            assert abs(f_cmd[k] - f_cmd[k - 1]) <= jumps.max() + 1e-9
    assert t[-1] > 2.9


def test_force_axes_select_any_subset():
    """With axes "xz" the force law acts along x and z and position control holds y."""
    rs = load_scenario(
        "press_soft",
        ['reference.force.axes="xz"', 'controller.preset="integral"', "duration_s=1.0"],
    )
    sim = loop.build(rs)
    ref = sim.references.at(0.5)
    np.testing.assert_array_equal(ref.force_axes, [1.0, 0.0, 1.0])
    log = loop.run(sim)
    a = log.arrays
    # z tracks 20 N; x has no commanded force and no surface: the integral law holds f_x ≈ 0
    assert abs(a["force_meas_N"][-30:].mean() - 20.0) < 0.5
    assert abs(a["force_meas_world_N"][-30:, 0].mean()) < 0.5
    assert np.abs(a["x_tool_world_m"][:, 1] - a["x_ref_world_m"][:, 1]).max() < 1e-3


def test_axes_must_include_the_direction():
    """A selection that leaves out the force direction's axis is rejected."""
    from ddarm.errors import ScenarioError

    with pytest.raises(ScenarioError, match="must include"):
        load_scenario("press_soft", ['reference.force.axes="xy"'])


def test_resolved_acceleration_follows_the_line():
    """Position control with dynamics compensation (eq. 4.22) tracks the path within 5 mm."""
    rs = load_scenario("position_path", ['controller.preset="position_dynamics"', "duration_s=5"])
    log = loop.run(loop.build(rs))
    e = np.linalg.norm(log.arrays["x_ref_world_m"] - log.arrays["x_tool_world_m"], axis=1)
    assert log.ok and e.max() < 0.005 and e[-30:].max() < 1e-3


def test_open_loop_force_acts_on_the_reference_axes():
    """open_loop_force is the explicit force law with K_fp = K_fi = 0 on reference.force.axes:
    with axes "xz" the x axis gets K_ff f_c n_x − K_v ẋ_x = −K_v ẋ_x, not the position PD."""
    push = 'disturbances=[{body="tool", start_s=0.05, duration_s=0.05, force_N=[5.0, 0.0, 0.0]}]'
    both = loop.run(
        loop.build(
            load_scenario("press_soft", ["duration_s=0.3", push, 'reference.force.axes="xz"'])
        )
    )
    z_only = loop.run(loop.build(load_scenario("press_soft", ["duration_s=0.3", push])))
    assert np.abs(both.arrays["xd_tool_meas_world_m_s"][:, 0]).max() > 1e-3  # x moves
    kv = 10.0
    for log, force_x in ((both, True), (z_only, False)):
        f_x = log.arrays["force_cmd_world_N"][:, 0]
        damping_x = -kv * log.arrays["xd_tool_meas_world_m_s"][:, 0]
        assert np.allclose(f_x, damping_x, rtol=0, atol=1e-12) == force_x
