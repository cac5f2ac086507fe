"""The loop's compiled kernels (numba) against the plain numpy definitions they replace.

The resolver, velocity, force-sample and PD arithmetic are elementwise, so the kernels must
give the same bits; the sums of products (J_v q̇, R·f, J_vᵀ f, the projections) may round in
another order, so those agree to a few ulp of the terms: 1e-12 relative to the largest term.
"""

from __future__ import annotations

import numpy as np
import pytest

from ddarm.control.filters import DiscreteFilter
from ddarm.control.hybrid import explicit_force, select_axes
from ddarm.control.position import PositionGains, PositionLaw, pd_law
from ddarm.plant.actuation import CLAMPED, WITHIN_LIMITS, command_torque
from ddarm.sensing import AveragedVelocity, Resolvers
from ddarm.sensing.force_sensor import hold_sample
from ddarm.sensing.tick import read_tool


def joint_torque(
    tau_joint_Nm: np.ndarray,
    gravity_Nm: np.ndarray,
    force_world_N: np.ndarray,
    J_tool_world: np.ndarray,
) -> np.ndarray:
    """The plain numpy definition of command_torque's torque before clamping (6,):
    τ = τ_joint + g, plus J_vᵀ f on joints 1-3."""
    tau = tau_joint_Nm + gravity_Nm
    tau[:3] += force_world_N.dot(J_tool_world[:3, :3])
    return tau


SPANS = np.array([2 * np.pi] * 2 + [0.4] + [2 * np.pi] * 3)


def test_resolver_and_velocity_kernels_equal_their_definitions(rng):
    """Each sensor's own kernel against its numpy definition: quantized readings and eq. 6.11
    velocities, bit for bit, over a random walk that also lands exactly on half steps (where
    rint rounds to even); the resolvers report whether a reading changed."""
    res = Resolvers(SPANS, bits=16)
    ref_vel = AveragedVelocity((5, 5, 5, 3, 3, 3), 1 / 300)
    kern_vel = AveragedVelocity((5, 5, 5, 3, 3, 3), 1 / 300)
    q0 = rng.uniform(-1, 1, 6)
    ref_vel.reset(res.read(q0))
    kern_vel.reset(res.reset(q0))
    n = 400
    walk = q0 + np.cumsum(rng.normal(0, 1e-3, (n, 6)), axis=0)
    walk[::7] = (np.round(walk[::7] / res.resolution) + 0.5) * res.resolution  # ties
    walk[100:110] = walk[99]  # a still arm: unchanged readings
    q_true = np.zeros(6)
    q_out, qd_out = np.zeros((n, 6)), np.zeros((n, 6))
    res.bind(q_true, q_out)
    kern_vel.bind(q_out, qd_out)
    prev = res.read(q0)
    unchanged = 0
    for k, q in enumerate(walk):
        q_true[:] = q
        changed = res.tick(k)
        kern_vel.tick(k)
        expected = res.read(q)
        np.testing.assert_array_equal(q_out[k], expected)
        np.testing.assert_array_equal(qd_out[k], ref_vel.update(expected))
        assert changed == bool(np.any(expected != prev))
        unchanged += not changed
        prev = expected
    assert unchanged >= 10  # the still stretch was reported unchanged
    assert np.abs(qd_out).max() > 0.1  # the walk moves: the comparison is not of zeros


def test_read_tool_equals_pose_velocity_and_rotated_force(arm_model, rng):
    """x = H[:3, 3], ẋ = J_v q̇, f = R·held + weight and g copied, at random configurations."""
    n = 50
    outs = [np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 6))]
    weight = np.array([0.0, 0.0, -0.981])
    for k in range(n):
        q = rng.uniform(-2, 2, 6)
        qd, held = rng.normal(0, 1, 6), rng.normal(0, 20, 3)
        J, g, H = arm_model.evaluate(q)
        read_tool(H, J, qd, held, weight, g, k, *outs)
        np.testing.assert_array_equal(outs[0][k], H[:3, 3])
        np.testing.assert_allclose(outs[1][k], J[:3] @ qd, rtol=0, atol=1e-12 * np.abs(J).max())
        np.testing.assert_allclose(outs[2][k], H[:3, :3] @ held + weight, rtol=0, atol=1e-12 * 60)
        np.testing.assert_array_equal(outs[3][k], g)


