"""Peg-in-hole: Whitney's conditions against the statics they come from, the chamfer's crossing
limit, the force sensor's torque channels, the insertion law's phases (guarded approach,
bumpless press, spiral search, the stall's classification), metrics.insertion and the batches."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_assembly_parts import _probe

from ddarm.batch.insertion import misalignments
from ddarm.batch.rows import row_of
from ddarm.control import jamming
from ddarm.control.controller import Mode
from ddarm.control.insertion import APPROACH, INSERTED, InsertionController, InsertionGains
from ddarm.run import loop
from ddarm.scenario import load_scenario

R_M, MU = 0.005, 0.3  # the peg's radius and μ


def _applied_wrench(N_A: float, N_B: float, l_m: float, sliding: bool = True) -> tuple:
    """The wrench (F_x, F_z, M) at the peg's tip that balances two-point contact with normal
    forces N_A (the bore's edge, on the peg's side l up the axis) and N_B (the tip's corner, at
    r), their friction at μ resisting the peg's motion in: the statics, summed from the contact
    forces (not from the module's formula)."""
    # in the contact plane: x across (toward B), z up the peg's axis from the tip
    contacts = [((-R_M, l_m), (N_A, MU * N_A if sliding else 0.0)),
                ((R_M, 0.0), (-N_B, MU * N_B if sliding else 0.0))]  # fmt: skip
    fx = -sum(f[0] for _, f in contacts)  # the arm's force balances the walls'
    fz = -sum(f[1] for _, f in contacts)
    moment = -sum(p[0] * f[1] - p[1] * f[0] for p, f in contacts)  # τ = x f_z − z f_x
    return fx, -fz, moment  # F_z pushing in is the arm's force down the axis


def _ratios(fx: float, fz: float, moment: float, l_m: float) -> jamming.JammingRatios:
    """The module's ratios of the planar wrench, put in 3-D: the hole's axis n = −z, x̂ = +x,
    the moment about n × x̂."""
    n = np.array([0.0, 0.0, -1.0])
    f_world = np.array([fx, 0.0, 0.0]) + fz * n
    m_world = moment * np.cross(n, [1.0, 0.0, 0.0])
    return jamming.jamming_ratios(f_world, m_world, n, l_m, 2 * R_M, MU)


@pytest.mark.parametrize(("N_A", "N_B", "l_m"), [(2.0, 5.0, 0.006), (8.0, 8.5, 0.012),
                                                 (1.0, 1.0, 0.02)])  # fmt: skip
def test_the_jamming_line_is_where_friction_holds_the_whole_axial_force(N_A, N_B, l_m):
    """A wrench that two contacts balance with both frictions at μ lies on Whitney's jamming line
    (margin 0 to 1e-12), whichever side the contacts are on; with 10 % more axial force it is
    inside (margin > 0), with the frictions holding it below their limit (statics without
    sliding, the axial force smaller) it is beyond (margin < 0)."""
    fx, fz, moment = _applied_wrench(N_A, N_B, l_m)
    r = _ratios(fx, fz, moment, l_m)
    assert r.lam == pytest.approx(l_m / (MU * 2 * R_M))
    assert r.jam_margin(MU) == pytest.approx(0.0, abs=1e-12)
    mirrored = _ratios(-fx, fz, -moment, l_m)  # the contacts on the other sides
    assert mirrored.jam_margin(MU) == pytest.approx(0.0, abs=1e-12)
    assert _ratios(fx, 1.1 * fz, moment, l_m).jam_margin(MU) > 0
    assert _ratios(fx, 0.5 * fz, moment, l_m).jam_margin(MU) < 0


def test_a_stall_is_told_wedged_jammed_or_stalled():
    """λ < 1 is a wedge whatever the wrench; beyond the jamming line with λ ≥ 1 a jam; inside it
    neither (stalled for another reason)."""
    fx, fz, moment = _applied_wrench(3.0, 4.0, 0.012)
    assert jamming.classify(_ratios(fx, fz, moment, 0.002), MU) == jamming.WEDGED
    assert jamming.classify(_ratios(fx, 0.9 * fz, moment, 0.012), MU) == jamming.JAMMED
    assert jamming.classify(_ratios(fx, 1.5 * fz, moment, 0.012), MU) == jamming.STALLED


@pytest.mark.parametrize("alpha_deg", [30.0, 45.0, 60.0])
def test_the_chamfer_crossing_limit_is_friction_at_its_limit_on_the_face(alpha_deg):
    """At K e = F_z cot(α + atan μ) the push along the chamfer's face equals μ times the push
    into it (the corner at the verge of sliding down), computed from the forces on the face."""
    F_z, K = 10.0, 4000.0
    e = jamming.chamfer_crossing_limit_m(K, F_z, alpha_deg, MU)
    a = math.radians(alpha_deg)
    force = np.array([K * e, -F_z])  # the spring pulls the peg out, the arm pushes it down
    downhill = np.array([-math.sin(a), -math.cos(a)])  # along the face, into the hole
    into = np.array([math.cos(a), -math.sin(a)])  # into the face
    assert force @ downhill == pytest.approx(MU * (force @ into), rel=1e-12)
    assert jamming.chamfer_crossing_limit_m(0.0, F_z, alpha_deg, MU) == math.inf
    assert jamming.chamfer_crossing_limit_m(K, F_z, 80.0, MU) == 0.0  # 80° + 16.7° ≥ 90°


def _run(scenario: str, *sets: str):
    return loop.run(loop.build(load_scenario(scenario, list(sets))))


def test_the_torque_channels_read_the_corner_contact_on_the_chamfer():
    """Held on the chamfer by a stiff lateral gain (5000 N/m, 1.5 mm off), one contact at the
    peg's corner, r from its axis: the moment across the axis is r F_z (the corner's lever on
    the axial force), to the channel's noise, 5 %."""
    log = _run("assembly_peg_in_hole", "controller.gains.lateral_kp_N_per_m=5000")
    assert log.metrics["insertion"]["outcome"] == "on_chamfer"
    a = log.arrays
    stall = a["law_phase"] == 3.0
    m = np.stack([a["law_moment_x_Nm"], a["law_moment_y_Nm"]], axis=1)[stall]
    F_z = -a["force_meas_world_N"][stall, 2]
    ratio = np.median(np.linalg.norm(m, axis=1) / (R_M * F_z))
    assert ratio == pytest.approx(1.0, abs=0.05)


def test_the_law_approaches_guarded_then_presses_without_a_jump():
    """The approach is position control descending at 20 mm/s until 2 N; at the switch the
    commanded force along the axis goes on from the contact's (within 2 N), not from zero."""
    log = _run("assembly_peg_in_hole")
    a = log.arrays
    phase, mode = a["law_phase"], a["mode"]
    first = int(np.argmax(phase != APPROACH))
    assert np.all(mode[:first] == Mode.POSITION) and mode[first] == Mode.FORCE
    z = a["x_tool_world_m"][:, 2]
    speed = -np.diff(z[first // 2 : first - 3]) / np.diff(a["t_s"][first // 2 : first - 3])
    assert np.median(speed) == pytest.approx(0.02, rel=0.05)
    f_cmd = -a["force_cmd_world_N"][:, 2]
    assert abs(f_cmd[first] - f_cmd[first - 1]) < 2.0
    assert log.metrics["insertion"]["outcome"] == "inserted"
    assert INSERTED in phase


def test_the_spiral_is_archimedean_at_its_speed():
    """The search's radius grows by its pitch per turn, and the reference moves along the
    spiral at the search speed: the arc from the radii and angles the law gives matches v t
    within 1 % past the first turn."""
    law = InsertionController(InsertionGains(search_pitch_m=0.002, search_speed_m_per_s=0.01))
    law._search_t0 = 0.0
    t = np.linspace(0.0, 3.0, 30001)
    r = np.array([law._spiral_radius(ti) for ti in t])
    theta = 2 * np.pi * r / 0.002
    x, y = r * np.cos(theta), r * np.sin(theta)
    arc = np.concatenate([[0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    late = theta > 2 * np.pi
    assert np.allclose(arc[late], 0.01 * t[late], rtol=0.01)


def test_the_search_finds_the_hole_and_without_it_the_peg_misses():
    """3 mm off, beyond the chamfer's reach: the law searches and the peg goes in; with the
    search off it stays on the face, the outcome "missed"."""
    found = _run("assembly_peg_search", "duration_s=2.5").metrics["insertion"]
    assert found["outcome"] == "inserted" and found["search_s"] > 0
    missed = _run("assembly_peg_search", "duration_s=1.0", "controller.gains.search=false")
    m = missed.metrics["insertion"]
    assert m["outcome"] == "missed" and not m["inserted"] and abs(m["depth_m"]) < 5e-4


def test_insertion_metrics_for_another_law(tmp_path):
    """A law other than the insertion law gets metrics.insertion too, its outcome "inserted" or
    "not_inserted" from the depth alone, and a sweep's row carries its numbers flattened."""
    log = loop.run(loop.build(_probe(tmp_path, "start.misalignment_m=0.0015")))
    m = log.metrics["insertion"]
    assert m["outcome"] == "inserted" and m["inserted"] == 1 and m["search_s"] == 0.0
    assert m["max_depth_m"] >= 0.8 * 0.025
    row = row_of({"k": 1}, {"metrics": log.metrics, "status": "ok", "law": {"spec": "integral"}})
    assert row["insertion.inserted"] == 1 and "insertion.outcome" not in row
    assert "insertion" not in row and "sliding" not in row


def test_gains_are_checked():
    """An out-of-range gain of the insertion law is refused, naming it."""
    with pytest.raises(ValueError, match="lateral_kp_N_per_m"):
        InsertionGains(lateral_kp_N_per_m=-1.0)
    with pytest.raises(ValueError, match="search_pitch_m"):
        InsertionGains(search_pitch_m=0.0)


def test_misalignments_fill_the_annulus_from_their_seed():
    """The batch's misalignments lie in the annulus, are the same for the same seed and differ
    for another, and spread over it uniformly in area (the share inside the middle radius is
    the area's, within 0.03 over 4000 draws)."""
    pts = np.array(misalignments(4000, 0.002, 0.004, 7))
    r = np.hypot(pts[:, 0], pts[:, 1])
    assert r.min() >= 0.002 - 1e-12 and r.max() <= 0.004 + 1e-12
    assert misalignments(5, 0.0, 0.002, 7) == misalignments(5, 0.0, 0.002, 7)
    assert misalignments(5, 0.0, 0.002, 7) != misalignments(5, 0.0, 0.002, 8)
    mid = 0.003
    expected = (mid**2 - 0.002**2) / (0.004**2 - 0.002**2)
    assert np.mean(r < mid) == pytest.approx(expected, abs=0.03)


def test_the_tuning_example_runs_its_quick_search(capsys):
    """examples/tune_insertion.py's quick search runs from the package's API, prints its
    generations and result, and returns a stiffness among those it may draw with success rates."""
    import runpy
    from pathlib import Path

    example = Path(__file__).resolve().parents[1] / "examples" / "tune_insertion.py"
    main = runpy.run_path(str(example))["main"]
    out = main(quick=True)
    assert 10.0 <= out["stiffness_N_per_m"] <= 10**4.3
    assert 0.0 <= out["success_rate"] <= 1.0 and 0.0 <= out["start_success_rate"] <= 1.0
    printed = capsys.readouterr().out
    assert "generation 1" in printed and "fresh misalignments in" in printed
