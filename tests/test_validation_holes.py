"""Issue 25's validation holes and size limits: each input that passed validation and then
broke a run (a traceback, a wrong exit code, a silent exit, an emoji) is refused or taken."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ddarm.errors import MAX_PROBLEMS_SHOWN, ScenarioError
from ddarm.run import loop
from ddarm.scenario import load_scenario
from ddarm.scenario.files import MAX_DEPTH, MAX_FILE_BYTES
from ddarm.scenario.schema import MAX_DESCRIPTION, MAX_DISTURBANCES, MAX_SEGMENTS

SHORT = ["duration_s=0.05"]


def _ddarm(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "ddarm", *args], cwd=cwd, capture_output=True, text=True,
        env=os.environ.copy(), timeout=300,
    )  # fmt: skip


def _scenario(tmp_path: Path, body: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text('name = "hole"\nduration_s = 0.05\n' + body)
    return path


@pytest.mark.parametrize(
    "keys",
    [
        ["sensors.force_noise_N=-0.0"],
        ["faults.force_noise_scale=-0.0"],
        ["sensors.accelerometer=true", "sensors.accelerometer_noise_m_s2=-0.0"],
    ],
)
def test_a_negative_zero_noise_is_zero_noise(keys):
    """−0.0 for a noise's standard deviation (or its scale) runs as 0, not numpy's 'scale < 0'."""
    rs = load_scenario("press_soft", [*SHORT, *keys])
    log = loop.run(loop.build(rs))
    assert log.ok, log.error


@pytest.mark.parametrize(
    "body",
    [
        "x = " + "[" * 600 + "]" * 600 + "\n",  # arrays
        "x = " + "{a = " * 600 + "1" + "}" * 600 + "\n",  # inline tables
        "[" + ".".join(["a"] * 600) + "]\nb = 1\n",  # a table header, no brackets nested
    ],
    ids=["arrays", "inline-tables", "dotted-header"],
)
def test_a_scenario_nested_too_deep_is_refused_naming_the_limit(tmp_path, body):
    """A 600-deep scenario is refused with the nesting limit, not a RecursionError."""
    with pytest.raises(ScenarioError, match=f"deeper than {MAX_DEPTH} levels, the limit"):
        load_scenario(_scenario(tmp_path, body))


def test_the_nesting_limit_counts_arrays_not_brackets_in_strings_or_comments(tmp_path):
    """Arrays one level past the limit are refused; as many brackets in strings and comments
    are not nesting."""
    deep = "[" * (MAX_DEPTH + 1)
    body = f"x = {deep}{']' * (MAX_DEPTH + 1)}\n"
    with pytest.raises(ScenarioError, match="the limit"):
        load_scenario(_scenario(tmp_path, body, "deep.toml"))
    body = f"description = \"{deep}\"  # {deep}\n[plant]\nmodel = 'ddarm2' # {deep}\n"
    assert load_scenario(_scenario(tmp_path, body)).scenario.description == deep


def test_an_override_nested_too_deep_is_refused():
    """A --set value, or a dict override, nested 600 deep is refused with the nesting limit."""
    with pytest.raises(ScenarioError, match="the limit"):
        load_scenario("press_soft", ["x=" + "[" * 600 + "]" * 600])
    deep: object = 1
    for _ in range(600):
        deep = {"a": deep}
    with pytest.raises(ScenarioError, match="the limit"):
        load_scenario("press_soft", {"x": deep})


def test_a_file_over_the_size_limit_is_refused_before_it_is_read(tmp_path):
    """A scenario file over MAX_FILE_BYTES is refused naming the limit."""
    path = _scenario(tmp_path, "#" * (MAX_FILE_BYTES + 1) + "\n")
    with pytest.raises(ScenarioError, match="the limit on a scenario file"):
        load_scenario(path)


def test_unknown_keys_beyond_the_first_twenty_are_counted_not_printed(tmp_path):
    """100 000 unknown keys (under the size limit) give 20 lines and a count of the rest."""
    path = _scenario(tmp_path, "".join(f"k{i}=1\n" for i in range(100_000)))
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    lines = str(caught.value).splitlines()
    assert len(lines) == 1 + MAX_PROBLEMS_SHOWN + 1
    assert lines[-1] == f"  ... and {100_000 - MAX_PROBLEMS_SHOWN} more problems"


SEGMENT = {"start_s": 0.0, "force_N": -5.0}
DISTURBANCE = {"start_s": 0.0, "duration_s": 0.01, "force_N": [0.0, 0.0, -1.0]}


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ({"reference.force.segments": [SEGMENT] * (MAX_SEGMENTS + 1)}, "reference.force.segments"),
        ({"disturbances": [DISTURBANCE] * (MAX_DISTURBANCES + 1)}, "disturbances"),
        ({"description": "x" * (MAX_DESCRIPTION + 1)}, "description"),
    ],
    ids=["segments", "disturbances", "description"],
)
def test_lists_and_the_description_are_bounded(override, key):
    """Force segments, disturbances and the description beyond their bounds are refused by key."""
    with pytest.raises(ScenarioError, match=rf"{key}: .*at most"):
        load_scenario("press_soft", {**override, "duration_s": 0.05})


def test_obstacles_are_bounded():
    """A potential-field law's obstacles beyond MAX_OBSTACLES are refused by key."""
    from ddarm.potentials.spec import MAX_OBSTACLES

    name = "ch7_fig7_23_two_obstacles"
    one = load_scenario(name).as_dict()["controller"]["gains"]["obstacles"][0]
    one = {k: v for k, v in one.items() if v is not None}
    with pytest.raises(ScenarioError, match=r"controller.gains.obstacles: .*at most 100"):
        load_scenario(name, {"controller.gains.obstacles": [one] * (MAX_OBSTACLES + 1)})
    assert len(load_scenario(name, {"controller.gains.obstacles": [one] * 3}).gains.obstacles) == 3


