"""Free-space chatter (issue 12): the tool velocity's 5-60 Hz RMS over every 0.3 s window of
free space is at most 3 mm/s in the flagship and the chapter-7 DD Arm II scenarios, and the
chatter the flagship had is traced to its cause: the pseudo-distance of its elongated box
jumped between the roots of K + 1 = Φ while the weights were referred to the box's short side.
The loop's ability to render the wall's stiffness, the other candidate, is checked too."""

from __future__ import annotations

import control
import numpy as np
import pytest

from ddarm.potentials import Box
from ddarm.potentials.rendering import (
    sampled_stiffness_limit,
    spectral_radius,
    wall_stiffness,
)
from ddarm.potentials.spec import build_obstacle
from ddarm.reproduce.claims import run_cached
from ddarm.results.metrics import free_space_chatter
from ddarm.run import loop
from ddarm.scenario import load_scenario

DD_ARM_SCENARIOS = (
    "full_task",
    "ch7_fig7_22_one_obstacle_a",
    "ch7_fig7_22_one_obstacle_b",
    "ch7_fig7_23_two_obstacles",
    "ch7_teleoperation",
)


@pytest.mark.parametrize("name", DD_ARM_SCENARIOS)
def test_free_space_chatter_is_at_most_3_mm_s(name):
    m = run_cached(name).metrics
    assert m["free_space_chatter_mm_s"] is not None
    assert m["free_space_chatter_mm_s"] <= 3.0, (
        f"{name}: {m['free_space_chatter_mm_s']:.2f} mm/s in the window from "
        f"{m['free_space_chatter_at_s']:.1f} s"
    )


def test_the_chatter_metric_sees_an_oscillation_and_not_a_glide():
    """A 16 Hz, 50 mm/s oscillation (the flagship's, before) in a 1 s stretch reads about its
    RMS, 35 mm/s; a smooth glide reads nothing; a window that touches contact is left out."""
    t = np.arange(0, 4.0, 1 / 300)
    glide = np.column_stack([0.1 * np.tanh(t - 1), 0.05 * np.ones_like(t), 0.0 * t])
    free = np.zeros(len(t), dtype=bool)
    worst = free_space_chatter(t, glide, free)
    assert worst is not None and worst[0] < 1e-4
    wobble = glide.copy()
    on = (t >= 2.1) & (t < 3.0)
    wobble[on, 1] += 0.05 * np.sin(2 * np.pi * 16 * t[on])
    rms, at = free_space_chatter(t, wobble, free)  # type: ignore[misc]
    assert abs(rms - 0.05 / np.sqrt(2)) < 0.004 and 2.1 <= at < 3.0
    contact = (t >= 2.0) & (t < 3.0)
    rms_c, _ = free_space_chatter(t, wobble, contact)  # type: ignore[misc]
    assert rms_c < 0.2 * rms  # only the edges of the stretch reach the free windows


def test_the_old_reference_axis_made_the_flagship_chatter(monkeypatch):
    """With the weights referred to the box's 6 cm first axis, as before, the flagship's first
    3.4 s chatter at tens of mm/s; the same run with the longest axis (test above) is calm."""
    monkeypatch.setattr(Box, "reference_axis", property(lambda self: 0))
    log = loop.run(loop.build(load_scenario("full_task", ["duration_s=3.4"])))
    assert log.metrics["free_space_chatter_mm_s"] > 20.0


def test_the_sampled_loop_model_agrees_with_python_control():
    """The one-axis sampled loop of ddarm.potentials.rendering (a mass under a held force
    −k x − D v̂, v̂ differenced over n ticks) has the closed-loop poles that python-control
    finds for the ZOH-discretized mass in feedback with k + D (1 − z⁻ⁿ) / (n T)."""
    T = 1 / 300
    for k, m, D, n in ((2000.0, 2.5, 150.0, 5), (20000.0, 1.7, 150.0, 5), (500.0, 8.0, 40.0, 1)):
        plant = control.c2d(control.tf([1.0], [m, 0.0, 0.0]), T, "zoh")
        num = np.zeros(n + 1)
        num[0] = k + D / (n * T)
        num[-1] = -D / (n * T)
        den = np.zeros(n + 1)
        den[0] = 1.0
        ctrl = control.tf(num, den, T)
        poles = control.poles(control.feedback(plant * ctrl, 1))
        assert abs(np.abs(poles).max() - spectral_radius(k, m, D, T, n)) < 1e-9


def test_the_flagship_wall_is_well_within_what_the_loop_renders():
    """The stiffness candidate ruled out: where the well's full pull (2 k s = 30 N) balances the
    box's push in the plane the tool moves in, the wall's stiffness is below a quarter of
    what the 300 Hz loop with the 5-tick velocity renders on the arm's lightest direction."""
    sc = load_scenario("full_task")
    spec = sc.gains.approach_gains["obstacles"][0]
    from ddarm.potentials.spec import ObstacleSpec

    obstacle = build_obstacle(ObstacleSpec(**spec))
    a = np.linspace(0, 2 * np.pi, 72, endpoint=False)
    ring = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])
    wall = wall_stiffness(obstacle, 2 * 150.0 * 0.1, directions=ring)
    sim = loop.build(sc)
    arm = sim.controller.approach.arm
    q = sim.plant.data.qpos[sim.plant.layout.arm_qpos].copy()
    lightest = float(np.linalg.eigvalsh(arm.arm_inertia(q))[0])
    limit = sampled_stiffness_limit(lightest, 150.0, 1 / 300, 5)
    assert wall.stiffness_N_per_m < 0.25 * limit, (wall.stiffness_N_per_m, limit)
