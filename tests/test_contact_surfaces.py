"""Surfaces rendered by MuJoCo's own contact (ddarm.plant.contact), calibrated to N/m and N·s/m:
the stiffness the tool meets, the ring it taps, the model the analysis reads, friction."""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from ddarm.analysis import MODIFIED_2_7_5
from ddarm.errors import ScenarioError
from ddarm.plant import contact
from ddarm.run import loop
from ddarm.run.models import params_from_scenario
from ddarm.scenario import load_scenario
from ddarm.studies.identify import identify_tap
from ddarm.studies.linearize import linearize_in_contact

#: (k_e [N/m], c_e [N·s/m]): the thesis' soft surface, a softer and a stiffer one
CALIBRATION = [(13000.0, 26.3), (5000.0, 10.0), (30000.0, 60.0)]


def _surface(k: float, c: float) -> list[str]:
    return [
        f"plant.environment_params.stiffness_N_per_m={k}",
        f"plant.environment_params.damping_Ns_per_m={c}",
    ]


@pytest.mark.parametrize(("k", "c"), CALIBRATION)
def test_the_pressed_plane_is_the_calibrated_spring(k, c):
    """Held at 20 N (open loop), the contact's normal force over its penetration is k_e within
    0.5 %: the rigid share of MuJoCo's soft constraint, d = 1e-3 of the tool's weight and push,
    is the only difference the rendering leaves (ddarm.plant.contact)."""
    sim = loop.build(load_scenario("contact_tap_plane", [*_surface(k, c), "duration_s=0.9"]))
    sim.run()
    m, d = sim.plant.model, sim.plant.data
    assert d.ncon == 1
    f = np.zeros(6)
    mujoco.mj_contactForce(m, d, 0, f)
    assert f[0] > 15.0
    assert abs(f[0] / -d.contact.dist[0] / k - 1) < 0.005, f[0] / -d.contact.dist[0]


@pytest.mark.parametrize(("k", "c"), CALIBRATION)
def test_the_tap_rings_as_on_the_slide_surface(k, c):
    """The tap test on the contact-rendered plane rings within 3 % in ω and 15 % in σ of the
    slide-joint soft surface's at the same k and c (identified as §2.7.4 does). What differs
    is the slide surface's own 0.04 kg, which the fixed plane has not: eq. 2.32 puts that at
    +1.2 % in ω and +2.6 % in σ."""
    slide = identify_tap(loop.run(loop.build(load_scenario("ch2_tap_test", _surface(k, c)))))
    plane = identify_tap(loop.run(loop.build(load_scenario("contact_tap_plane", _surface(k, c)))))
    d_omega = plane.omega_rad_s / slide.omega_rad_s - 1
    d_sigma = plane.sigma_per_s / slide.sigma_per_s - 1
    assert abs(d_omega) < 0.03 and abs(d_sigma) < 0.15, (d_omega, d_sigma)


def test_the_analysis_reads_the_rendered_surface():
    """The fourth-order parameters of a contact-rendered plane are the tool alone (m_B, no
    surface mass) on k_e and c_e read back from the pair's solref; the MuJoCo plant linearized
    in contact has eq. 2.32's environment pole within 1 % and its slow sensor pole within 5 %
    (the slide surface's test, tests/reproductions/test_ch2_plant.py, allows 5 % and 10 %)."""
    sets = _surface(20000.0, 40.0)
    p = params_from_scenario("contact_tap_plane", sets)
    assert p.mB == pytest.approx(0.1) and p.k3 == pytest.approx(20000.0)
    assert p.c3 == pytest.approx(40.0)
    assert (p.mA, p.k2, p.c2) == (MODIFIED_2_7_5.mA, MODIFIED_2_7_5.k2, MODIFIED_2_7_5.c2)
    rs = load_scenario("contact_tap_plane", [*sets, "plant.ideal=true", "sensors.force_noise_N=0"])
    lin = linearize_in_contact(loop.build(rs))
    model = replace(p, c1=10.0)
    assert abs(lin.environment_pole() / model.environment_pole() - 1) < 0.01
    assert abs(lin.slow_sensor_pole() / model.slow_sensor_pole() - 1) < 0.05


