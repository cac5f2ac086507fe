"""The metrics: the force errors counted from engagement, an overshoot only for a real step, the
position error only where the law holds the tool to the position reference."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ddarm.control import Mode
from ddarm.results.metrics import FORCE_MODE, engaged_time_s, max_position_error_m, segment_metrics
from ddarm.run import loop
from ddarm.scenario import load_scenario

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


def test_the_position_error_counts_only_the_axes_the_law_holds():
    """max_tracking_error_m is the largest per-axis distance to the position reference over
    the ticks and axes held to it: a 0.5 m error along z while force-controlled, and 0.3 m
    along z during a velocity-controlled approach, are left out; the 2 mm along x is the
    metric; a law that holds no axis has none."""
    n = 10
    mode = np.array([0] * 5 + [FORCE_MODE] * 5, dtype=np.int8)
    x_ref = np.zeros((n, 3))
    x_tool = np.zeros((n, 3))
    x_tool[:5, 2] = 0.3  # the approach's z: velocity control
    x_tool[5:, 2] = 0.5  # contact: z under force control
    x_tool[7, 0] = 0.002  # x is held by the PD throughout
    a = {"mode": mode, "x_ref_world_m": x_ref, "x_tool_world_m": x_tool}
    held = {0: np.array([True, True, False]), FORCE_MODE: np.array([True, True, False])}
    assert max_position_error_m(a, held) == 0.002
    assert max_position_error_m(a, None) == 0.5  # every axis, as before the law's say
    nothing = {m: np.zeros(3, bool) for m in range(4)}
    assert max_position_error_m(a, nothing) is None


def test_a_velocity_controlled_approach_and_a_force_axis_are_not_position_errors():
    """On the Panda's impact (z velocity-controlled on approach, force-controlled after), the
    supervisor holds x and y only, and the error there is millimetres; the error on every
    axis, the earlier definition, is over a metre (the path's waypoint is 2 m below the
    surface). full_task's potential-field approach holds no axis."""
    sim = loop.build(load_scenario("ch8_panda_impact", ["duration_s=1.5"]))
    log = loop.run(sim)
    axes = sim.context().position_axes
    assert axes is not None
    for m in Mode:
        assert list(axes[int(m)]) == [True, True, False], m
    a = log.arrays
    assert log.metrics["max_tracking_error_m"] < 0.01
    assert np.abs(a["x_ref_world_m"] - a["x_tool_world_m"]).max() > 0.5
    approach = loop.build(load_scenario("full_task", ["duration_s=0.2"])).context()
    assert approach.position_axes is not None
    assert not approach.position_axes[int(Mode.POSITION)].any()


def test_every_metric_is_defined_in_the_outputs_guide():
    """Every key of summary.json's metrics (a tapped run's too) and of a segment's row is named
    in docs/guide/outputs.md, where its unit and window are given."""
    guide = (Path(__file__).resolve().parents[1] / "docs" / "guide" / "outputs.md").read_text()
    keys: set[str] = set()
    for name, sets in (("press_soft", ["duration_s=1.0"]), ("ch2_tap_test", ["duration_s=1.2"])):
        log = loop.run(loop.build(load_scenario(name, sets)))
        keys |= set(log.metrics)
        for seg in log.metrics["segments"]:
            keys |= set(seg)
    missing = sorted(k for k in keys if f"`{k}`" not in guide)
    assert missing == []