@pytest.mark.parametrize(
    ("override", "words"),
    [
        ("start.wrist_rad=[3000.0, 0.0, 0.0]", "j4 3000 rad outside [-3.1, 3.1]"),
        ("start.tool_world_m=[0.4, 0.35, 2.4e211]", "less than or equal to 10"),
        ("start.tool_world_m=[0.4, 0.35, 2.4]", "j3 1.984 m outside [-0.35, 0.05]"),
    ],
    ids=["wrist", "far", "out-of-range"],
)
def test_a_start_beyond_the_workspace_or_the_joints_ranges_is_bad_input(tmp_path, override, words):
    """A start pose outside the joints' ranges or the workspace exits 2, not 1 ('unstable')."""
    r = _ddarm("run", "press_soft", "--set", SHORT[0], "--set", override, "--json",
               "--no-plots", "--out", str(tmp_path / "o"), cwd=tmp_path)  # fmt: skip
    assert r.returncode == 2, r.stderr
    assert words in " ".join(r.stderr.split()) and "Traceback" not in r.stderr


def test_analyze_takes_a_negative_gain():
    """A negative gain is valid (the impact law's K_fp = -0.75, ch. 5): analyze gives its
    margins, exit 0."""
    from typer.testing import CliRunner

    from ddarm.cli.app import app

    r = CliRunner().invoke(app, ["analyze", "--law", "proportional", "--gain", "-0.75", "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["gain"] == -0.75


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--gain", "nan"], "--gain nan: expected a finite, nonzero gain"),
        (["--gain", "inf"], "--gain inf: expected a finite, nonzero gain"),
        (["--gain", "0"], "--gain 0.0: expected a finite, nonzero gain"),
        (["--set", "mA=nan"], "mA: expected a finite number, got nan"),
        (["--set", "mA=-1"], "mA: expected a number > 0, got -1"),
        (["--set", "k2=0"], "k2: expected a number > 0, got 0"),
        (["--set", "c3=-5"], "c3: expected a number >= 0, got -5"),
        (["--set", "filter_a_rad_s=inf"], "filter_a_rad_s: expected a finite number"),
        (["--gains", "nan,1"], "--gains: invalid scenario gain: values must be finite, got nan"),
        (["--gains", "1:2:x"], "--gains: invalid scenario gain: COUNT must be a whole number"),
    ],
)
def test_analyze_refuses_non_finite_and_non_physical_values(args, words):
    """analyze refuses a non-finite gain and non-finite or non-physical parameters (exit 2)."""
    from typer.testing import CliRunner

    from ddarm.cli.app import app

    r = CliRunner().invoke(app, ["analyze", "--law", "integral", *args, "--json"])
    assert r.exit_code == 2, r.output
    assert words in " ".join(r.output.split()) and "Traceback" not in r.output


