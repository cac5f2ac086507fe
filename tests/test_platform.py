"""ddarm as a platform: names resolve on a search path, a user's law comes in through every
door (preset, scenario, --controller, entry point, instance) with the provenance of what ran,
a user's environment from a user folder, and the steppable simulation."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import ddarm
from ddarm.control import SHIPPED, LawError, check_contract, resolve_law
from ddarm.core import paths
from ddarm.errors import ScenarioError, UnknownNameError
from ddarm.plant import CoarseTimestepWarning
from ddarm.results.runlog import RunLog
from ddarm.run import loop
from ddarm.scenario import load_scenario
from ddarm.scenario.controllers import validated_gains

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE_LAW = ROOT / "examples" / "pi_force_law.py"
SHORT = {"duration_s": 0.5}


def _ddarm(*args: str, cwd: Path, env: dict[str, str] | None = None):
    return subprocess.run(
        [sys.executable, "-m", "ddarm", *args], cwd=cwd, capture_output=True, text=True,
        env={**os.environ, **(env or {})}, timeout=600, preexec_fn=_ctrl_c_as_at_a_terminal,
    )  # fmt: skip


def _ctrl_c_as_at_a_terminal() -> None:
    """The child takes SIGINT as a terminal's Ctrl-C, even where the suite itself was started
    as a background job, whose children inherit SIGINT ignored (a shell without job control
    does that; Python then installs no KeyboardInterrupt handler)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


# -- names: an explicit path, the current folder, DDARM_PATH, the package ---------------------
def test_names_resolve_current_folder_then_ddarm_path_then_package(tmp_path, monkeypatch):
    """A name resolves: explicit path, the current folder, DDARM_PATH, the package."""
    user, extra = tmp_path / "project", tmp_path / "shared"
    (user / "scenarios").mkdir(parents=True)
    (extra / "scenarios").mkdir(parents=True)
    packaged = ROOT / "scenarios" / "press_soft.toml"
    text = packaged.read_text()
    (user / "scenarios" / "press_soft.toml").write_text(
        text.replace("duration_s = 3.0", "duration_s = 1.25")
    )
    (extra / "scenarios" / "press_soft.toml").write_text(
        text.replace("duration_s = 3.0", "duration_s = 2.5")
    )
    (extra / "scenarios" / "press_other.toml").write_text(
        text.replace('name = "press_soft"', 'name = "press_other"')
    )
    monkeypatch.chdir(user)
    monkeypatch.setenv("DDARM_PATH", str(extra))
    found = paths.available("scenario")
    assert found["press_soft"].origin == "current folder"
    assert found["press_other"].origin == "DDARM_PATH"
    assert found["full_task"].origin == "packaged"
    assert load_scenario("press_soft").scenario.duration_s == 1.25  # the current folder's
    assert load_scenario(str(packaged)).scenario.duration_s == 3.0  # an explicit path wins
    monkeypatch.chdir(tmp_path)
    assert load_scenario("press_soft").scenario.duration_s == 2.5  # then DDARM_PATH's
    monkeypatch.delenv("DDARM_PATH")
    assert load_scenario("press_soft").scenario.duration_s == 3.0  # then the package's
    with pytest.raises(UnknownNameError, match="press_other"):
        load_scenario("press_other")


# -- environments -------------------------------------------------------------------------
def _foam(folder: Path, body: str | None = None) -> Path:
    env = folder / "models" / "environments"
    env.mkdir(parents=True, exist_ok=True)
    text = (ROOT / "models" / "environments" / "soft.xml").read_text()
    text = text.replace('stiffness="13000"', 'stiffness="5000"')
    text = text.replace('data="0.0003333333333333333"', 'data="0.00016666666666666666"')
    text = text.replace("the thesis' modelled surface", "a foam pad")
    if body is not None:
        text = body
    (env / "foam.xml").write_text(text)
    return env / "foam.xml"


def test_a_users_environment_runs_from_a_user_folder(tmp_path, monkeypatch):
    """A self-described environment file in ./models/environments: found by name, its
    recommended step used, its spring in the plant; ddarm list says where it comes from."""
    _foam(tmp_path)
    monkeypatch.chdir(tmp_path)
    rs = load_scenario("press_soft", {"plant.environment": "foam", **SHORT})
    assert rs.timestep_s == pytest.approx(1 / 6000, rel=1e-12)
    sim = loop.Simulation(rs)
    lay, m = sim.plant.layout, sim.plant.model
    assert m.jnt_stiffness[m.dof_jntid[lay.env_dof]] == 5000.0
    assert sim.substeps == 20
    log = sim.run()
    assert log.ok and log.metrics["peak_force_true_N"] > 5.0  # it pressed on the foam
    env = log.summary()["environment"]
    foam_file = tmp_path / "models" / "environments" / "foam.xml"
    assert env == {
        "name": "foam",
        "origin": "current folder",
        "path": str(foam_file),
        "sha256": _sha256(foam_file),
    }
    r = _ddarm("list", "--json", cwd=tmp_path)
    foam = json.loads(r.stdout)["environments"]["foam"]
    assert foam["origin"] == "current folder" and foam["description"].startswith("a foam pad")


