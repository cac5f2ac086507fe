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
    p = [table[s]["proportional"].limit for s, _ in ch8.SENSORS]
    i = [table[s]["integral"].limit for s, _ in ch8.SENSORS]
    assert p == sorted(p) and i[1] > 3 * i[0] and i[2] > 3 * i[0], (p, i)