LAWS = """
import sys
from dataclasses import dataclass

import numpy as np

import ddarm


@dataclass(frozen=True)
class G:
    pass


class Strings(ddarm.Controller):
    law = "strings"
    Gains = G

    def compute(self, obs, ref):
        return ddarm.Command(np.array(["a", "b", "c"]), np.array(["x"] * len(obs.q)))


class Triple(ddarm.Controller):
    law = "triple"
    Gains = G

    def compute(self, obs, ref):
        return (np.zeros(3), np.zeros(len(obs.q)), 0.0)


class Exits(ddarm.Controller):
    law = "exits"
    Gains = G

    def compute(self, obs, ref):
        sys.exit(0)


class Integers(ddarm.Controller):
    law = "integers"
    Gains = G

    def compute(self, obs, ref):
        return ddarm.Command(np.zeros(3, dtype=int), np.zeros(len(obs.q), dtype=np.float32))
"""


@pytest.fixture
def laws(tmp_path: Path) -> Path:
    (tmp_path / "laws.py").write_text(LAWS)
    return tmp_path


@pytest.mark.parametrize(
    ("cls", "words"),
    [
        ("Strings", "force_world_N must be an array of real numbers (float64), got dtype <U1"),
        ("Triple", "expected a ddarm.Command(force_world_N, tau_joint_Nm), got a tuple of 3"),
        ("Exits", "SystemExit: 0"),
    ],
)
def test_a_law_whose_output_is_no_command_or_that_exits_fails_the_run(laws, cls, words):
    """A law returning strings or a 3-tuple, or calling sys.exit(0), fails its run (exit 1)
    naming the law, its partial log written."""
    r = _ddarm("run", "press_soft", "--controller", f"laws.py:{cls}", "--set", SHORT[0],
               "--json", "--no-plots", "--out", str(laws / cls), cwd=laws)  # fmt: skip
    said = " ".join(r.stderr.split())
    assert r.returncode == 1, r.stderr
    assert f"the controller {cls.lower()!r} failed at t = 0 s" in said and words in said
    assert "Traceback" not in r.stderr and (laws / cls / "summary.json").is_file()


def test_a_commands_dtype_is_checked_and_real_arrays_are_taken(laws):
    """A command of strings fails the run as the law's failure; one of integers or float32
    runs, its arrays taken as float64."""
    from ddarm.errors import ControllerFailedError
    from ddarm.scenario.controllers import resolve_controller

    base = load_scenario("press_soft", SHORT)
    for cls in ("Strings", "Integers"):
        law, gains, _ = resolve_controller(f"laws.py:{cls}", laws)
        log = loop.run(loop.build(base.with_controller(law, gains)))
        if cls == "Strings":
            assert isinstance(log.error, ControllerFailedError), log.error
        else:
            assert log.ok, log.error


@pytest.fixture(scope="module")
def env():
    from ddarm.integrations.gym import DdarmForceEnv

    e = DdarmForceEnv("ch6_fig6_2_integral", {"duration_s": 0.05})
    e.reset(seed=0)
    return e


@pytest.mark.parametrize(
    ("action", "words"),
    [
        ("1", "expected real numbers (float64)"),
        (1 + 2j, "expected real numbers (float64)"),
        (True, "expected real numbers (float64)"),
        (np.array([True]), "expected real numbers (float64)"),
        (np.zeros(2), "expected shape (3,) (offset_x_m, offset_y_m, force_z_N)"),
        (1.0, "expected shape (3,)"),
        ([[1.0], [2.0, 3.0]], "expected an array in Box"),
    ],
)
def test_a_gym_action_outside_the_action_space_is_a_clear_value_error(env, action, words):
    """An action of the wrong shape or of strings, complex numbers or booleans is refused
    with a ValueError naming the action space; the episode goes on."""
    with pytest.raises(ValueError, match=re.escape(words)):
        env.step(action)
    _, _, terminated, _, _ = env.step(np.array([0.0, 0.0, -0.025]))
    assert not terminated


