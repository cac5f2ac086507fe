"""Scenario validation: unknown keys, wrong types, out-of-range values, overrides, and the
command line's exit codes and messages."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ddarm.errors import InputError, ScenarioError, UnknownNameError
from ddarm.planar import load_planar_scenario
from ddarm.scenario import available_scenarios, load_scenario, scenario_kind


@pytest.mark.parametrize("name", sorted(available_scenarios()))
def test_every_shipped_scenario_validates(name):
    """Each file in scenarios/ loads and resolves its controller (or, for the chapter-7
    planar arms, validates as a planar scenario)."""
    if scenario_kind(name) == "planar":
        assert load_planar_scenario(name).name == name
        return
    rs = load_scenario(name)
    assert rs.scenario.name == name


@pytest.mark.parametrize(
    ("override", "key", "fragment"),
    [
        (
            'plant.enviroment="soft"',
            "plant.enviroment",
            "unknown key (did you mean 'environment' or",
        ),
        ('duration_s="long"', "duration_s", "valid number"),
        ("duration_s=-1", "duration_s", "greater than 0"),
        ("controller.gains.kv_Ns_per_m=-3", "controller.gains.kv_Ns_per_m", "must be in [0, 1000]"),
        ("controller.gains.kq=1", "controller.gains.kq", "expected one of: k_ff, kv_Ns_per_m"),
        ('plant.environment="glass"', "plant.environment", "expected one of none, contact_"),
        ("sensors.velocity_cycles=[5,5,5,3,3,0]", "sensors.velocity_cycles", "[1, 100]"),
        ("loop.rate_hz=700", "(top level)", "whole number of substeps"),
    ],
)
def test_bad_values_name_the_key(override, key, fragment):
    """A bad override is rejected with the key path and what was expected."""
    with pytest.raises(ScenarioError) as exc:
        load_scenario("press_soft", [override])
    keys = [k for k, _ in exc.value.problems]
    assert any(k.startswith(key) for k in keys), keys
    assert fragment in str(exc.value)
    assert "press_soft.toml" in str(exc.value)


def test_override_value_types():
    """--set values are read as TOML (numbers, booleans, arrays) and otherwise as strings."""
    rs = load_scenario(
        "press_soft",
        [
            "duration_s=1.5",
            "plant.ideal=true",
            "plant.environment=steel_z",
            "start.tool_world_m=[0.4,0.35,0.31]",
        ],
    )
    assert rs.scenario.duration_s == 1.5 and rs.scenario.plant.ideal
    assert rs.scenario.plant.environment == "steel_z"
    assert rs.scenario.start.tool_world_m == (0.4, 0.35, 0.31)


def test_unknown_scenario_lists_valid_names():
    """An unknown scenario name lists the shipped ones."""
    with pytest.raises(UnknownNameError) as exc:
        load_scenario("no_such_scenario")
    assert "press_soft" in str(exc.value)


def test_unknown_key_in_file_names_file(tmp_path: Path):
    """An unknown key in a scenario file is reported with that file's path."""
    p = tmp_path / "bad.toml"
    p.write_text('name = "bad"\nduration_s = 1.0\n[plant]\nstifness = 3\n')
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    assert str(p) in str(exc.value) and "plant.stifness" in str(exc.value)


def _ddarm(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "ddarm", *args], capture_output=True, text=True, timeout=300
    )


def test_cli_bad_input_exits_2_without_traceback(tmp_path: Path):
    """Bad input: exit code 2, a message on stderr naming the key, no traceback, no stdout."""
    r = _ddarm("run", "press_soft", "--set", "loop.rate_hz=-5", "--out", str(tmp_path), "--json")
    assert r.returncode == 2
    assert "loop.rate_hz" in r.stderr and "Traceback" not in r.stderr
    assert r.stdout == ""
    r = _ddarm("run", str(tmp_path / "missing.toml"))
    assert r.returncode == 2 and "missing.toml" in r.stderr and "Traceback" not in r.stderr


