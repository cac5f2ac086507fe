"""§8.3's open questions on the simulated arm: each test asserts one claim of
``ddarm.reproduce.ch8``, and what it found."""

from __future__ import annotations

import pytest

from ddarm.reproduce import ch8


@pytest.mark.slow
def test_soft_sensor_limits_are_bracketed_by_simulation():
    """Every law's sampled-data limit on every sensor is bracketed by the simulated hold:
    stable at 0.8 times it, not at 1.25 times it."""
    c = ch8.soft_sensor_pd()
    assert c.passed, f"{c.figure} {c.claim}: simulated {c.simulated}"


@pytest.mark.slow
def test_the_answer_pd_gains_little_on_a_cover():
    """The answer found (see docs/theory and the issue's note): the differenced derivative
    raises P's limit more than fivefold on the stock sensor and by under a third on either
    cover: a derivative of k2 (x_A − x_B) damps across the sensor with K_fd k2, which on a
    cover is small beside the sensor's own c2 (1000 against 3651 N·s/m at K_fd 0.05 s on
    2e4). The covers raise P's and I's own limits instead. Were the answer to turn, the
    assertion says what was obtained."""
    table = ch8.soft_sensor_table()
    gains = {s: ch8.derivative_gain(table, s) for s, _ in ch8.SENSORS}
    assert gains["stock"] > 5.0, gains
    assert gains["5e4"] < 1.33 and gains["2e4"] < 1.33, gains
    # the covers' best derivative is inside the noise budget (their limit falls past it);
    # the stock sensor's is not: its noise-free limit keeps rising, to 45 at K_fd = 0.2 s
    for s, k2 in ch8.SENSORS:
        past = ch8.beyond_budget(k2)[0.1]
        assert (past > table[s]["pd"].limit) == (s == "stock"), (s, past, table[s]["pd"].limit)
    p = [table[s]["proportional"].limit for s, _ in ch8.SENSORS]
    i = [table[s]["integral"].limit for s, _ in ch8.SENSORS]
    assert p == sorted(p) and i[1] > 3 * i[0] and i[2] > 3 * i[0], (p, i)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["adaptive_stiffening", "adaptive_softening"])
def test_adaptive_claims(name):
    """Online identification and gain scheduling on a changing surface (see each claim's
    docstring): the adaptive law stays in contact with its holds within 0.05 N and its K_fi
    near half the model's limit at the true stiffness; the fixed gain does what it does."""
    _, fn = ch8.CLAIMS[name]
    c = fn()
    assert c.passed, f"{c.figure} {c.claim}: simulated {c.simulated}"


@pytest.mark.slow
def test_the_fixed_gain_on_a_stiffening_surface_is_relieved_not_rung():
    """What the issue expected of K_fi = 25 as the surface stiffens (to ring or go unstable)
    is not what happens: the model's ring at K_fi = 25 decays at 2.4/s on 13 000 N/m and at
    19/s on 100 000, and the run's ring after the change is under 0.1 N RMS. Integral
    control's limit rises with k3 on this plant (29.8 → 150, §6.5)."""
    before = ch8.ring_decay_per_s(ch8.STIFFENING, 13000.0, 25.0)
    after = ch8.ring_decay_per_s(ch8.STIFFENING, 1e5, 25.0)
    assert before < 0 and after < 5 * before, (before, after)
    run, _ = ch8.adaptive_run(ch8.STIFFENING, fixed=True)
    assert run.losses_after_approach == 0 and run.ring_rms_N < 0.1, run


@pytest.mark.slow
@pytest.mark.parametrize(
    "name", ["acceleration_mass_limit", "acceleration_tracking", "acceleration_impact"]
)
def test_acceleration_feedback_claims(name):
    """Impedance control with acceleration feedback instead of force feedback, beside it
    (see each claim's docstring): the target mass bounded by twice the arm's inertia, holds
    set by the spring alone, and at impact the heavy target only force feedback reaches."""
    _, fn = ch8.CLAIMS[name]
    c = fn()
    assert c.passed, f"{c.figure} {c.claim}: simulated {c.simulated}"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["panda_tracking", "panda_impact", "panda_stability_map"])
def test_second_arm_claims(name):
    """A geared seven-joint arm beside the DD Arm II (see each claim's docstring): it tracks
    the chapter-6 reference, keeps contact at a 0.5 m/s impact with K_v raised for its mass
    (not with the DD Arm II's), and its K_fi limit is the lower on every surface."""
    _, fn = ch8.CLAIMS[name]
    c = fn()
    assert c.passed, f"{c.figure} {c.claim}: simulated {c.simulated}"


@pytest.mark.slow
def test_the_geared_arms_limits_and_its_scalar_model():
    """What the map found: on the soft surface the two arms' limits are close (the Panda's
    25-28 against 28-32), on the stiff one the Panda's is about 60 % of the DD Arm II's; the
    scalar sampled-data model, right on the DD Arm II, is 2.3 times low on the Panda at 13 000
    N/m (its friction and coupled PDs, see the claim). Were that to turn, this says what was
    obtained."""
    dd, panda = ch8.arm_limits(ch8.DD_TRACKING), ch8.arm_limits(ch8.PANDA_TRACKING)
    soft, stiff = panda[0], panda[-1]
    assert 20 < soft.stable_k_fi < 35 and soft.model_k_fi is not None, soft
    assert 1.8 < soft.stable_k_fi / soft.model_k_fi < 3.0, soft
    assert 0.45 < stiff.stable_k_fi / dd[-1].stable_k_fi < 0.75, (stiff, dd[-1])


def test_chapter8_selects_by_chapter():
    from ddarm.reproduce import count_claims

    assert count_claims("ch8") == len(ch8.CLAIMS) == 9