RAISES = """
from dataclasses import dataclass

import ddarm


@dataclass(frozen=True)
class G:
    k: float = 0.0


class RaisesAbove1(ddarm.Controller):
    law = "raises_above_1"
    Gains = G

    def compute(self, obs, ref):
        if self.gains.k > 1:
            raise RuntimeError("a bug at k > 1")
        return ddarm.Command(obs.f_world_N * 0.0, obs.q * 0.0)
"""


def test_a_sweep_with_failed_points_exits_1_and_says_how_many(tmp_path):
    """A sweep whose points failed (a law that raised) exits 1, saying how many of how many."""
    (tmp_path / "raises.py").write_text(RAISES)
    r = _ddarm("sweep", "press_soft", "--controller", "raises.py:RaisesAbove1",
               "--grid", "controller.gains.k=0,2,3", "--set", SHORT[0], "--workers", "1",
               "--no-figures", "--results", str(tmp_path / "r.jsonl"), cwd=tmp_path)  # fmt: skip
    assert r.returncode == 1, r.stderr
    said = " ".join(r.stderr.split())
    assert "error: 2 of 3 points failed: k = 2 (" in said and "a bug at k > 1" in said


def _cli(*args: str):
    from typer.testing import CliRunner

    from ddarm.cli.app import app

    return CliRunner().invoke(app, list(args))


def test_map_names_its_own_options_in_its_errors(tmp_path):
    """map's grid errors name --x or --y, not --grid, and its size bound names both."""
    out = ["--out", str(tmp_path / "m"), "--set", SHORT[0]]
    r = _cli("map", "press_soft", "--x", "controller.gains.k_fp=1:2:x", "--y", "seed=0,1", *out)
    assert r.exit_code == 2 and "--x: invalid" in r.output and "--grid" not in r.output
    r = _cli("map", "press_soft", "--x", "controller.gains.k_fp=1:2:2", "--y", "seed=a:b:2", *out)
    assert r.exit_code == 2 and "--y: invalid" in r.output and "--grid" not in r.output
    r = _cli("map", "press_soft", "--x", "controller.gains.k_fp=1:2:101",
             "--y", "plant.environment_params.mass_kg=1:2:100", *out)  # fmt: skip
    assert r.exit_code == 2
    assert "101 x 100 = 10100 points; a map has at most 10000" in " ".join(r.output.split())


class _Started(BaseException):
    """Stops a sweep at its first run."""


def test_a_sweep_of_the_largest_size_starts_within_2_s_and_still_refuses_bad_values(monkeypatch):
    """A 100 x 100 sweep (the most points allowed) hands out its first run within 2 s; a grid
    whose highest value is out of range is still refused before any run."""
    import time

    from ddarm.batch import sweep as sw

    def first_run(*_: object) -> dict[str, object]:
        raise _Started

    monkeypatch.setattr(sw, "run_point", first_run)
    grids = [sw.parse_grid("controller.gains.k_fi=1:100:100"),
             sw.parse_grid("faults.force_bias_N=-1:1:100")]  # fmt: skip
    assert len(sw.grid_points(grids)) == sw.MAX_POINTS
    t0 = time.perf_counter()
    with pytest.raises(_Started):
        sw.sweep("ch6_fig6_2_integral", grids, SHORT, workers=1)
    assert time.perf_counter() - t0 < 2.0
    grids[1] = sw.parse_grid("plant.imperfections.torque_scale=0.9:2.0:100")
    with pytest.raises(ScenarioError, match="torque_scale"):  # not _Started: nothing ran
        sw.sweep("ch6_fig6_2_integral", grids, SHORT, workers=1)


def test_messages_print_without_emoji_or_markup(tmp_path):
    """A message's ':abc:' prints as written (no emoji), and a description's '[/]' as text."""
    r = _cli("sweep", "press_soft", "--grid", "duration_s=0.05", "--backend", "ray",
             "--address", "127.0.0.1:abc", "--results", str(tmp_path / "r.jsonl"))  # fmt: skip
    assert r.exit_code == 2 and "--address 127.0.0.1:abc: expected HOST:PORT" in r.output
    (tmp_path / "scenarios").mkdir()
    (tmp_path / "scenarios" / "marked.toml").write_text(
        'name = "marked"\nduration_s = 0.05\ndescription = "[/]:abc:[red]"\n'
    )
    listed = _ddarm("list", cwd=tmp_path)
    assert listed.returncode == 0, listed.stderr
    assert "[/]:abc:[red]" in listed.stderr