def test_calibration_reads_back_exactly():
    """rendered() inverts calibrate(): the pair's solref and solimp give back k_e and c_e, and
    m* is MuJoCo's own approximated mass of the tool (body_invweight0)."""
    sim = loop.build(load_scenario("contact_tap_plane", _surface(7000.0, 12.5)))
    m, lay = sim.plant.model, sim.plant.layout
    (pair,) = lay.env_pairs
    r = contact.rendered(m, pair, lay.tool_body)
    assert (r.stiffness_N_per_m, r.damping_Ns_per_m) == pytest.approx((7000.0, 12.5))
    assert r.mass_kg == pytest.approx(1 / m.body_invweight0[lay.tool_body, 0], rel=1e-3)
    assert r.friction == pytest.approx(0.3) and m.pair_dim[pair] == 3
    assert m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC


def test_sliding_meets_coulomb_friction():
    """Holding 20 N (integral law) while the path moves the tool 0.3 m along the plane at
    0.1 m/s with μ = 0.3: the friction ratio F_t/F_n while sliding is μ within 2 % (the
    elliptic cone's boundary), the normal force stays within 0.2 N RMS of 20 N (the large
    impratio keeps the cone from raising it), and the tool lags its path by μ F_n over the
    position gain."""
    sim = loop.build(load_scenario("contact_slide"))
    log = sim.run()
    a = log.arrays
    t, F = a["t_s"], a["force_true_world_N"]
    sliding = (t > 1.0) & (t < 2.8)
    ratio = np.abs(F[sliding, 0]).mean() / -F[sliding, 2].mean()
    assert abs(ratio / 0.3 - 1) < 0.02, ratio
    assert np.sqrt(np.mean((-F[sliding, 2] - 20.0) ** 2)) < 0.2
    assert bool(np.all(a["in_contact"][t > 0.5]))


def test_keys_that_do_not_fit_the_surface_are_refused():
    """Friction on a mounted surface, a moving mass on a fixed one, a radius on a plane, a tap
    on a fixed surface: each exits with the key and why."""
    cases = [
        ("ch2_tap_test", "plant.environment_params.friction=0.2", "friction"),
        ("contact_tap_plane", "plant.environment_params.mass_kg=1", "mass_kg"),
        ("contact_tap_plane", "plant.environment_params.radius_m=0.1", "radius_m"),
        ("contact_tap_plane", "plant.environment_params.tilt_deg=61", "tilt_deg"),
        ("contact_tap_plane", "plant.environment_params.friction=-0.1", "friction"),
    ]
    for scenario, override, key in cases:
        with pytest.raises(ScenarioError) as exc:
            load_scenario(scenario, [override])
        assert key in str(exc.value)
    tap_surface = "disturbances=[{body='surface', start_s=1.0, duration_s=0.01, force_N=[0,0,1]}]"
    with pytest.raises(ScenarioError, match="fixed geometry"):
        loop.build(load_scenario("contact_tap_plane", [tap_surface]))


def test_contact_runs_are_deterministic():
    """Two runs of a contact scenario write the same bits."""
    runs = [loop.run(loop.build(load_scenario("contact_tap_plane", ["duration_s=1.2"])))
            for _ in range(2)]  # fmt: skip
    for key, value in runs[0].arrays.items():
        assert np.array_equal(value, runs[1].arrays[key]), key


