"""The parts of an insertion: the peg tool mounted on the force sensor, the chamfered hole the
composition builds (ddarm.plant.fixtures), their scenario keys, and the first physics of the
two: a laterally compliant peg slides down the chamfer into the bore, a stiff one stops."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from ddarm.errors import InputError, ScenarioError
from ddarm.plant import EnvironmentSpec, ToolSpec, compose_model
from ddarm.plant import fixtures as fx
from ddarm.run import loop
from ddarm.scenario import load_scenario

#: The hole's top face centre in the world (models/environments/peg_hole.xml)
MOUTH_WORLD_M = np.array([0.4, 0.35, 0.25])

PROBE = """
name = "peg_probe"
description = "the peg 10 mm above the hole, pressed down at 10 N by the integral law"
duration_s = 1.5
seed = 1

[plant]
environment = "peg_hole"
tool = "peg"

[start]
tool_world_m = [0.4, 0.35, 0.26]

[controller]
preset = "integral"
gains = { k_fi = 15.0, position = { kp_N_per_m = [50, 50, 2000], kd_Ns_per_m = [10, 10, 80] } }

[reference.force]
direction = "-z"
segments = [{ start_s = 0.0, force_N = 10.0 }]
"""


def _probe(tmp_path: Path, *sets: str):
    path = tmp_path / "peg_probe.toml"
    path.write_text(PROBE)
    return load_scenario(str(path), list(sets))


def _hole_model(**keys: float) -> mujoco.MjModel:
    return compose_model("ddarm2", EnvironmentSpec("peg_hole", **keys), tool=ToolSpec("peg"))


def _ray_fixture(
    m: mujoco.MjModel, d: mujoco.MjData, start: np.ndarray, direction: np.ndarray, surface: int
) -> float:
    """Distance from ``start`` along ``direction`` to the nearest geom of the fixture."""
    best = math.inf
    for g in range(m.ngeom):
        if m.geom_bodyid[g] != surface:
            continue
        hit = mujoco.mju_rayGeom(d.geom_xpos[g], d.geom_xmat[g], m.geom_size[g], start,
                                 direction, m.geom_type[g])  # fmt: skip
        if hit >= 0:
            best = min(best, hit)
    return best


@pytest.mark.parametrize("clearance_m", [1e-4, 5e-4])
def test_the_bore_chamfer_and_floor_are_where_the_keys_put_them(clearance_m):
    """Rays cast out from the hole's axis meet the bore at half its diameter (the peg's 10 mm
    plus the clearance) within the polygon's seam, D/2 (1/cos(π/48) − 1); in the chamfer at
    D/2 + (z + h_c) tan α; a ray down the axis meets the floor at the hole's depth."""
    width, angle, depth = 0.003, 30.0, 0.02
    m = _hole_model(clearance_m=clearance_m, chamfer_width_m=width, chamfer_angle_deg=angle,
                    hole_depth_m=depth)  # fmt: skip
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    R = (0.01 + clearance_m) / 2
    seam = R * (1 / math.cos(math.pi / fx.SEGMENTS) - 1)
    h_c = width / math.tan(math.radians(angle))
    surface = m.body("env_surface").id
    for phi in np.linspace(0, 2 * math.pi, 37)[:-1]:
        out = np.array([math.cos(phi), math.sin(phi), 0.0])
        bore = _ray_fixture(
            m, d, MOUTH_WORLD_M + np.array([0, 0, -(h_c + depth) / 2]), out, surface
        )
        assert R - 1e-9 <= bore <= R + seam + 1e-9
        z = -h_c / 2  # halfway down the chamfer
        cone = _ray_fixture(m, d, MOUTH_WORLD_M + np.array([0, 0, z]), out, surface)
        expected = R + (z + h_c) * math.tan(math.radians(angle))
        assert expected - 1e-9 <= cone <= expected * (1 / math.cos(math.pi / fx.SEGMENTS)) + 1e-9
    down = _ray_fixture(
        m, d, MOUTH_WORLD_M + np.array([0, 0, 0.005]), np.array([0, 0, -1.0]), surface
    )
    assert down == pytest.approx(depth + 0.005, abs=1e-9)


