"""The force-error metrics: counted from engagement, and an overshoot only for a real step."""

from __future__ import annotations

import numpy as np

from ddarm.results.metrics import FORCE_MODE, engaged_time_s, segment_metrics

T = 1 / 300


def _case(n: int = 900) -> tuple[np.ndarray, ...]:
    t = np.arange(n) * T
    f_ref = np.where(t < 1.0, 10.0, 20.0)
    f_meas = np.zeros(n)
    f_meas[300:] = 20.0 + 2.0 * np.exp(-(t[300:] - 1.0) / 0.05)  # 2 N past the step, decaying
    f_meas[120:300] = 10.0
    return t, f_ref, f_meas


def test_engagement_is_the_first_contact_or_the_first_force_mode_tick_after_it():
    """A force law from the start engages at the first contact; a supervisor, when it enters
    force mode after the contact; without contact, never."""
    t = np.arange(600) * T
    contact = t >= 0.4
    always_force = np.full(600, FORCE_MODE)
    supervised = np.where(t >= 0.5, FORCE_MODE, 1)
    assert engaged_time_s(t, contact, always_force) == t[120]
    assert engaged_time_s(t, contact, supervised) == t[150]
    assert engaged_time_s(t, np.zeros(600, bool), always_force) is None


def test_segments_are_measured_from_engagement():
    """The first segment is measured from engagement (its error before is not counted); a
    segment that ends before engagement is left out; none without engagement."""
    t, f_ref, f_meas = _case()
    rows = segment_metrics(t, f_meas, f_meas, f_ref, [0.0, 1.0], engaged_s=t[120])
    assert rows[0]["from_s"] == t[120] and rows[0]["rms_error_N"] == 0.0
    assert (
        segment_metrics(t, f_meas, f_meas, f_ref, [0.0, 1.0], engaged_s=0.0)[0]["rms_error_N"] > 5.0
    )  # counted from 0, the 0.4 s at zero force dominate
    assert [
        r["start_s"] for r in segment_metrics(t, f_meas, f_meas, f_ref, [0.0, 1.0], t[400])
    ] == [1.0]
    assert segment_metrics(t, f_meas, f_meas, f_ref, [0.0, 1.0], None) == []


def test_overshoot_is_for_a_step_larger_than_the_settling_band():
    """A 10 N step overshot by 2 N is 0.2; a hold whose step is under 1 N has none."""
    t, f_ref, f_meas = _case()
    rows = segment_metrics(t, f_meas, f_meas, f_ref, [0.0, 1.0], engaged_s=t[120])
    assert abs(rows[1]["overshoot"] - 0.2) < 0.01
    small = f_ref.copy()
    small[300:] = 10.017  # a "step" of 0.017 N, as at the end of a ramp
    rows = segment_metrics(t, f_meas, f_meas, small, [0.0, 1.0], engaged_s=t[120])
    assert rows[1]["step_N"] < 0.02 and rows[1]["overshoot"] is None


def test_a_hold_measured_over_a_few_ticks_judges_no_response():
    """Force control engaged 0.01 s before a hold ends (full_task_moving's first segment):
    its error is reported, its overshoot and settling time are null."""
    from ddarm.results.metrics import segment_metrics

    t = np.arange(0.0, 8.0, 1 / 300)
    ref = np.where(t < 6.0, 20.0, 25.0)
    meas = ref + 0.5 * np.sin(40 * t)
    first, second = segment_metrics(t, meas, meas, ref, [0.0, 6.0], engaged_s=5.99)
    assert first["from_s"] >= 5.99 and first["rms_error_N"] > 0
    assert first["overshoot"] is None and first["settling_time_s"] is None
    assert second["settling_time_s"] is not None and second["overshoot"] is not None