@pytest.mark.parametrize(
    ("environment", "sets", "normal"),
    [
        ("contact_cylinder", [], (0.0, 0.0, 1.0)),
        ("contact_cylinder", ["plant.environment_params.radius_m=0.25"], (0.0, 0.0, 1.0)),
        ("contact_step", [], (0.0, 0.0, 1.0)),
        ("contact_bumpy", [], (0.0, 0.0, 1.0)),
        ("contact_plane", ["plant.environment_params.tilt_deg=20"],
         (np.sin(np.radians(20)), 0.0, np.cos(np.radians(20)))),
    ],
)  # fmt: skip
def test_every_shape_is_the_calibrated_spring_where_the_tool_starts(environment, sets, normal):
    """Each shipped contact-rendered shape, pressed at its start (the cylinder's top line, the
    step's lower face, a crest of the bumps, the tilted plane), is k_e within 0.5 % along its
    surface normal there (the tilt turns the plane about world y through the start)."""
    rs = load_scenario("contact_tap_plane", [f"plant.environment={environment}", *sets,
                                             "duration_s=0.9"])  # fmt: skip
    sim = loop.build(rs)
    sim.run()
    m, d = sim.plant.model, sim.plant.data
    assert d.ncon == 1
    f = np.zeros(6)
    mujoco.mj_contactForce(m, d, 0, f)
    assert abs(f[0] / -d.contact.dist[0] / 13000.0 - 1) < 0.005
    frame_normal = d.contact.frame[0][:3]
    assert abs(abs(frame_normal @ np.array(normal)) - 1) < 1e-3, frame_normal


def test_the_surface_law_is_the_same_bits_through_either_tick():
    """The unknown contour through the tick compiled whole (its law's kernel, μ̂ and the
    telemetry in Python after it) and through the general tick: the same arrays."""
    logs = []
    for compiled in (True, False):
        sim = loop.build(load_scenario("contact_contour_cylinder"))
        sim.compiled = compiled
        logs.append(sim.run())
        assert sim.tick_path == ("compiled" if compiled else "general")
    for key, value in logs[0].arrays.items():
        assert np.array_equal(value, logs[1].arrays[key], equal_nan=True), key


def test_the_projected_selection_is_raibert_and_craigs():
    """Along a direction n off the world axes the command is (I − S) f_pos + S f_force with
    S = n nᵀ, and the explicit law integrates only the normal's error S (f_c − f_m): friction
    across n winds nothing up."""
    from ddarm.control.hybrid import explicit_projected, select_projected

    rng = np.random.default_rng(7)
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    S = np.outer(n, n)
    f_pos, f_force, out = rng.normal(size=3), rng.normal(size=3), np.empty(3)
    select_projected(S, f_pos, f_force, out)
    assert np.allclose(out, (np.eye(3) - S) @ f_pos + S @ f_force, rtol=0, atol=1e-12)
    gains = np.zeros((4, 6))
    gains[0, :3], gains[1, :3] = 2000.0, 100.0
    args = [rng.normal(size=3) for _ in range(4)]  # x_ref, x, xd_ref, xd
    q, qd = rng.normal(size=6), rng.normal(size=6)
    f_m = 20.0 * n + 6.0 * np.cross(n, [0.0, 1.0, 0.0])  # a normal force and friction
    b, a = np.array([0.0, 1.0 / 300]), np.array([1.0, -1.0])
    z, integral, f, tau = np.zeros((1, 3)), np.zeros(3), np.empty(3), np.empty(6)
    for _ in range(50):
        explicit_projected(gains, np.zeros(6), *args, q, qd, S, 25.0, n, 0.0, 0.0, 15.0, 10.0,
                           f_m, b, a, z, integral, np.inf, f, tau)  # fmt: skip
    assert np.allclose(integral, (integral @ n) * n, atol=1e-12)  # ∫ S e stays along n
    assert integral @ n == pytest.approx(49 * 5.0 / 300, rel=1e-9)  # T/(z − 1): a tick late
    e_pos = gains[0, :3] * (args[0] - args[1]) + gains[1, :3] * (args[2] - args[3])
    assert np.allclose(S @ f, S @ (15.0 * integral - 10.0 * args[3]), atol=1e-9)
    assert np.allclose((np.eye(3) - S) @ f, (np.eye(3) - S) @ e_pos, atol=1e-9)


