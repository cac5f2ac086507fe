"""The documentation names every array of run.npz and every key of summary.json (the Outputs
page, docs/guide/outputs.md), and the Python API page's example runs."""

from __future__ import annotations

import re
from pathlib import Path

from ddarm.results.runlog import ARRAYS
from ddarm.run import loop
from ddarm.scenario import load_scenario

DOCS = Path(__file__).resolve().parents[1] / "docs"
OUTPUTS = DOCS / "guide" / "outputs.md"
API = DOCS / "guide" / "python-api.md"


def _outputs_section() -> str:
    """The whole Outputs page."""
    return OUTPUTS.read_text(encoding="utf-8")


def test_every_run_npz_array_has_a_table_row_with_its_shape_and_unit():
    """One row `| name | shape | unit | frame | meaning |` per array of a run, and its shape
    and unit are those of runlog.ARRAYS."""
    rows = {
        m.group(1): [c.strip() for c in m.group(2).split("|")]
        for m in re.finditer(r"^\| `(\w+)` \|(.*)\|$", _outputs_section(), re.M)
    }
    log = loop.run(loop.build(load_scenario("press_soft", ["duration_s=0.1"])))
    assert set(log.arrays) == set(ARRAYS)
    for name, (shape, unit, _, _) in ARRAYS.items():
        assert name in rows, f"run.npz array {name} is not in {OUTPUTS.name}"
        assert rows[name][:2] == [shape, unit], name


def test_every_summary_and_metrics_key_is_named():
    """Every key of summary.json, of its metrics and of a segment entry appears in backticks;
    the tap test has a disturbance, so its extra metrics are there too."""
    section = _outputs_section()
    named = set(re.findall(r"`(\w+)`", section))
    log = loop.run(loop.build(load_scenario("ch2_tap_test", [])))
    summary = log.summary()
    metrics = summary["metrics"]
    keys = set(summary) | set(metrics) | {k for seg in metrics["segments"] for k in seg}
    assert "disturbance_peak_force_true_N" in metrics
    missing = sorted(keys - named)
    assert not missing, f"keys of summary.json not in {OUTPUTS.name}: {missing}"


def _example(tag: str) -> str:
    """The ```python block that follows the API page's ``<!-- example: TAG ...-->`` marker."""
    text = API.read_text(encoding="utf-8")
    start = text.index(f"<!-- example: {tag}")
    block = text[start:].split("```python\n", 1)[1]
    return block.split("```", 1)[0]


def test_the_api_example_runs(tmp_path, monkeypatch, capsys):
    """The Python API page's example: load, run two laws, compare, plot."""
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    exec(compile(_example("api"), "docs/guide/python-api.md (api example)", "exec"), {})
    out = capsys.readouterr().out
    assert "integral" in out and "proportional" in out and "RMS force error" in out
    assert (tmp_path / "two_laws.png").stat().st_size > 10_000
