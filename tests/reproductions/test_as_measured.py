"""The ``as_measured`` plant variant (issue 14): a DD Arm II as stable as the thesis found the
real arm. Its limits and tap ring are the ch3 claim ``as_measured_variant``
(test_ch3_margins.py); here, how a variant applies, and the chapter-6 claims on it."""

from __future__ import annotations

import mujoco
import pytest

from ddarm.errors import ScenarioError
from ddarm.reproduce import run_claims
from ddarm.reproduce.claims import overlay
from ddarm.run import loop
from ddarm.scenario import load_scenario
from ddarm.scenario.variants import VARIANTS

VARIANT = 'plant.variant="as_measured"'


def test_a_variant_fills_in_what_the_scenario_does_not_set():
    """Its keys apply where neither the file nor --set sets them; the plant's model takes its
    joint and sensor damping; an unknown variant is refused with the names."""
    rs = load_scenario("ch2_tap_test", [VARIANT])
    sc = rs.scenario
    keys = VARIANTS["as_measured"]
    assert sc.plant.imperfections.torque_scale == keys["plant"]["imperfections"]["torque_scale"]
    assert sc.sensors.force_rate_hz == 300.0 and sc.sensors.force_phase_s == 0.0
    assert sc.sensors.velocity_cycles == (1, 1, 1, 3, 3, 3)
    mine = load_scenario("ch2_tap_test", [VARIANT, "sensors.velocity_cycles=[5,5,5,3,3,3]"])
    assert mine.scenario.sensors.velocity_cycles == (5, 5, 5, 3, 3, 3)  # the scenario's wins
    assert mine.hash() != rs.hash() != load_scenario("ch2_tap_test").hash()
    m = loop.build(rs).plant.model

    def damping(name: str) -> float:
        joint = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        return float(m.dof_damping[m.jnt_dofadr[joint]])

    assert damping("j3") == 4.0 and damping("sensor_z") == damping("sensor_x") == 4016.0
    base = loop.build(load_scenario("ch2_tap_test")).plant.model
    j3 = base.jnt_dofadr[mujoco.mj_name2id(base, mujoco.mjtObj.mjOBJ_JOINT, "j3")]
    assert base.dof_damping[j3] == 0.0  # the default plant is untouched
    with pytest.raises(ScenarioError, match="as_measured"):
        load_scenario("ch2_tap_test", ['plant.variant="stiff"'])


#: The chapter-6 claims that hold on the as_measured arm as on the default one.
HOLD_ON_BOTH = {
    "p_type0", "p_stability", "i_type1", "i_stability", "pd_vs_p", "impedance_is_p",
    "proportional_impact", "impedance_impact", "transition", "steel_proportional",
    "steel_integral", "steel_impact_z", "steel_impact_x",
}  # fmt: skip


def test_the_chapter6_claims_on_the_as_measured_variant():
    """Every chapter-6 claim run on the variant (``ddarm reproduce ch6 --set
    plant.variant="as_measured"``). Thirteen hold as on the default plant, the integral limit
    moving into the thesis' upper thirties (35) and P on steel staying stable at K_fp = 2.
    Four assert the default plant's own numbers and change with it (docs/guide/analysis.md lists
    them):
    the n = 1, 3, 5 velocity windows' limits rise to 0.80 / 0.80 / 0.70 (thesis ≈ 1), the step's
    ring decays too fast to fit at K_fp = 0, low-pass a = 180 stays stable at K_fp = 7200, and
    integral control at K_fi = 15 settles after impact."""
    from ddarm.reproduce import ch6

    with overlay(VARIANT):
        claims = run_claims("ch6")
    by = dict(zip(ch6.CLAIMS, claims, strict=True))  # run_claims keeps the registry's order
    assert len(by) == 17
    passed = {name for name, c in by.items() if c.passed}
    assert passed >= HOLD_ON_BOTH, {n: c.simulated for n, c in by.items() if n not in passed}
    assert "35.0" in by["i_stability"].simulated  # the upper thirties, as on the arm
    assert "True/True/True" in by["steel_proportional"].simulated  # K_fp 2 on steel: stable