def test_hold_sample_is_minus_k_deflection_plus_noise(rng):
    """held = −k_s · deflection + noise, bit for bit, in place."""
    held = np.zeros(3)
    for _ in range(100):
        d, noise = rng.normal(0, 1e-4, 3), rng.normal(0, 0.1, 3)
        hold_sample(d, -5e5, noise, held)
        np.testing.assert_array_equal(held, -5e5 * d + noise)


def _torque_case(rng, scale: float):
    return (
        rng.normal(0, scale, 6),
        rng.normal(0, scale, 6),
        rng.normal(0, scale, 3),
        rng.normal(0, 1, (6, 6)),
    )


def test_command_torque_maps_clamps_and_records(rng):
    """τ = τ_j + g + J_vᵀ f on joints 1-3, clamped to the limits, written to ctrl and to row k;
    the status says whether a clamp happened."""
    limit = np.array([200.0, 100.0, 150.0, 20.0, 20.0, 20.0])
    ctrl, tau_rec, f_rec = np.zeros(6), np.zeros((4, 6)), np.zeros((4, 3))
    seen = set()
    for _ in range(300):
        tau_j, g, f, J = _torque_case(rng, rng.choice([1.0, 100.0]))
        k = int(rng.integers(4))
        status = command_torque(tau_j, g, f, J, limit, 3, ctrl, k, tau_rec, f_rec)
        expected = joint_torque(tau_j, g, f, J)
        clamped = np.clip(expected, -limit, limit)
        np.testing.assert_allclose(tau_rec[k], clamped, rtol=0, atol=1e-12 * 1e3)
        np.testing.assert_array_equal(ctrl, tau_rec[k])
        np.testing.assert_array_equal(f_rec[k], f)
        assert status == (CLAMPED if np.any(np.abs(expected) > limit) else WITHIN_LIMITS)
        seen.add(status)
    assert seen == {CLAMPED, WITHIN_LIMITS}


@pytest.mark.parametrize("joint", [0, 2, 4])
def test_command_torque_refuses_non_finite_torque(rng, joint):
    """A NaN torque writes nothing and reports −1 − j for the first bad joint."""
    tau_j, g, f, J = _torque_case(rng, 1.0)
    tau_j[joint] = np.nan
    ctrl, tau_rec, f_rec = np.full(6, 7.0), np.zeros((1, 6)), np.zeros((1, 3))
    status = command_torque(tau_j, g, f, J, np.full(6, 1e3), 3, ctrl, 0, tau_rec, f_rec)
    assert status == -1 - joint
    np.testing.assert_array_equal(ctrl, np.full(6, 7.0))
    f[1] = np.inf  # through J_vᵀ f: the first of joints 1-3 with a non-zero J entry
    tau_j[joint] = 0.0
    assert command_torque(tau_j, g, f, J, np.full(6, 1e3), 3, ctrl, 0, tau_rec, f_rec) == -1


def test_pd_law_equals_its_formula(rng):
    """f = K_p (x_d − x) + K_d (ẋ_d − ẋ), τ = K_w q_w,d − K_w q − D_w q̇, bit for bit."""
    gains = PositionGains((2000.0, 1500.0, 900.0), (80.0, 60.0, 40.0), (50.0, 40.0, 30.0))
    law = PositionLaw(gains)
    G = law.gains
    kp, kd, kw, dw = G[0, :3], G[1, :3], G[2], G[3]
    np.testing.assert_array_equal(kp, gains.kp_N_per_m)
    np.testing.assert_array_equal(kw[3:], gains.wrist_kp_Nm_per_rad)
    for _ in range(100):
        x_ref, x, xd_ref, xd = (rng.normal(0, 0.5, 3) for _ in range(4))
        q, qd, kw_qw = rng.normal(0, 1, 6), rng.normal(0, 1, 6), rng.normal(0, 10, 6)
        f, tau = np.empty(3), np.empty(6)
        pd_law(G, kw_qw, x_ref, x, xd_ref, xd, q, qd, f, tau)
        np.testing.assert_array_equal(f, kp * (x_ref - x) + kd * (xd_ref - xd))
        np.testing.assert_array_equal(tau, kw_qw - kw * q - dw * qd)