def test_an_environment_that_breaks_the_contract_is_named(tmp_path, monkeypatch):
    """An environment file without the contract's body and description is refused by name."""
    path = _foam(tmp_path, "<mujoco><worldbody><body name='plate'/></worldbody></mujoco>")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ScenarioError) as exc:
        load_scenario("press_soft", {"plant.environment": "foam"})
    text = str(exc.value)
    assert str(path) in text and "'surface'" in text and "ddarm_description" in text


def test_steel_takes_its_recommended_step_and_a_coarser_one_warns():
    """An unset step is the environment's recommended one; a coarser one warns."""
    rs = load_scenario("press_soft", {"plant.environment": "steel_z"})
    assert rs.timestep_s == 1 / 12000
    with pytest.warns(CoarseTimestepWarning, match="steel_z"):
        load_scenario("press_soft", {"plant.environment": "steel_z", "plant.timestep_s": 1 / 3000})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load_scenario("press_soft").timestep_s == 1 / 3000  # soft: no warning


def test_the_cli_prints_the_coarse_step_warning(tmp_path):
    """ddarm run prints the coarse-step warning as a warning: line."""
    r = _ddarm(
        "run", "press_soft", "--set", "plant.environment=steel_z", "--set", "duration_s=0.2",
        "--set", "plant.timestep_s=0.0003333333333333333", "--out", str(tmp_path), "--no-plots",
        cwd=tmp_path,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "warning:" in r.stderr and "coarser than the 'steel_z'" in r.stderr


# -- the law contract and registry ------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_every_shipped_law_meets_the_contract(name, arm_model):
    """Each shipped law is found by name and built the one way the contract says."""
    cls = SHIPPED[name]
    assert check_contract(cls, name) is cls and cls.law == name
    assert resolve_law(name).cls is cls
    if name == "supervisor":  # its phases come from the scenario layer
        with pytest.raises(ValueError, match="resolved"):
            cls(cls.Gains(), 1 / 300, arm_model)
        return
    law = cls(cls.Gains(), 1 / 300, arm_model if cls.needs_arm else None)
    law.reset()
    assert law.gains == cls.Gains()


def test_bad_law_specs_say_what_is_wrong(tmp_path):
    """Bad law specs: unknown name, missing file, not a Controller, no class, import error."""
    with pytest.raises(UnknownNameError, match="integral"):
        resolve_law("no_such_law")
    with pytest.raises(LawError, match="no such file"):
        resolve_law(str(tmp_path / "missing.py") + ":Law")
    (tmp_path / "notalaw.py").write_text("class Law:\n    pass\n")
    with pytest.raises(LawError, match=r"not a subclass of ddarm\.Controller"):
        resolve_law(f"{tmp_path / 'notalaw.py'}:Law")
    with pytest.raises(LawError, match="no attribute 'Nope'"):
        resolve_law(f"{EXAMPLE_LAW}:Nope")
    (tmp_path / "broken.py").write_text("raise RuntimeError('boom')\n")
    with pytest.raises(LawError, match="boom"):
        resolve_law(f"{tmp_path / 'broken.py'}:Law")
    r = _ddarm("run", "press_soft", "--controller", "no_such_law", cwd=tmp_path)
    assert r.returncode == 2 and "unknown law 'no_such_law'" in r.stderr
    assert "Traceback" not in r.stderr


# -- a user's law through every door ----------------------------------------------------------
def test_a_preset_names_a_users_law_relative_to_itself(tmp_path, monkeypatch):
    """A preset's law file resolves against the preset's folder; provenance names it."""
    (tmp_path / "laws").mkdir()
    shutil.copy(EXAMPLE_LAW, tmp_path / "laws" / "pi.py")
    (tmp_path / "controllers").mkdir()
    (tmp_path / "controllers" / "my_pi.toml").write_text(
        'law = "../laws/pi.py:PIForceLaw"\ndescription = "my PI"\n[gains]\nk_fp = 0.1\n'
    )
    monkeypatch.chdir(tmp_path)
    rs = load_scenario("ch6_fig6_2_integral", {"controller": {"preset": "my_pi"}, **SHORT})
    assert rs.law.cls.__name__ == "PIForceLaw" and rs.gains.k_fp == 0.1
    assert rs.law.spec == f"{(tmp_path / 'laws' / 'pi.py').resolve()}:PIForceLaw"
    log = ddarm.simulate(rs)
    assert log.ok
    law = log.summary()["law"]
    assert law["preset"] == "my_pi" and law["law"] == "pi_example"
    assert law["source_sha256"] == _sha256(tmp_path / "laws" / "pi.py")


def test_a_scenario_names_a_law_directly(tmp_path):
    """A scenario's controller.law runs that law with its default gains."""
    sc = (ROOT / "scenarios" / "ch6_fig6_2_integral.toml").read_text()
    shutil.copy(EXAMPLE_LAW, tmp_path / "pi.py")
    start = sc.index("[controller]")
    end = sc.index("\n[", start + 1)
    sc = sc[:start] + '[controller]\nlaw = "pi.py:PIForceLaw"\n' + sc[end:]
    (tmp_path / "mine.toml").write_text(sc)
    rs = load_scenario(tmp_path / "mine.toml", SHORT)
    assert rs.law.cls.law == "pi_example" and rs.preset is None
    assert rs.gains == rs.law.cls.Gains()  # the law's defaults


def test_cli_controller_override_records_what_ran(tmp_path):
    """--controller FILE:Class replaces the scenario's law; --set reaches its gains; the
    summary, the scenario hash and the recording name the law that ran."""
    out = tmp_path / "out"
    args = ["run", "ch6_fig6_2_integral", "--set", "duration_s=0.5", "--json", "--no-plots"]
    own = json.loads(_ddarm(*args, "--out", str(out / "own"), cwd=tmp_path).stdout)
    r = _ddarm(
        *args, "--controller", str(EXAMPLE_LAW.relative_to(ROOT)) + ":PIForceLaw",
        "--set", "controller.gains.k_fp=0.05", "--out", str(out / "pi"),
        "--rrd", str(out / "pi.rrd"), cwd=ROOT,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["law"]["spec"] == f"{EXAMPLE_LAW}:PIForceLaw" and s["law"]["law"] == "pi_example"
    assert s["law"]["source_sha256"] == _sha256(EXAMPLE_LAW)
    assert s["resolved_scenario"]["controller"]["gains"]["k_fp"] == 0.05
    assert own["law"]["law"] == "integral" and own["scenario_hash"] != s["scenario_hash"]
    # the recording's controller document and properties are the summary's (test_recording
    # reads the recording back); here: what they are built from names the law that ran
    from ddarm.viz import recording

    logged: dict[str, object] = {}

    class Rec:
        def log(self, entity, value, static=False):
            logged[entity] = value

        def send_recording_name(self, name):
            pass

        def send_property(self, name, values):
            logged[name] = values

    log = RunLog.load(out / "pi")
    recording._gains_document(Rec(), log)  # type: ignore[arg-type]
    recording._properties(Rec(), log)  # type: ignore[arg-type]
    text = str(logged["/controller"].text.as_arrow_array().to_pylist())  # type: ignore[attr-defined]
    assert _sha256(EXAMPLE_LAW) in text and f"{EXAMPLE_LAW}:PIForceLaw" in text
    assert (out / "pi.rrd").stat().st_size > 0


def test_an_installed_package_registers_a_law_by_entry_point(tmp_path):
    """A law registered under the ddarm.laws entry point is listed and runs by name."""
    site = tmp_path / "site"
    (site / "my_laws").mkdir(parents=True)
    shutil.copy(EXAMPLE_LAW, site / "my_laws" / "pi.py")
    (site / "my_laws" / "__init__.py").write_text("")
    info = site / "my_laws-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: my-laws\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[ddarm.laws]\nmy_pi = my_laws.pi:PIForceLaw\n")
    env = {"PYTHONPATH": str(site)}
    r = _ddarm("list", "--json", cwd=tmp_path, env=env)
    assert json.loads(r.stdout)["laws"]["my_pi"]["origin"] == "entry point my_laws.pi:PIForceLaw"
    r = _ddarm(
        "run", "ch6_fig6_2_integral", "--controller", "my_pi", "--set", "duration_s=0.3",
        "--json", "--no-plots", "--out", str(tmp_path / "o"), cwd=tmp_path, env=env,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["law"]["spec"] == "my_pi"


def test_simulate_takes_an_instance_and_names_it():
    """simulate(controller=instance, class or preset) runs it and names it in provenance."""
    from ddarm.scenario.load import load_scenario as load

    module = resolve_law(f"{EXAMPLE_LAW}:PIForceLaw")
    law = module.cls(module.cls.Gains(k_fp=0.1))
    rs = load("ch6_fig6_2_integral", SHORT)
    log = ddarm.simulate(rs, controller=law)
    own = ddarm.simulate(rs)
    assert log.ok and log.summary()["law"]["class"].endswith("PIForceLaw")
    assert log.scenario["controller"]["gains"]["k_fp"] == 0.1
    assert log.scenario_hash != own.scenario_hash
    assert not np.array_equal(log.arrays["force_meas_N"], own.arrays["force_meas_N"])
    # a law class, and a preset by name (the thesis' gains)
    assert ddarm.simulate(rs, controller=module.cls).summary()["law"]["law"] == "pi_example"
    assert ddarm.simulate(rs, controller="impact").summary()["law"]["preset"] == "impact"


def test_a_sweep_runs_a_users_law_in_its_workers(tmp_path):
    """Sweep workers import a user's law by its spec; rows name it."""
    r = _ddarm(
        "sweep", "ch6_fig6_2_integral", "--controller", f"{EXAMPLE_LAW}:PIForceLaw",
        "--grid", "controller.gains.k_fp=0.05,0.1", "--set", "duration_s=0.3", "--workers", "2",
        "--json", "--no-figures", cwd=tmp_path,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    assert [row["controller.gains.k_fp"] for row in rows] == [0.05, 0.1]
    assert all(row["status"] == "ok" for row in rows)
    assert {row["law"] for row in rows} == {f"{EXAMPLE_LAW}:PIForceLaw"}


# -- the public API -------------------------------------------------------------------------
def test_the_public_api_names():
    """ddarm.__all__ holds the public API the issue lists."""
    for name in (
        "load_scenario", "simulate", "RunLog", "Simulation", "Controller", "Observation",
        "Command", "ReferenceSample", "ForceProfile", "PositionPath",
    ):  # fmt: skip
        assert name in ddarm.__all__ and getattr(ddarm, name) is not None


def test_load_scenario_takes_a_dict_or_a_list_of_overrides():
    """Dict and KEY=VALUE overrides give the same scenario; a bare string is refused."""
    a = load_scenario("press_soft", {"duration_s": 1.5, "controller.gains.k_ff": 0.5})
    b = load_scenario("press_soft", ["duration_s=1.5", "controller.gains.k_ff=0.5"])
    assert a.hash() == b.hash() and a.gains.k_ff == 0.5
    with pytest.raises(TypeError, match="dict or a list"):
        load_scenario("press_soft", "duration_s=1")  # type: ignore[arg-type]


def test_runlog_saves_and_loads_with_str_paths(tmp_path):
    """RunLog.save and RunLog.load take str paths and round-trip the arrays."""
    log = ddarm.simulate("press_soft", out=str(tmp_path / "run"))
    back = RunLog.load(str(tmp_path / "run"))
    assert set(back.arrays) == set(log.arrays)
    for k, v in log.arrays.items():
        assert np.array_equal(back.arrays[k], v), k
    assert back.scenario_hash == log.scenario_hash and back.metrics == json.loads(
        json.dumps(log.metrics, default=float)
    )
    with pytest.raises(ddarm.InputError, match="not a saved run"):
        RunLog.load(tmp_path)


# -- the steppable simulation ---------------------------------------------------------------
def test_stepping_gives_the_bits_of_a_run():
    """Stepping tick by tick gives the bits of run(); a done run refuses to step."""
    rs = load_scenario("ch6_fig6_13_impact_transition", {"duration_s": 1.0})
    whole = loop.Simulation(rs).run()
    sim = loop.Simulation(rs)
    obs = sim.reset()
    steps = 0
    while obs is not None:
        obs = sim.step()
        steps += 1
    assert steps == sim.n_ticks and sim.done
    stepped = sim.log()
    for k in whole.arrays:
        assert np.array_equal(whole.arrays[k], stepped.arrays[k]), k
    assert whole.switches == stepped.switches
    with pytest.raises(RuntimeError, match="done"):
        sim.step()


def test_an_outside_agent_commands_the_force():
    """step(command): the agent's command reaches the motors exactly as the law's would."""
    rs = load_scenario("ch6_fig6_2_integral", {"duration_s": 0.5})
    whole = loop.Simulation(rs).run()
    sim = loop.Simulation(rs)
    agent = rs.make_controller(sim.arm)  # an outside copy of the same law
    obs = sim.reset()
    sim.external_mode = agent.mode
    k = 0
    while obs is not None:
        obs = sim.step(agent.compute(obs, sim.reference_schedule.sample(k)))
        k += 1
    for key in whole.arrays:
        assert np.array_equal(whole.arrays[key], sim.log().arrays[key]), key


def test_reset_with_a_seed_draws_new_noise_and_repeats_it():
    """reset(seed) draws the sensor noise anew; the same seed repeats it."""
    rs = load_scenario("press_soft", {"duration_s": 0.3})
    sim = loop.Simulation(rs)
    a = sim.run().arrays["force_meas_N"]
    sim.reset(seed=7)
    b = sim.run()
    sim.reset(seed=7)
    c = sim.run()
    assert b.seed == 7 and np.array_equal(b.arrays["force_meas_N"], c.arrays["force_meas_N"])
    assert not np.array_equal(a, b.arrays["force_meas_N"])
    sim.reset(seed=0)
    assert np.array_equal(a, sim.run().arrays["force_meas_N"])


def test_a_log_mid_run_holds_the_ticks_so_far():
    """log() mid-run holds the ticks done."""
    sim = loop.Simulation(load_scenario("press_soft", {"duration_s": 0.3}))
    for _ in range(10):
        sim.step()
    assert sim.tick == 10 and len(sim.log().arrays["t_s"]) == 10


def test_examples_run(tmp_path):
    """The examples: a PI law in its own file, and the script that runs it beside the shipped
    integral law and plots both."""
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "compare_laws.py"), str(tmp_path / "cmp.png")],
        cwd=tmp_path, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "cmp.png").stat().st_size > 10_000
    assert "PIForceLaw" in r.stdout and "law integral" in r.stdout


