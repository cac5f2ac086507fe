"""A malformed-scenario corpus, generated here (issue 13): every leaf of a shipped scenario
given a value of the wrong kind (a string for a number, an array for a scalar, a number for
a string, NaN and infinity), unknown keys beside it, and malformed files. Every case is
refused as bad input (exit 2) with a message naming the file and the key, never a traceback;
a sample goes through the command line as a user's would."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from ddarm.errors import InputError
from ddarm.scenario import load_scenario

SCENARIOS = ("press_soft", "full_task", "ch2_tap_test")


def _leaves(d: dict[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    out: list[tuple[str, Any]] = []
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out += _leaves(v, key + ".")
        elif not isinstance(v, list):  # lists of tables (segments, obstacles) are left whole
            out.append((key, v))
    return out


def _mutations(value: Any) -> list[str]:
    """TOML literals that no key holding ``value`` may take."""
    if isinstance(value, bool):
        return ['"yes"', "1", "[true]"]
    if isinstance(value, int | float) or value is None:
        return ['"3"', "nan", "inf", "-inf", "[1.0, 2.0]", "true"]
    if isinstance(value, str):
        return ["3", "[1]", "{ a = 1 }"]
    if isinstance(value, tuple):
        return ['["a", "b", "c"]', "[nan, 0.0, 0.0]", "3.0"]
    return []


def corpus() -> list[tuple[str, str, str]]:
    """(scenario, override, the key the error must name)."""
    cases = []
    for name in SCENARIOS:
        rs = load_scenario(name)
        resolved = rs.scenario.model_dump()
        resolved["controller"] = {"gains": dict(rs.scenario.controller.gains)}
        for key, value in _leaves(resolved):
            if key in (
                "kind",
                "description",
                "controller.gains.approach",
                "controller.gains.impact",
                "controller.gains.contact",
            ):
                continue  # free text, or the phases' law names (checked by the registry)
            for literal in _mutations(value):
                cases.append((name, f"{key}={literal}", key))
            cases.append((name, f"{key}_typo=1", f"{key}_typo"))
    return cases


CORPUS = corpus()


def test_the_corpus_is_large():
    assert len(CORPUS) >= 100


@pytest.mark.parametrize(("name", "override", "key"), CORPUS)
def test_every_malformed_value_is_bad_input_naming_file_and_key(name, override, key):
    with pytest.raises(InputError) as err:
        load_scenario(name, [override])
    text = str(err.value)
    assert f"{name}.toml" in text, text
    assert key.rsplit(".", 1)[-1] in text, text


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        (b"\xff\xfe\x00\x01binary", "a binary file"),
        ('name = "caf\xe9"\n'.encode("latin-1"), "not UTF-8"),
        (b"name = [unclosed\n", "not valid TOML"),
        (b"", "name"),
        (b'name = "x"\n', "duration_s"),
        (b'name = "../../x"\nduration_s = 1.0\n', "must be an identifier"),
        (b'name = "x"\nduration_s = 1e-9\n', "no control tick"),
        (b'name = "x"\nduration_s = "3"\n', "valid number"),
    ],
)
def test_malformed_files_exit_2_from_the_command_line(tmp_path: Path, content: bytes, expected):
    path = tmp_path / "bad.toml"
    path.write_bytes(content)
    r = subprocess.run(
        [sys.executable, "-m", "ddarm", "run", str(path), "--out", str(tmp_path / "o")],
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert r.returncode == 2, r.stderr
    assert "Traceback" not in r.stderr and "bad.toml" in r.stderr and expected in r.stderr
    assert not (tmp_path / "o").exists()


def _outcome(name: str, overrides: list[str]) -> int:
    """What `ddarm run` would exit with, in-process: 2 for bad input, 1 for a run that
    fails, 0 for one that completes; anything else raised is a traceback (the test fails)."""
    from ddarm.run import loop

    try:
        rs = load_scenario(name, overrides)
        sim = loop.Simulation(rs)
    except InputError:
        return 2
    log = sim.run()
    return 0 if log.error is None else 1


def _numeric_leaves() -> list[str]:
    rs = load_scenario("press_soft")
    resolved = rs.scenario.model_dump()
    resolved["controller"] = {"gains": dict(rs.scenario.controller.gains)}
    return [
        k for k, v in _leaves(resolved)
        if isinstance(v, int | float) and not isinstance(v, bool) and k != "duration_s"
    ]  # fmt: skip


NUMERIC = _numeric_leaves()


def test_fuzzing_the_resolved_scenario_gives_exit_0_1_or_2_only():
    """A bounded fuzzer: up to four numeric keys of the press set to values hypothesis draws
    (any float, huge, tiny, negative, zero), each run 0.05 s. Every outcome is exit 0, 1 or 2:
    no traceback. The counts of each are kept in the assertion message."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    base = _outcome("press_soft", ["duration_s=0.05"])
    assert base == 0, f"the fuzzer's base scenario exits {base}: every example would test nothing"
    seen = {0: 0, 1: 0, 2: 0}
    values = st.one_of(
        st.floats(allow_nan=True, allow_infinity=True),
        st.floats(-1e6, 1e6),
        st.integers(-10, 10**6),
        st.sampled_from([0.0, -0.0, 1e-300, 5e-324, 1e300]),
        st.floats(0.5, 2.0),  # near the defaults' scale: runs that get to the loop
    )

    @settings(max_examples=120, deadline=None, derandomize=True)
    @given(st.dictionaries(st.sampled_from(NUMERIC), values, min_size=1, max_size=4))
    def fuzz(changes: dict[str, float]) -> None:
        over = [f"{k}={_literal(v)}" for k, v in changes.items()]
        seen[_outcome("press_soft", [*over, "duration_s=0.05"])] += 1

    fuzz()
    print(f"fuzzer outcomes: {seen}")
    assert sum(seen.values()) >= 100 and seen[2] > 0 and seen[0] + seen[1] > 0, seen


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real run's run.npz and summary.json (a 0.2 s press) and a two-point sweep's rows."""
    from ddarm.batch.sweep import sweep
    from ddarm.run import loop

    root = tmp_path_factory.mktemp("saved")
    loop.run(loop.build(load_scenario("press_soft", ["duration_s=0.2"]))).save(root / "run")
    sweep("press_soft", [(ROW_KEY, [0.5, 1.0])], ["duration_s=0.2"], workers=1,
          results=root / "rows.jsonl")  # fmt: skip
    return root


ROW_KEY = "controller.gains.k_ff"


def _json_paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key path of a JSON document, its tables' keys and its lists' indices."""
    items: Any = ()
    if isinstance(node, dict):
        items = node.items()
    elif isinstance(node, list):
        items = enumerate(node)
    out: list[tuple[Any, ...]] = []
    for k, v in items:
        out.append((*prefix, k))
        out += _json_paths(v, (*prefix, k))
    return out