def test_the_peg_replaces_the_sphere_tip_and_keeps_the_tool_mass():
    """The peg is the tool's one colliding geom, a cylinder of the given diameter and length
    whose end face's centre is the tool-tip site; the tool's mass and the site stay the
    sphere tip's, so the sensor's dynamics and the contact's calibrated mass do not change."""
    sphere = compose_model("ddarm2", EnvironmentSpec("none"))
    peg = compose_model("ddarm2", EnvironmentSpec("none"),
                        tool=ToolSpec("peg", diameter_m=0.008, length_m=0.03))  # fmt: skip
    g = peg.geom("tool_tip")
    assert g.type[0] == mujoco.mjtGeom.mjGEOM_CYLINDER
    assert g.size[:2] == pytest.approx([0.004, 0.015])
    site = peg.site("tool_tip")
    assert g.pos[2] - g.size[1] == pytest.approx(site.pos[2])
    assert site.pos == pytest.approx(sphere.site("tool_tip").pos)
    tool = peg.body("tool").id
    assert peg.body_subtreemass[tool] == sphere.body_subtreemass[sphere.body("tool").id]
    assert peg.body_invweight0[tool] == pytest.approx(sphere.body_invweight0[tool])
    with pytest.raises(InputError, match="sphere tip takes no diameter_m"):
        compose_model("ddarm2", EnvironmentSpec("none"), tool=ToolSpec(diameter_m=0.01))


def test_hole_keys_are_checked(tmp_path):
    """A hole's key on a surface without one, a clearance beyond 5 mm, a chamfer ending below
    the floor and a misalignment beyond 2 cm are refused, each naming its key."""
    for override, key in (
        ("plant.environment_params.clearance_m=1e-4", "clearance_m"),
        ("plant.environment_params.chamfer_width_m=0.001", "chamfer_width_m"),
    ):
        with pytest.raises(ScenarioError, match=key):
            load_scenario("contact_tap_plane", [override])
    for override, key in (
        ("plant.environment_params.clearance_m=0.006", "clearance_m"),
        ("start.misalignment_m=[0.03, 0]", "misalignment_m"),
        ("start.misalignment_deg=11", "misalignment_deg"),
    ):
        with pytest.raises(ScenarioError, match=key):
            _probe(tmp_path, override)
    with pytest.raises(Exception, match="must end above the hole's floor"):
        loop.build(_probe(tmp_path, "plant.environment_params.hole_depth_m=0.002"))


def test_the_misalignment_moves_and_tilts_the_start(tmp_path):
    """``start.misalignment_m`` moves the tool tip's start along x and y by its amounts, and
    ``misalignment_deg`` tilts the tool's axis by that angle from the vertical."""
    sim = loop.build(_probe(tmp_path, "start.misalignment_m=[0.0015, -0.001]",
                            "start.misalignment_deg=2.5"))  # fmt: skip
    m, d = sim.plant.model, sim.plant.data
    mujoco.mj_forward(m, d)
    tip = d.site_xpos[m.site("tool_tip").id]
    # the sensor's spring starts deflected by the tool's weight, 0.1 kg g / 5e5 N/m = 2 µm
    assert tip - [0.4, 0.35, 0.26] == pytest.approx([0.0015, -0.001, -1.962e-6], abs=1e-8)
    axis = d.xmat[m.body("tool").id].reshape(3, 3)[:, 2]
    assert math.degrees(math.acos(axis[2])) == pytest.approx(2.5, abs=1e-6)


def test_a_compliant_peg_slides_in_and_a_stiff_one_stops_at_the_bore(tmp_path):
    """From 1.5 mm off the axis, pressed at 10 N: with 50 N/m lateral stiffness the chamfer
    guides the peg into the bore, to the floor 25 mm down (resting on it by 10 N over four
    contact points of 2e5 N/m each); with 5000 N/m the lateral spring's 7 N, with the wrist's
    tilt under it, holds the peg at the bore's mouth, the chamfer's foot 2.5 mm down."""
    depth = {}
    for kp in (50.0, 5000.0):
        log = loop.run(loop.build(_probe(
            tmp_path, "start.misalignment_m=[0.0015, 0]",
            f"controller.gains.position.kp_N_per_m=[{kp}, {kp}, 2000]",
        )))  # fmt: skip
        assert log.ok
        depth[kp] = MOUTH_WORLD_M[2] - log.arrays["x_tool_world_m"][-1, 2]
    assert depth[50.0] == pytest.approx(0.025 + 10.0 / (4 * 2e5), abs=2e-6)
    assert 0.0020 < depth[5000.0] < 0.0030