def test_replace_keeps_a_resolved_scenario_frozen():
    """A resolved scenario is a frozen value: replace() makes another."""
    rs = load_scenario("press_soft")
    assert replace(rs, preset="x").preset == "x" and rs.preset == "open_loop_force"


# -- sensor models --------------------------------------------------------------------------
def test_ideal_sensors_report_the_true_state_and_force():
    """sensors.model = "ideal": the controller's readings are the plant's true joint state and
    the true spring force at every tick (no quantization, window, sampling or noise)."""
    rs = load_scenario("ch6_fig6_2_integral", {"duration_s": 0.5, "sensors.model": "ideal"})
    log = ddarm.simulate(rs)
    a = log.arrays
    assert log.ok and log.summary()["sensor_model"] == "ideal"
    np.testing.assert_array_equal(a["q_meas"], a["q"])
    np.testing.assert_array_equal(a["qd_meas"], a["qd"])
    np.testing.assert_allclose(a["force_meas_world_N"], a["force_true_world_N"], atol=1e-9)
    assert np.all(a["force_age_s"] == 0.0)
    dd = ddarm.simulate(load_scenario("ch6_fig6_2_integral", {"duration_s": 0.5}))
    assert not np.array_equal(dd.arrays["q_meas"], dd.arrays["q"])  # the resolvers quantize


