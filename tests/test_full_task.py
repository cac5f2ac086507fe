"""The flagship scenario: round an obstacle under potentials, descend, impact control, blend,
integral force control (thesis ch. 8's three phases in one run)."""

from __future__ import annotations

import numpy as np

from ddarm.potentials import Box
from ddarm.run import loop
from ddarm.scenario import load_scenario


def test_full_task_goes_round_the_obstacle_and_presses():
    """The tool never enters the obstacle (K > 0, 1 cm clearance), touches the surface
    softly (< 45 N), switches position → impact → blend → force without losing contact,
    and ends within 1 N of the 30 N reference."""
    rs = load_scenario("full_task")
    log = loop.run(loop.build(rs))
    assert log.ok
    a = log.arrays
    spec = rs.gains.approach_gains["obstacles"][0]
    box = Box(centre=tuple(spec["centre"]), **spec["dimensions"])
    K = box.pseudo_distance(a["x_tool_world_m"], spec["alpha"])
    assert K.min() > 0.0
    gap = np.linalg.norm(a["x_tool_world_m"][:, :2] - np.array(spec["centre"][:2]), axis=1).min()
    assert gap - spec["dimensions"]["width"] / 2 > 0.01
    assert [s["to"] for s in log.switches] == ["impact", "blend", "force"]
    m = log.metrics
    assert m["contact_losses"] == 0 and m["peak_impact_force_N"] < 45.0
    assert abs(m["steady_force_meas_N"] - 30.0) < 1.0


def test_full_task_force_error_counts_from_force_mode():
    """The first segment's error counts from the supervisor's first tick in force mode, not
    over the 5 s free-space approach; the hold that continues the ramp reports no overshoot."""
    log = loop.run(loop.build(load_scenario("full_task")))
    first, ramp, last = log.metrics["segments"]
    force_from = log.arrays["t_s"][np.argmax(log.arrays["mode"] == 3)]
    assert first["from_s"] == force_from > log.metrics["first_contact_s"]
    assert first["rms_error_N"] < 2.0 and first["settling_time_s"] is not None
    assert ramp["from_s"] == ramp["start_s"] == 6.0
    assert abs(last["step_N"]) < 0.05 and last["overshoot"] is None