def test_a_direction_off_the_axes_is_a_unit_vector_for_a_law_that_selects_it():
    """reference.force.direction takes a unit vector (normalized within 1e-3); a vector of
    another length, axes beside a vector, or a law that selects world axes only, is refused
    with the key."""
    rs = load_scenario("contact_slide", ["reference.force.direction=[0.0, 0.6, -0.8]"])
    assert rs.scenario.reference.force.direction_world == pytest.approx((0.0, 0.6, -0.8))
    for sets, key in (
        (["reference.force.direction=[0.0, 0.0, -0.5]"], "reference.force.direction"),
        (["reference.force.direction=[0.0, 0.6, -0.8]", 'reference.force.axes="z"'],
         "reference.force"),
    ):  # fmt: skip
        with pytest.raises(ScenarioError) as exc:
            load_scenario("contact_slide", sets)
        assert key in str(exc.value)
    with pytest.raises(ScenarioError, match="world axes only"):
        loop.build(load_scenario("contact_slide", [
            "reference.force.direction=[0.0, 0.6, -0.8]", 'controller.preset="impedance_dynamics"',
            "controller.gains={}",
        ]))  # fmt: skip


def test_a_path_that_leaves_the_surface_says_so():
    """A waypoint beyond the contact-rendered plane's footprint (0.8 m square about the start)
    is named when the scenario loads; the shipped contact scenarios stay on their surfaces."""
    from ddarm.plant.environments import PathOffSurfaceWarning

    off = "reference.path.waypoints_world_m=[[0.4, 0.35, 0.3], [-0.1, 0.35, 0.3]]"
    with pytest.warns(PathOffSurfaceWarning, match=r"waypoints_world_m\[1\]"):
        load_scenario("contact_slide", [off])
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", PathOffSurfaceWarning)
        for name in ("contact_slide", "contact_incline", "contact_step", "contact_fast_approach"):
            load_scenario(name)


def test_a_file_whose_stiffness_depends_on_depth_is_warned_of(tmp_path):
    """A mounted surface whose touched geom's solimp runs from d_min to d_max over a width (its
    stiffness then depends on how far the tool presses) gets a DepthDependentStiffnessWarning
    naming the file and the geom; the shipped files do not."""
    import warnings
    from pathlib import Path

    import ddarm
    from ddarm.plant.environments import DepthDependentStiffnessWarning

    soft = Path(ddarm.__file__).parents[2] / "models" / "environments" / "soft.xml"
    if not soft.is_file():  # an installed wheel: the packaged copy
        from ddarm.plant.environments import environment

        soft = environment("soft").path
    text = soft.read_text().replace(
        'solimp="0.99 0.99 0.001 0.5 2"', 'solimp="0.9 0.95 0.001 0.5 2"'
    )
    (tmp_path / "graded.xml").write_text(text)
    with pytest.warns(DepthDependentStiffnessWarning, match="geom 'surface'"):
        loop.build(load_scenario("press_soft", [f'plant.environment="{tmp_path / "graded.xml"}"']))
    with warnings.catch_warnings():
        warnings.simplefilter("error", DepthDependentStiffnessWarning)
        for name in ("soft", "steel_z", "contact_plane", "contact_bumpy"):
            loop.build(load_scenario("press_soft", [f"plant.environment={name}"]))


def test_torsional_friction_keeps_the_sliding_ratio():
    """condim 6 adds torsional and rolling friction (μ times 1 mm): the sliding ratio is still
    μ within 2 %, and a mounted surface refuses the key."""
    log = loop.run(
        loop.build(load_scenario("contact_slide", ["plant.environment_params.condim=6"]))
    )
    assert abs(log.metrics["sliding"]["friction_ratio"] / 0.3 - 1) < 0.02
    with pytest.raises(ScenarioError, match="condim"):
        load_scenario("press_soft", ["plant.environment_params.condim=6"])


def test_inertial_compensation_from_an_accelerometer_needs_one():
    """sensors.inertial_compensation = "accelerometer" without an accelerometer exits with the
    key and the way out."""
    with pytest.raises(ScenarioError, match=r"sensors\.accelerometer = true"):
        load_scenario("contact_fast_approach", [
            'sensors.inertial_compensation="accelerometer"', "sensors.accelerometer=false"
        ])  # fmt: skip