def test_a_users_sensor_model_through_the_api():
    """A factory passed to Simulation builds the sensors (again on a reseeding reset); the
    summary names it; a force bias shows in the true force integral control settles to."""
    from ddarm.sensing import SensorSuite, dd_arm_sensors

    calls = []

    class Biased(SensorSuite):
        def observe(self, k, t_s):
            obs = super().observe(k, t_s)
            obs.f_world_N[2] -= 0.5  # reads 0.5 N too much along -z, into the surface
            return obs

    def biased(setup):
        calls.append(setup.seed)
        s = dd_arm_sensors(setup)
        return Biased(s.arm, s.resolvers, s.velocity, s.force, setup.model.opt.gravity)

    rs = load_scenario("ch6_fig6_2_integral", {"duration_s": 2.0})
    sim = loop.Simulation(rs, sensors=biased)
    log = sim.run()
    assert log.summary()["sensor_model"].endswith("biased")
    own = ddarm.simulate(rs)
    shift = own.metrics["steady_force_true_N"] - log.metrics["steady_force_true_N"]
    assert shift == pytest.approx(0.5, abs=0.1)  # integral control holds the biased reading
    sim.reset(seed=4)
    assert calls == [rs.scenario.seed, 4]


# -- a user's law that misbehaves -------------------------------------------------------------
BAD_LAWS = """
import os
import signal
from dataclasses import dataclass, field

import numpy as np

import ddarm


@dataclass(frozen=True)
class G:
    k_p: float = 0.3
    position: ddarm.PositionGains = field(default_factory=ddarm.PositionGains)


class Short(ddarm.HybridController):
    law = "short"
    Gains = G

    def force_command(self, obs, ref, f_c):
        return np.zeros(2)


class Boom(ddarm.HybridController):
    law = "boom"
    Gains = G

    def force_command(self, obs, ref, f_c):
        if ref.t_s > 0.1:
            raise ZeroDivisionError("a bug in the law")
        return f_c


class Interrupt(ddarm.HybridController):
    law = "interrupt"
    Gains = G

    def force_command(self, obs, ref, f_c):
        if ref.t_s > 0.1:
            os.kill(os.getpid(), signal.SIGINT)  # as Ctrl-C would
        return f_c


@dataclass(frozen=True)
class NoPosition:
    k_p: float = 0.3


class NoPos(ddarm.HybridController):
    law = "nopos"
    Gains = NoPosition

    def force_command(self, obs, ref, f_c):
        return f_c
"""


