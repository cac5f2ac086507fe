"""ddarm as an installed package: the wheel carries the shipped data, and runs from anywhere.

The wheel is built from this checkout and installed into a fresh virtualenv; its dependencies
come from the project's own virtualenv (a ``site.addsitedir`` line), so the test needs no
network. Everything then runs from an empty folder, where no checkout can be found.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _shipped(folder: str, suffix: str) -> set[str]:
    return {p.stem for p in (ROOT / folder).glob(f"*{suffix}")}


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wheel, built from a copy of the checkout's tracked files (so nothing stale in a
    build/ folder of the checkout can slip in, and the checkout is left as it was)."""
    import shutil

    out = tmp_path_factory.mktemp("dist")
    src = tmp_path_factory.mktemp("src")
    listed = subprocess.run(
        ["git", "-C", str(ROOT), "ls-files", "-co", "--exclude-standard"],
        capture_output=True, text=True,
    )  # fmt: skip
    if listed.returncode == 0:
        tracked = listed.stdout.split()
    else:  # not a git checkout: what the build reads
        tracked = [
            str(f.relative_to(ROOT))
            for top in ("src", "models", "controllers", "scenarios")
            for f in (ROOT / top).rglob("*")
            if f.is_file() and "__pycache__" not in f.parts and ".egg-info" not in str(f)
        ] + ["pyproject.toml", "README.md", "LICENSE"]
    for name in tracked:
        if (ROOT / name).is_file():
            (src / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, src / name)
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", str(out), str(src)],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    (whl,) = out.glob("ddarm-*.whl")
    return whl


@pytest.fixture(scope="module")
def installed(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh virtualenv with the wheel installed; returns its bin/ folder."""
    venv = tmp_path_factory.mktemp("venv")
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    py = venv / "bin" / "python"
    site = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True, capture_output=True, text=True,
    ).stdout.strip()  # fmt: skip
    # the dependencies (mujoco, pinocchio, …) from the project's virtualenv, after the wheel
    deps = next(p for p in sys.path if p.endswith("site-packages") and Path(p).is_dir())
    Path(site, "_ddarm_test_deps.pth").write_text(f"import site; site.addsitedir({deps!r})\n")
    subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "-q",
         str(wheel)],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    return venv / "bin"


def _run(bin_dir: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("DDARM_PATH", "PYTHONPATH")}
    return subprocess.run(
        [str(bin_dir / "ddarm"), *args], cwd=cwd, env=env, capture_output=True, text=True,
        timeout=600,
    )  # fmt: skip


def test_wheel_carries_the_shipped_data(wheel: Path) -> None:
    """Every shipped scenario, preset, model and environment is inside the wheel."""
    names = set(zipfile.ZipFile(wheel).namelist())
    for folder, sub, suffix in (
        ("scenarios", "scenarios", ".toml"),
        ("controllers", "controllers", ".toml"),
        ("models", "models", ".xml"),
        ("models/environments", "models/environments", ".xml"),
        ("examples", "examples", ".py"),
        ("examples", "examples", ".ipynb"),
    ):
        for stem in _shipped(folder, suffix):
            assert f"ddarm/data/{sub}/{stem}{suffix}" in names


def test_the_package_list_names_every_package() -> None:
    """pyproject lists the packages explicitly (for the data mapping): none may be missing."""
    listed = set(
        tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    found = {
        ".".join(p.parent.relative_to(ROOT / "src").parts)
        for p in (ROOT / "src").rglob("__init__.py")
    }
    assert found <= listed, f"add to [tool.setuptools] packages: {sorted(found - listed)}"


def test_installed_wheel_runs_from_an_empty_folder(installed: Path, tmp_path: Path) -> None:
    """From an empty folder the installed wheel shows its versions, lists every shipped
    scenario as packaged, runs the press and reproduces Fig. 6.13."""
    where = subprocess.run(
        [str(installed / "python"), "-c",
         "import ddarm, ddarm.core.paths as p; print(ddarm.__file__); print(p.packaged_root())"],
        cwd=tmp_path, capture_output=True, text=True, check=True,
    ).stdout.split()  # fmt: skip
    venv = installed.parent
    assert all(Path(w).is_relative_to(venv) for w in where), where  # the wheel, not the checkout

    r = _run(installed, tmp_path, "--version")
    assert r.returncode == 0 and "ddarm 0.1.0" in r.stdout and "MuJoCo" in r.stdout
    assert "Pinocchio" in r.stdout

    r = _run(installed, tmp_path, "list", "--json")
    assert r.returncode == 0, r.stderr
    items = json.loads(r.stdout)
    assert set(items["scenarios"]) == _shipped("scenarios", ".toml")
    assert {e["origin"] for e in items["scenarios"].values()} == {"packaged"}
    assert set(items["controllers"]) == _shipped("controllers", ".toml")
    assert set(items["environments"]) == {"none", *_shipped("models/environments", ".xml")}

    r = _run(installed, tmp_path, "run", "press_soft", "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["status"] == "ok" and summary["git_commit"] is None  # not a checkout
    assert (tmp_path / "out" / "press_soft" / "summary.json").is_file()

    r = _run(installed, tmp_path, "reproduce", "fig6.13")
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Traceback" not in r.stderr
    assert (tmp_path / "out" / "reproduce" / "gallery.html").is_file()

    r = _run(installed, tmp_path, "example", "notebook", "nb")  # the notebook, from the wheel
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "nb" / "reading_a_run.ipynb").read_text())["cells"]