def test_fuzzing_the_saved_files_gives_bad_input_or_what_was_written(saved: Path, tmp_path: Path):
    """A bounded fuzzer of the readers of ddarm's files: a real run.npz, summary.json and sweep
    rows file cut at a drawn offset, overwritten with drawn bytes at a drawn offset, or (the
    JSON) a drawn key given a drawn value or deleted. RunLog.load and Results.read_back raise
    InputError or RunFailedError or read it, nothing else; an npz read holds the arrays that
    were written (its CRCs), every row taken back is a row (a boolean stable, a hash)."""
    import json
    import re
    import shutil

    import numpy as np
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    from ddarm.batch.rows import Results
    from ddarm.errors import RunFailedError
    from ddarm.results.runlog import RunLog

    folder = tmp_path / "run"
    shutil.copytree(saved / "run", folder)
    files = {"npz": folder / "run.npz", "summary": folder / "summary.json",
             "rows": tmp_path / "rows.jsonl"}  # fmt: skip
    intact = {"npz": (saved / "run" / "run.npz").read_bytes(),
              "summary": (saved / "run" / "summary.json").read_bytes(),
              "rows": (saved / "rows.jsonl").read_bytes()}  # fmt: skip
    with np.load(saved / "run" / "run.npz") as z:
        arrays = {k: z[k] for k in z.files}
    summary = json.loads(intact["summary"])
    rows = [json.loads(line) for line in intact["rows"].splitlines()]
    json_values = st.recursive(
        st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=8),
        lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=5), inner,
                                                                     max_size=3),
        max_leaves=6,
    )  # fmt: skip
    seen: dict[str, int] = {}

    def put(doc: Any, path: tuple[Any, ...], value: Any, delete: bool) -> Any:
        doc = json.loads(json.dumps(doc))
        node = doc
        for k in path[:-1]:
            node = node[k]
        if delete:
            del node[path[-1]]
        else:
            node[path[-1]] = value
        return doc

    @settings(max_examples=600, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
    @given(st.data())
    def fuzz(data: st.DataObject) -> None:
        kind = data.draw(st.sampled_from(["npz", "summary", "rows"]))
        how = data.draw(st.sampled_from(["cut", "overwrite"] + ["json"] * (kind != "npz")))
        raw = intact[kind]
        if how == "cut":
            damaged = raw[: data.draw(st.integers(0, len(raw)))]
        elif how == "overwrite":
            at = data.draw(st.integers(0, len(raw) - 1))
            new = data.draw(st.binary(min_size=1, max_size=64))
            damaged = raw[:at] + new + raw[at + len(new) :]
        elif kind == "summary":
            path = data.draw(st.sampled_from(_json_paths(summary)))
            doc = put(summary, path, data.draw(json_values), data.draw(st.booleans()))
            damaged = json.dumps(doc).encode()
        else:
            i = data.draw(st.sampled_from(range(len(rows))))
            path = data.draw(st.sampled_from(_json_paths(rows[i])))
            row = put(rows[i], path, data.draw(json_values), data.draw(st.booleans()))
            lines = [json.dumps(r) for r in rows]
            lines[i] = json.dumps(row)
            damaged = ("\n".join(lines) + "\n").encode()
        for k, f in files.items():
            f.write_bytes(damaged if k == kind else intact[k])
        try:
            if kind == "rows":
                back = Results(files["rows"]).read_back([ROW_KEY])
                for r in back.rows:  # a row taken back is one
                    assert isinstance(r["stable"], bool) and r["status"] in ("ok", "failed")
                    assert re.fullmatch("[0-9a-f]{64}", r["scenario_hash"])
                outcome = f"rows: {len(back.rows)} taken"
            else:
                log = RunLog.load(folder)
                if kind == "npz":  # what was read is what was written
                    assert log.arrays.keys() == arrays.keys()
                    assert all(np.array_equal(log.arrays[k], a) for k, a in arrays.items())
                outcome = f"{kind}: read"
        except (InputError, RunFailedError):
            outcome = f"{kind}: refused"
        seen[outcome] = seen.get(outcome, 0) + 1

    fuzz()
    print(f"damaged-file fuzzer outcomes: {seen}")
    assert sum(seen.values()) >= 500, seen
    assert all(seen.get(f"{k}: refused", 0) > 0 for k in ("npz", "summary")), seen
    assert all(seen.get(f"{k}: read", 0) > 0 for k in ("npz", "summary")), seen
    assert len([k for k in seen if k.startswith("rows")]) > 1, seen


def _literal(v: float) -> str:
    if v != v:
        return "nan"
    if v in (float("inf"), float("-inf")):
        return "inf" if v > 0 else "-inf"
    return repr(v)