@pytest.fixture
def bad_laws(tmp_path: Path) -> Path:
    (tmp_path / "bad.py").write_text(BAD_LAWS)
    return tmp_path


def _run_bad(folder: Path, cls: str, *extra: str):
    return _ddarm(
        "run", "ch6_fig6_2_integral", "--controller", f"bad.py:{cls}", "--set", "duration_s=0.5",
        "--out", str(folder / cls), "--json", "--no-plots", *extra, cwd=folder,
    )  # fmt: skip


def test_a_users_gains_refuse_unknown_keys(bad_laws):
    """A user's law's gains refuse unknown keys (exit 2), as the shipped laws' do."""
    r = _run_bad(bad_laws, "Short", "--set", "controller.gains.k_q=1")
    assert r.returncode == 2 and "controller.gains.k_q: unknown key" in r.stderr
    assert "expected one of: k_p, position" in r.stderr


@pytest.mark.parametrize(
    ("cls", "fragment"),
    [
        ("Short", "ValueError: Short.force_command must return an array of shape (3,), got (2,)"),
        ("Boom", "ZeroDivisionError: a bug in the law"),
    ],
)
def test_a_law_that_fails_stops_the_run_and_keeps_its_log(bad_laws, cls, fragment):
    """A law that raises or returns a wrong shape fails the run (exit 1) with its partial log."""
    r = _run_bad(bad_laws, cls)
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert fragment in r.stderr
    summary = json.loads((bad_laws / cls / "summary.json").read_text())
    assert summary["status"] == "failed" and fragment in summary["error"]
    ticks = len(RunLog.load(bad_laws / cls).arrays["t_s"])
    assert ticks == (0 if cls == "Short" else 31)  # every tick before the failing one