def test_cli_run_json_writes_outputs(tmp_path: Path):
    """`ddarm run --json` prints one JSON object and writes run.npz, summary.json and plots."""
    r = _ddarm("run", "press_soft", "--set", "duration_s=0.5", "--out", str(tmp_path), "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["status"] == "ok" and summary["scenario"] == "press_soft"
    for key in ("scenario_hash", "seed", "versions", "real_time_factor", "metrics", "git_commit"):
        assert key in summary
    assert (tmp_path / "run.npz").is_file() and (tmp_path / "summary.json").is_file()
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == [
        "force.png",
        "position.png",
        "velocity.png",
    ]


def test_cli_unstable_run_exits_1_and_keeps_partial_log(tmp_path: Path):
    """An unstable run exits 1, says when and where it failed, and writes its partial log."""
    r = _ddarm(
        "run", "press_soft", "--set", 'plant.integrator="RK4"', "--out", str(tmp_path), "--json"
    )
    assert r.returncode == 1
    assert "unstable" in r.stderr and "Traceback" not in r.stderr
    summary = json.loads(r.stdout)
    assert summary["status"] == "failed" and "unstable" in summary["error"]
    import numpy as np

    with np.load(tmp_path / "run.npz") as z:
        assert 0 < len(z["t_s"]) < 900


def test_cli_list_json():
    """`ddarm list --json` names every scenario, controller, model, environment and tool."""
    r = _ddarm("list", "--json")
    assert r.returncode == 0
    items = json.loads(r.stdout)
    assert set(items) == {"scenarios", "controllers", "laws", "models", "environments", "tools"}
    assert "ch2_tap_test" in items["scenarios"] and "ddarm2" in items["models"]
    assert set(items["environments"]) == {
        "soft", "steel_z", "steel_x", "none",
        "contact_plane", "contact_cylinder", "contact_step", "contact_bumpy", "peg_hole",
    }  # fmt: skip
    assert set(items["tools"]) == {"sphere_tip", "peg"}
    assert items["scenarios"]["ch2_tap_test"]["origin"] == "packaged"
    assert items["laws"]["integral"]["origin"] == "packaged"
    # fig6_2 before fig6_10: numbers in names sort by value
    names = list(items["scenarios"])
    assert names.index("ch6_fig6_2_integral") < names.index("ch6_fig6_10_integral_impact")


def test_json_outputs_are_strict():
    """NaN and ±inf become null and numpy types plain numbers, so every --json output and
    summary.json parse as strict JSON."""
    import math

    import numpy as np

    from ddarm.core.jsonsafe import dumps

    text = dumps(
        {"a": float("inf"), "b": np.float64("nan"), "c": np.arange(2), "d": (1.5, -math.inf)}
    )
    assert json.loads(text) == {"a": None, "b": None, "c": [0, 1], "d": [1.5, None]}


def test_cli_progress_bar_only_on_long_runs(tmp_path: Path):
    """A run longer than 5 s shows a progress bar on a terminal's stderr; a short one does
    not; stdout stays the JSON summary alone either way (FORCE_COLOR makes rich treat the
    pipe as a terminal)."""
    env = {**os.environ, "FORCE_COLOR": "1"}
    for duration, shown in ((6, True), (2, False)):
        r = subprocess.run(
            [sys.executable, "-m", "ddarm", "run", "press_soft", "--set", f"duration_s={duration}",
             "--out", str(tmp_path / str(duration)), "--no-plots", "--json"],
            capture_output=True, text=True, env=env, check=True,
        )  # fmt: skip
        assert json.loads(r.stdout)["sim_time_s"] == pytest.approx(duration)
        assert ("press_soft" in r.stderr and "%" in r.stderr) == shown, r.stderr[:200]


@pytest.mark.parametrize(
    ("name", "override", "key"),
    [
        ("press_soft", "start.tool_world_m=[nan, 0.1, 0.3]", "start.tool_world_m.0"),
        ("press_soft", "duration_s=inf", "duration_s"),
        ("press_soft", "reference.path.waypoints_world_m=[[0.4, 0.3, nan]]", "world_m.0.2"),
        ("press_soft", "sensors.force_stiffness_N_per_m=inf", "sensors.force_stiffness_N_per_m"),
        ("ch2_tap_test", "disturbances=[{ start_s = inf, duration_s = 0.01, force_N = [0, 0, 5] }]",
         "disturbances.0.start_s"),
    ],
)  # fmt: skip
def test_non_finite_values_are_refused_with_their_key(name, override, key):
    """A NaN or an infinity is no value a scenario can mean: each is refused before the run,
    naming the key (they used to pass, and end in a traceback, NaN force columns or 0 ticks)."""
    from ddarm.errors import ScenarioError
    from ddarm.scenario import load_scenario

    with pytest.raises(ScenarioError) as err:
        load_scenario(name, [override])
    text = str(err.value)
    assert key in text and "finite" in text, text


@pytest.mark.parametrize(
    ("override", "key", "expected"),
    [
        ('duration_s="3"', "duration_s", "valid number"),
        ('plant.ideal="yes"', "plant.ideal", "valid boolean"),
        ('sensors.resolver_bits="16"', "sensors.resolver_bits", "valid integer"),
        ("loop.rate_hz=1e-6", "loop.rate_hz", "greater than or equal to 1"),
        ("sensors.force_stiffness_N_per_m=1e-300", "force_stiffness_N_per_m", "greater than"),
        ("duration_s=1e-9", "(top level)", "no control tick"),
        ('name="../../../x"', "name", "must be an identifier"),
    ],
)
def test_strict_types_physical_bounds_ticks_and_names(override, key, expected):
    """TOML has types, so a string for a number or a boolean is refused, not coerced (it
    was); a stiffness or rate has a physical lower bound; a run has at least one tick; a
    name is an identifier, so out/<name> stays in out/. `--set duration_s=3` still works."""
    from ddarm.errors import ScenarioError
    from ddarm.scenario import load_scenario

    with pytest.raises(ScenarioError) as err:
        load_scenario("press_soft", [override])
    assert key in str(err.value) and expected in str(err.value), str(err.value)
    assert load_scenario("press_soft", ["duration_s=3"]).scenario.duration_s == 3.0


def test_a_run_too_long_for_memory_is_refused_before_it_starts(monkeypatch):
    """The 600 s cap is gone: the log's size is known before the run (its ticks and the
    model), and a run whose log would not fit in the memory allowed is bad input, saying so."""
    from ddarm.errors import ScenarioError
    from ddarm.run import loop
    from ddarm.scenario import load_scenario

    rs = load_scenario("press_soft", ["duration_s=3600"])  # an hour: no fixed cap any more
    need = loop.log_bytes(3600 * 300, 10, 10)
    assert need == 3 * 1_080_000 * (8 * 20 + 498)
    monkeypatch.setattr(loop, "memory_budget_bytes", lambda: need - 1)
    with pytest.raises(ScenarioError) as err:
        loop.Simulation(rs)
    text = str(err.value)
    assert "duration_s" in text and "GiB in memory" in text and "lower loop.rate_hz" in text
    monkeypatch.setattr(loop, "memory_budget_bytes", lambda: need)
    assert loop.Simulation(rs).n_ticks == 1_080_000


def test_the_log_size_estimate_covers_the_arrays():
    """The estimate's per-tick columns are what run.npz's arrays take (measured)."""
    from ddarm.run import loop
    from ddarm.scenario import load_scenario

    sim = loop.build(load_scenario("press_soft", ["duration_s=0.5"]))
    log = loop.run(sim)
    per_tick = sum(a.nbytes for a in log.arrays.values()) / len(log.arrays["t_s"])
    m = sim.plant.model
    assert abs(per_tick - loop.log_bytes(1, m.nq, m.nv) / loop.LOG_PEAK_FACTOR) < 16


def test_a_bad_gain_is_blamed_on_where_it_was_set(tmp_path):
    """A bad gain the scenario (or --set) gives is the scenario's error; one that comes from
    the preset's [gains], not overridden, names the preset too."""
    from ddarm.core.paths import find
    from ddarm.errors import ScenarioError
    from ddarm.scenario import load_scenario

    with pytest.raises(ScenarioError) as err:
        load_scenario("ch6_fig6_2_integral", ["controller.gains.kv_Ns_per_m=5000"])
    assert "preset" not in err.value.file and "controller.gains.kv_Ns_per_m" in str(err.value)
    (tmp_path / "stiff.toml").write_text(
        'law = "integral"\n[gains]\nk_fi = 15.0\nkv_Ns_per_m = 5000.0\n'
    )
    text = find("scenario", "ch6_fig6_2_integral").read_text()
    (tmp_path / "s.toml").write_text(text.replace('preset = "integral"', 'preset = "stiff.toml"'))
    with pytest.raises(ScenarioError) as err:
        load_scenario(str(tmp_path / "s.toml"))
    assert "the base gains from controller preset" in err.value.file, err.value.file
    assert "controller.gains.kv_Ns_per_m" in str(err.value)


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("controller.preset", "../../etc/passwd"),
        ("controller.preset", "missing.toml"),
        ("plant.model", "sub/missing.xml"),
        ("plant.environment", "../missing.xml"),
    ],
)
def test_files_named_in_a_scenario_resolve_beside_it_never_in_the_current_folder(
    tmp_path, monkeypatch, key, value
):
    """A path in a scenario is relative to the scenario's folder: a file of that name in the
    current folder is not taken, and the error names the scenario and the key."""
    from ddarm.core.paths import find
    from ddarm.scenario import load_scenario

    scenario_dir = tmp_path / "scenarios"
    scenario_dir.mkdir()
    here = tmp_path / "cwd" / "deeper"
    here.mkdir(parents=True)
    decoy = here / value  # the file exists relative to the current folder
    decoy.parent.mkdir(parents=True, exist_ok=True)
    decoy.write_text('law = "integral"\n' if value.endswith(".toml") or "passwd" in value else "")
    text = find("scenario", "press_soft").read_text()
    (scenario_dir / "s.toml").write_text(text)
    monkeypatch.chdir(here)
    with pytest.raises(ScenarioError) as err:
        load_scenario(str(scenario_dir / "s.toml"), [f"{key}={value!r}".replace("'", '"')])
    assert err.value.file.startswith(str(scenario_dir / "s.toml"))
    assert [k for k, _ in err.value.problems] == [key]
    assert "relative to the scenario's folder" in str(err.value)