def test_select_axes_is_the_selection_matrix(rng):
    """f = (I − S) f_pos + S f_force with S = diag(mask), for every mask of the three axes."""
    for bits in range(8):
        mask = np.array([(bits >> i) & 1 for i in range(3)], dtype=float)
        S = np.diag(mask)
        f_pos, f_force, f = rng.normal(0, 10, 3), rng.normal(0, 10, 3), np.empty(3)
        select_axes(mask, f_pos, f_force, f)
        np.testing.assert_allclose(f, (np.eye(3) - S) @ f_pos + S @ f_force, rtol=0, atol=1e-12)


def test_explicit_force_equals_eqs_3_1_to_3_3(rng):
    """K_ff f_c + K_fp e + K_fi ∫e − K_v ẋ (eqs. 3.1-3.3) against a numpy integration of e with
    the same ZOH integrator (one sample late), with and without anti-windup."""
    T = 1 / 300
    for limit in (np.inf, 0.05):
        filt = DiscreteFilter([1.0], [1.0, 0.0], T)
        integral = np.zeros(3)
        z_ref, y_ref = np.zeros(3), np.zeros(3)
        for _ in range(200):
            f_c, f_m, xd = rng.normal(20, 5, 3), rng.normal(18, 5, 3), rng.normal(0, 0.1, 3)
            f = np.empty(3)
            explicit_force(
                1.0, 0.5, 15.0, 10.0, f_c, f_m, xd, filt.b, filt.a, filt.state, integral, limit, f
            )
            e = f_c - f_m
            y_ref = np.clip(z_ref, -limit, limit)  # y[k] = z[k-1]: ZOH of 1/s
            z_ref = np.clip(z_ref + T * e, -limit, limit)
            np.testing.assert_allclose(integral, y_ref, rtol=0, atol=1e-12)
            expected = 1.0 * f_c + 0.5 * e + 15.0 * y_ref - 10.0 * xd
            np.testing.assert_allclose(f, expected, rtol=0, atol=1e-10)
        if limit < np.inf:
            assert np.abs(integral).max() == pytest.approx(limit)  # the bound was reached


def test_explicit_hybrid_is_the_three_calls_bit_for_bit(rng):
    """An explicit force controller's fused tick (explicit_hybrid) gives the bits of
    pd_law, f_c = f_c n, explicit_force and select_axes called one after the other, integral
    state included."""
    from ddarm.control.hybrid import explicit_hybrid

    law = PositionLaw(PositionGains())
    T = 1 / 300
    fused, apart = DiscreteFilter([1.0], [1.0, 0.0], T), DiscreteFilter([1.0], [1.0, 0.0], T)
    int_fused, int_apart = np.zeros(3), np.zeros(3)
    kw_qw = rng.normal(0, 1, 6)
    for k in range(100):
        x_ref, x, xd_ref, xd = (rng.normal(0, 0.1, 3) for _ in range(4))
        q, qd, f_m = rng.normal(0, 1, 6), rng.normal(0, 1, 6), rng.normal(18, 5, 3)
        mask = np.array([0.0, 1.0, 1.0]) if k % 2 else np.array([0.0, 0.0, 1.0])
        n, force_N = np.array([0.0, 0.0, -1.0]), 20.0 + k
        args = (1.0, -0.3, 15.0, 10.0)
        f, tau = np.empty(3), np.empty(6)
        explicit_hybrid(
            law.gains, kw_qw, x_ref, x, xd_ref, xd, q, qd, mask, force_N, n, *args, f_m,
            fused.b, fused.a, fused.state, int_fused, 0.5, f, tau,
        )  # fmt: skip
        f_pos, tau_ref, f_force, f_ref = np.empty(3), np.empty(6), np.empty(3), np.empty(3)
        pd_law(law.gains, kw_qw, x_ref, x, xd_ref, xd, q, qd, f_pos, tau_ref)
        explicit_force(
            *args, force_N * n, f_m, xd, apart.b, apart.a, apart.state, int_apart, 0.5, f_force
        )
        select_axes(mask, f_pos, f_force, f_ref)
        np.testing.assert_array_equal(f, f_ref)
        np.testing.assert_array_equal(tau, tau_ref)
        np.testing.assert_array_equal(int_fused, int_apart)