def test_an_interrupted_run_keeps_its_ticks_and_exits_130(bad_laws):
    """Ctrl-C during a run writes the ticks done and exits 130."""
    r = _run_bad(bad_laws, "Interrupt")
    assert r.returncode == 130 and "interrupted at t = " in r.stderr
    assert "Traceback" not in r.stderr
    summary = json.loads((bad_laws / "Interrupt" / "summary.json").read_text())
    assert summary["status"] == "failed" and summary["sim_time_s"] > 0.1


def test_a_law_that_breaks_its_contract_is_bad_input(bad_laws):
    """A law that breaks its contract, or a .py spec without a class, is bad input (exit 2)."""
    r = _run_bad(bad_laws, "NoPos")
    assert r.returncode == 2 and "needs a field 'position: PositionGains'" in r.stderr
    assert "Traceback" not in r.stderr
    r = _ddarm("run", "press_soft", "--controller", "bad.py", cwd=bad_laws)
    assert r.returncode == 2 and "needs its class too, e.g. bad.py:MyLaw" in r.stderr


def test_a_law_named_by_an_override_resolves_from_the_current_folder(bad_laws, monkeypatch):
    """A law file named by an override resolves from the current folder."""
    monkeypatch.chdir(bad_laws)
    rs = load_scenario("ch6_fig6_2_integral", {"controller": {"law": "bad.py:Boom"}})
    assert rs.law.spec == f"{(bad_laws / 'bad.py').resolve()}:Boom"


def test_an_outside_command_of_the_wrong_shape_is_refused():
    """An outside agent's command of the wrong shape fails the run before the motors."""
    sim = loop.Simulation(load_scenario("press_soft", SHORT))
    sim.reset()
    with pytest.raises(
        ddarm.RunFailedError, match=r"tau_joint_Nm must be an array of shape \(6,\)"
    ):
        sim.step(ddarm.Command(np.zeros(3), np.zeros(3)))
    assert sim.done and len(sim.log().arrays["t_s"]) == 0


def test_a_ddarm_path_entry_that_holds_no_search_folder_is_named(tmp_path, monkeypatch):
    """An unknown name's error names DDARM_PATH entries that hold no search folder."""
    (tmp_path / "scenarios").mkdir()
    monkeypatch.setenv("DDARM_PATH", str(tmp_path / "scenarios"))  # the folder itself: wrong
    with pytest.raises(UnknownNameError) as exc:
        load_scenario("no_such_scenario")
    assert "these hold none" in str(exc.value) and str(tmp_path / "scenarios") in str(exc.value)


def test_list_marks_invalid_entries(tmp_path):
    """ddarm list --json marks a broken preset invalid."""
    (tmp_path / "controllers").mkdir()
    (tmp_path / "controllers" / "broken.toml").write_text('law = "no_such_law"\n')
    items = json.loads(_ddarm("list", "--json", cwd=tmp_path).stdout)
    assert items["controllers"]["broken"]["valid"] is False
    assert items["controllers"]["integral"]["valid"] is True


# -- provenance follows what ran (review findings) ----------------------------------------------
def test_replacing_the_controller_names_it():
    """Assigning sim.controller makes the summary and the hash name the law that ran."""
    from ddarm.control import IntegralForceController

    sim = loop.build(load_scenario("press_soft", SHORT))
    own_hash = sim.resolved.hash()
    sim.controller = IntegralForceController()
    log = sim.run()
    assert log.summary()["law"]["law"] == "integral" and log.scenario_hash != own_hash


