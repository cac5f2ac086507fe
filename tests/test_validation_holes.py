"""Issue 25's validation holes and size limits: each input that passed validation and then
broke a run (a traceback, a wrong exit code, a silent exit, an emoji) is refused or taken."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from ddarm import loop
from ddarm.errors import MAX_PROBLEMS_SHOWN, ScenarioError
from ddarm.scenario import load_scenario
from ddarm.scenario.load import MAX_DEPTH, MAX_FILE_BYTES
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


def test_brackets_in_strings_and_comments_are_not_nesting(tmp_path):
    """Brackets inside strings and comments do not count toward the nesting limit."""
    deep = "[" * (2 * MAX_DEPTH)
    body = f"description = \"{deep}\"  # {deep}\n[plant]\nmodel = 'ddarm2' # {deep}\n"
    assert load_scenario(_scenario(tmp_path, body)).scenario.description == deep


def test_a_set_value_nested_too_deep_is_refused():
    """A --set value nested 600 deep is refused with the nesting limit."""
    with pytest.raises(ScenarioError, match="the limit"):
        load_scenario("press_soft", ["x=" + "[" * 600 + "]" * 600])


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
