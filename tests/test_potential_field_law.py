"""The potential-field law's two paths: the tick in one compiled call
(``compiled.potential_field_force``) and the numpy path it stands for (well, damping, each
obstacle's compiled K and energy, the force limit) give the same force."""

from __future__ import annotations

import numpy as np
import pytest

from ddarm.run import loop
from ddarm.scenario import load_scenario


@pytest.mark.parametrize("name", ["full_task_moving", "ch7_fig7_23_two_obstacles"])
def test_the_fused_tick_equals_the_numpy_path(name):
    """Over random tool states and times, with 3D, 2D and moving obstacles and both a
    conical and a limited force: the same force to 1e-12 of its size."""
    sim = loop.build(load_scenario(name))
    law = sim.controller if name.startswith("ch7") else sim.controller.approach
    assert law._fused
    obs = sim.reset()
    ref = sim._refs.sample(0)
    rng = np.random.default_rng(3)
    tried = limited = 0
    for _ in range(200):
        x = np.array([0.45, 0.15, 0.36]) + rng.uniform(-0.15, 0.15, 3)
        xd = rng.uniform(-0.3, 0.3, 3)
        t = float(rng.uniform(0.0, 6.0))
        o = obs._replace(x_tool_world_m=x, xd_tool_world_m_s=xd)
        r = ref._replace(t_s=t)
        law._fused = True
        f_fused = law.compute(o, r).force_world_N.copy()
        law._fused = False
        f_numpy = law.compute(o, r).force_world_N.copy()
        law._fused = True
        if not np.isfinite(f_numpy).all():
            continue
        tried += 1
        limited += bool(np.linalg.norm(f_numpy) >= law.gains.max_force_N * (1 - 1e-12))
        scale = max(1.0, float(np.abs(f_numpy).max()))
        np.testing.assert_allclose(f_fused, f_numpy, rtol=0, atol=1e-12 * scale)
    assert tried > 150 and limited > 0