def test_an_outside_agent_is_named_as_the_law():
    """Runs with commands from outside record an outside agent, not the scenario's law."""
    rs = load_scenario("press_soft", SHORT)
    sim = loop.Simulation(rs)
    agent = rs.make_controller(sim.arm)
    obs = sim.reset()
    for k in range(5):
        obs = sim.step(agent.compute(obs, sim.reference_schedule.sample(k)))
    law = sim.log().scenario["controller"]
    assert law["law"] == "outside agent" and law["external_ticks"] == 5
    assert sim.log().scenario_hash != rs.hash()


def test_a_law_built_for_another_period_is_refused():
    """A law instance discretized at another loop period is refused, not run wrongly."""
    from ddarm.control import IntegralForceController

    rs = load_scenario("ch6_fig6_2_integral", {"loop.rate_hz": 150, **SHORT})
    with pytest.raises(ddarm.InputError, match=r"period_s = 0\.00333333 s; .* 150 Hz"):
        ddarm.simulate(rs, controller=IntegralForceController())
    assert ddarm.simulate(rs, controller=IntegralForceController(period_s=1 / 150)).ok


def test_a_user_sensor_model_changes_the_scenario_hash():
    """The sensor factory is part of what ran: in resolved_scenario and the hash."""
    from ddarm.sensing import dd_arm_sensors

    def mine(setup):
        return dd_arm_sensors(setup)

    rs = load_scenario("press_soft", SHORT)
    log = loop.Simulation(rs, sensors=mine).run()
    assert log.scenario["sensors"]["model"].endswith("mine")
    assert log.scenario_hash != rs.hash()


def test_an_edited_law_file_runs_and_hashes_as_edited(tmp_path):
    """A law file edited between two runs in one process: the new code runs, and its
    SHA-256 is the new file's."""
    law = tmp_path / "law.py"
    law.write_text(EXAMPLE_LAW.read_text())
    rs = load_scenario("ch6_fig6_2_integral", SHORT)
    first = ddarm.simulate(rs, controller=f"{law}:PIForceLaw")
    law.write_text(EXAMPLE_LAW.read_text().replace("k_fp: float = 0.2", "k_fp: float = 0.0"))
    second = ddarm.simulate(rs, controller=f"{law}:PIForceLaw")
    assert second.summary()["law"]["source_sha256"] == _sha256(law)
    assert first.summary()["law"]["source_sha256"] != _sha256(law)
    assert second.scenario["controller"]["gains"]["k_fp"] == 0.0


def test_run_passes_ctrl_c_on_and_keeps_the_ticks(monkeypatch):
    """Ctrl-C in run(): it stops, KeyboardInterrupt goes on, log() holds the ticks done."""
    sim = loop.Simulation(load_scenario("press_soft", SHORT))
    calls = 0

    def interrupt(k, n):
        nonlocal calls
        calls += 1
        if calls == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        sim.run(progress=interrupt)
    log = sim.log()
    assert isinstance(log.error, ddarm.RunFailedError) and "interrupted" in str(log.error)
    assert 0 < len(log.arrays["t_s"]) < sim.n_ticks


def test_a_saved_run_keeps_its_versions(tmp_path):
    """RunLog.load then save keeps the versions and commit it was made with."""
    log = ddarm.simulate("press_soft", out=tmp_path / "a")
    back = RunLog.load(tmp_path / "a")
    back = replace(back, versions={**back.versions, "ddarm": "9.9"})
    back.save(tmp_path / "b")
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["versions"]["ddarm"] == "9.9"
    assert back.git_commit == log.git_commit


def test_files_a_scenario_names_resolve_against_its_folder(tmp_path, monkeypatch):
    """A supervisor's phase preset and an environment file given relative to the scenario's
    folder are found from any current folder."""
    exp = tmp_path / "exp"
    exp.mkdir()
    _foam(exp)
    shutil.copy(exp / "models" / "environments" / "foam.xml", exp / "foam.xml")
    (exp / "my_contact.toml").write_text('law = "integral"\n[gains]\nk_fi = 10.0\n')
    sc = (ROOT / "scenarios" / "ch6_fig6_13_impact_transition.toml").read_text()
    (exp / "sup.toml").write_text(sc)
    monkeypatch.chdir(tmp_path)
    rs = load_scenario(
        exp / "sup.toml",
        ['plant.environment="foam.xml"', 'controller.gains.contact="my_contact.toml"'],
    )
    assert rs.scenario.plant.environment == str((exp / "foam.xml").resolve())
    assert rs.gains.phases[2].gains.k_fi == 10.0


def test_a_direction_the_environment_is_not_pressed_along_warns():
    """press_soft's -z reference on the +x angle-iron face warns."""
    with pytest.warns(ddarm_plant().EnvironmentMismatchWarning, match=r"'\+x'"):
        load_scenario("press_soft", {"plant.environment": "steel_x"})