def test_a_bad_preset_file_is_the_scenarios_error_at_its_key(tmp_path):
    """A preset file the scenario names that is itself malformed: the scenario and its key
    are named, and the preset's own key after them."""
    from ddarm.scenario import load_scenario

    (tmp_path / "mine.toml").write_text('law = "integral"\ncolour = 1\n')
    (tmp_path / "s.toml").write_text(
        'name = "s"\nduration_s = 0.1\n[controller]\npreset = "mine.toml"\n'
    )
    with pytest.raises(ScenarioError) as err:
        load_scenario(str(tmp_path / "s.toml"))
    assert err.value.file == str(tmp_path / "s.toml")
    ((key, msg),) = err.value.problems
    assert key == "controller.preset"
    assert "mine.toml: colour: unknown key" in msg


def test_a_mistyped_key_or_environment_gets_the_nearest_name():
    """``duraton_s``, ``plant.environment=sofft`` and a gain ``k_fj`` are refused naming the
    key meant, as a mistyped law or scenario name is."""
    cases = [
        ("press_soft", ["duraton_s=1"], "duraton_s", "did you mean 'duration_s'"),
        ("press_soft", ["plant.environment=sofft"], "plant.environment", "did you mean 'soft'"),
        ("ch6_fig6_2_integral", ["controller.gains.k_fj=1"], "controller.gains.k_fj",
         "did you mean 'k_fi'"),
    ]  # fmt: skip
    for name, sets, key, hint in cases:
        with pytest.raises(ScenarioError) as err:
            load_scenario(name, sets)
        said = dict(err.value.problems)
        assert hint in said[key], said


def test_a_missing_scenario_file_says_no_such_file_and_lists_nothing(tmp_path: Path):
    """A path that does not exist is "no such file PATH", without the shipped names; a name
    that does not exist gets the nearest names, then the valid ones."""
    with pytest.raises(InputError, match="no such file") as err:
        load_scenario(str(tmp_path / "nosuch.toml"))
    assert "press_soft" not in str(err.value)
    with pytest.raises(UnknownNameError) as err:
        load_scenario("press_sof")
    assert "did you mean 'press_soft'" in str(err.value) and "full_task" in str(err.value)


def test_the_overrides_a_message_names_are_the_ones_given(tmp_path: Path):
    """An error in an overridden scenario names the overrides given; a file's own error,
    without overrides, has no such note."""
    with pytest.raises(ScenarioError, match=r"with overrides: duration_s=-1\)"):
        load_scenario("press_soft", ["duration_s=-1"])
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "bad"\nduration_s = -1.0\n')
    with pytest.raises(ScenarioError) as err:
        load_scenario(str(bad))
    assert "with overrides" not in str(err.value)
