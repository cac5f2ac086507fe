"""The README's quick start: what `make demo` runs and prints (dry run, no side effects)."""

from __future__ import annotations

import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_demo_writes_a_recording_and_says_how_to_open_it():
    out = subprocess.run(
        ["make", "-n", "-W", ".venv/.installed", "demo"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "ddarm run scenarios/full_task.toml" in out and "--rrd out/demo/recording.rrd" in out
    for line in ("Recording: out/demo/recording.rrd", "Figures:", "Summary:", "ddarm view"):
        assert line in out


def test_make_test_installs_its_prerequisites_first_and_ci_only_calls_it():
    """make test runs .ci/test-prerequisites before anything else, then the suite in two
    pytest workers; .ci/run is make test."""
    out = subprocess.run(
        ["make", "--no-print-directory", "-n", "-W", ".venv/.installed", "test"],
        cwd=ROOT, capture_output=True, text=True, check=True,
    ).stdout.splitlines()  # fmt: skip
    steps = [line.strip() for line in out if not line.startswith("make")]
    assert steps[0].endswith(".ci/test-prerequisites")  # before the venv, the lint, the tests
    pytest = [line.split() for line in steps if "bin/pytest" in line]
    # two workers (pytest-xdist): the suite keeps within CI's budget on two cores
    assert len(pytest) == 1 and pytest[0][pytest[0].index("-n") + 1] == "2", pytest
    commands = [
        line for line in (ROOT / ".ci" / "run").read_text().splitlines()
        if line.strip() and not line.startswith("#") and not line.startswith(("set ", "cd "))
    ]  # fmt: skip
    assert commands == ["make test"]


def test_the_prerequisites_stop_with_one_line_where_they_cannot_install(tmp_path):
    """Without Chromium and without apt-get, the script stops at once with one line saying
    what to install."""
    r = subprocess.run(
        ["/bin/bash", str(ROOT / ".ci" / "test-prerequisites")],
        env={"PATH": str(tmp_path)}, capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 1
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "install it" in lines[0] and "chromium" in lines[0]


def test_license_and_citation():
    """LICENSE is the MIT text pyproject names; CITATION.cff cites the project and the thesis."""
    import tomllib

    assert tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["license"] == "MIT"
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    cff = (ROOT / "CITATION.cff").read_text()
    assert "cff-version: 1.2.0" in cff and 'title: "ddarm' in cff
    assert "Real and Artificial Forces in the Control of Manipulators" in cff and "1990" in cff