def ddarm_plant():
    import ddarm.plant

    return ddarm.plant


def test_the_api_takes_names_and_law_classes():
    """Simulation takes a scenario name; simulate takes a supervisor class (its phases are
    resolved); a planar scenario refuses --controller."""
    from ddarm.control import Supervisor

    assert loop.Simulation("press_soft").resolved.scenario.name == "press_soft"
    rs = load_scenario("ch6_fig6_13_impact_transition", {"duration_s": 0.3})
    assert ddarm.simulate(rs, controller=Supervisor).summary()["law"]["law"] == "supervisor"
    r = _ddarm("run", "ch7_fig7_15_superquadric", "--controller", "integral", cwd=ROOT)
    assert r.returncode == 2 and "takes no law" in r.stderr


# -- the seams the loop and the linearization go through ----------------------------------------
def test_steel_z_press_keeps_contact_at_its_recommended_step():
    """press_soft on steel_z, the step unset: run at the steel file's 1/12000 s, it no longer
    loses contact (at 1/3000 s it lost it 63 times and still said ok)."""
    log = ddarm.simulate(load_scenario("press_soft", {"plant.environment": "steel_z"}))
    assert log.summary()["physics_timestep_s"] == 1 / 12000
    assert log.ok and log.metrics["contact_losses"] <= 2 and log.metrics["stable"]


def test_the_loop_acts_through_the_plant():
    """Every tick's command reaches the motors through Plant.actuate (the one actuation path)."""
    sim = loop.Simulation(load_scenario("press_soft", SHORT))
    calls = 0
    actuate = sim.plant.actuate

    def counted(*args):  # type: ignore[no-untyped-def]
        nonlocal calls
        calls += 1
        actuate(*args)

    sim.plant.actuate = counted  # type: ignore[method-assign]
    sim.run()
    assert calls == sim.n_ticks


def test_the_linearization_uses_ideal_sensors_and_the_plants_torque(monkeypatch):
    """linearize_in_contact closes the law through the IdealSensors class and maps it by
    Plant.torque, not by a path of its own."""
    from ddarm.sensing import IdealSensors
    from ddarm.studies import linearize

    reads = torques = 0
    read, torque = IdealSensors.read, None

    def counted_read(self, *args, **kw):  # type: ignore[no-untyped-def]
        nonlocal reads
        reads += 1
        return read(self, *args, **kw)

    monkeypatch.setattr(IdealSensors, "read", counted_read)
    sim = loop.Simulation(load_scenario("press_soft"))
    torque = sim.plant.torque

    def counted_torque(*args):  # type: ignore[no-untyped-def]
        nonlocal torques
        torques += 1
        return torque(*args)

    sim.plant.torque = counted_torque  # type: ignore[method-assign]
    lin = linearize.linearize_in_contact(sim, settle_s=0.05)
    assert reads == torques > 0 and len(lin.poles) == 2 * sim.plant.model.nv


def test_a_law_is_its_gains_and_its_compute():
    """No shipped law writes a constructor or repeats the gains' config: the base class
    builds every law (its setup() hook builds the law's own state) and @ddarm.gains makes a
    frozen dataclass whose tables refuse unknown keys. A law of a few lines runs, and its
    gains are checked as a shipped law's are."""
    for name, cls in SHIPPED.items():
        assert "__init__" not in cls.__dict__, name
    control = Path(ddarm.__file__).parent / "control"
    repeated = [p.name for p in control.glob("*.py")
                if p.name != "gains.py" and "__pydantic_config__" in p.read_text()]  # fmt: skip
    assert repeated == []

    @ddarm.gains
    class HoldGains:
        kp_N_per_m: float = 500.0

    class Hold(ddarm.Controller):
        law = "hold_test"
        Gains = HoldGains

        def setup(self) -> None:
            self.x0: np.ndarray | None = None

        def compute(self, obs, ref):
            if self.x0 is None:
                self.x0 = obs.x_tool_world_m.copy()
            return ddarm.Command(
                self.gains.kp_N_per_m * (self.x0 - obs.x_tool_world_m), np.zeros(6)
            )

    with pytest.raises(dataclasses.FrozenInstanceError):
        HoldGains().kp_N_per_m = 1.0  # type: ignore[misc]
    log = ddarm.simulate(ddarm.load_scenario("press_soft", {"duration_s": 0.2}), controller=Hold)
    assert log.ok and np.isfinite(log.arrays["x_tool_world_m"]).all()
    ref = ddarm.control.ref_of(Hold, "hold_test")
    with pytest.raises(ScenarioError, match=r"gains\.kd: unknown key"):
        validated_gains(ref, {"kd": 1.0}, "test", "gains")
    with pytest.raises(ScenarioError, match=r"gains\.kp_N_per_m: expected a number"):
        validated_gains(ref, {"kp_N_per_m": "3"}, "test", "gains")
