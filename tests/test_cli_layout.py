"""The command line is thin and its first contact fast (issue 26, parts 3 and 6): no module of
``ddarm.cli`` is over 350 lines, no command function over 60; ``ddarm --version`` and
``ddarm --help`` import no simulation library (a command's module loads when it runs)."""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ddarm.cli import app as cli

CLI = Path(cli.__file__).parent
HEAVY = ("numba", "mujoco", "pinocchio", "scipy", "matplotlib")

_PROBE = """
import json, sys
from ddarm.cli.app import main
sys.argv = ["ddarm", *{args!r}]
try:
    main()
except SystemExit:
    pass
print(json.dumps(sorted(m for m in sys.modules if m.split(".")[0] in {heavy!r})), file=sys.stderr)
"""


def test_no_cli_module_or_command_is_long():
    """Each module of ddarm.cli has at most 350 lines, each command function at most 60."""
    long_modules = {}
    long_commands = {}
    for path in CLI.glob("*.py"):
        text = path.read_text(encoding="utf-8")
        if len(text.splitlines()) > 350:
            long_modules[path.name] = len(text.splitlines())
        for node in ast.parse(text).body:
            decorated = isinstance(node, ast.FunctionDef) and any(
                "command" in ast.unparse(d) or "callback" in ast.unparse(d)
                for d in node.decorator_list
            )
            if decorated and node.end_lineno - node.lineno + 1 > 60:  # type: ignore[operator]
                long_commands[f"{path.name}:{node.name}"] = node.end_lineno - node.lineno + 1
    assert long_modules == {} and long_commands == {}


@pytest.mark.parametrize(
    "args", [["--version"], ["--help"], [], ["schema"], ["schema", "loop.rate_hz"], ["list"]]
)
def test_the_first_contact_imports_no_simulation_library(args):
    """``ddarm --version``, ``ddarm --help``, a bare ``ddarm``, ``ddarm schema [KEY]`` and
    ``ddarm list`` import none of numba, MuJoCo, Pinocchio, scipy or matplotlib (in a fresh
    process)."""
    r = subprocess.run(
        [sys.executable, "-c", _PROBE.format(args=args, heavy=set(HEAVY))],
        capture_output=True,
        text=True,
        timeout=120,
    )
    loaded = json.loads(r.stderr.strip().splitlines()[-1])
    assert loaded == [], loaded
    assert r.returncode == 0, r.stderr


_RUN_PROBE = """
import json, sys
from ddarm.cli.app import main
sys.argv = ["ddarm", *{args!r}]
try:
    main()
except SystemExit as e:
    code = e.code
print(json.dumps([code, sorted(m for m in sys.modules
                  if m.split(".")[0] in {{"matplotlib", "rerun", "control"}}
                  or m.startswith("scipy.signal"))]), file=sys.stderr)
"""


@pytest.mark.parametrize(
    ("scenario", "expected"),
    [("position_path", set()), ("press_soft", {"scipy.signal"})],
)
def test_a_run_without_plots_imports_only_what_it_needs(tmp_path, scenario, expected):
    """``ddarm run --no-plots`` imports neither matplotlib, rerun nor python-control; a run
    whose law designs no filter (position control) does not import scipy.signal either, the
    press's integral law (which discretizes its integrator with it) does."""
    args = ["run", scenario, "--no-plots", "--set", "duration_s=0.2", "--out", str(tmp_path / "o")]
    r = subprocess.run(
        [sys.executable, "-c", _RUN_PROBE.format(args=args)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    code, loaded = json.loads(r.stderr.strip().splitlines()[-1])
    assert code in (0, None), r.stderr
    assert {m.split(".")[0] if not m.startswith("scipy") else "scipy.signal" for m in loaded} == (
        expected
    ), loaded


def test_the_listed_help_is_each_commands_own():
    """The help's table, read off the command modules' source without importing them, says
    what each command's own help says; every command the table names loads and runs its
    --help."""
    group = cli.typer.Context(cli.LazyGroup())
    for name, module in cli.COMMANDS.items():
        listed = cli.command_helps(module)[name]
        loaded = cli.load_command(name)
        assert loaded.help is not None and " ".join(listed.split()) == " ".join(
            loaded.help.split()
        ), name
        assert CliRunner().invoke(cli.app, [name, "--help"]).exit_code == 0, name
    assert group.command.list_commands(group) == list(cli.COMMANDS)


def test_a_mistyped_command_gets_the_nearest_name():
    """``ddarm rnu`` exits 2 naming ``run``."""
    r = CliRunner().invoke(cli.app, ["rnu"])
    assert r.exit_code == 2 and "did you mean 'run'" in r.output


def test_the_versions_line_names_the_libraries_without_importing_them():
    """--version gives ddarm's, MuJoCo's, Pinocchio's and Python's versions (from the
    installed distributions' metadata)."""
    r = CliRunner().invoke(cli.app, ["--version"])
    assert r.exit_code == 0
    line = r.stdout.strip()
    assert line.startswith("ddarm ") and "MuJoCo " in line and "Pinocchio " in line
    assert f"Python {sys.version_info.major}.{sys.version_info.minor}" in line


def test_analyze_takes_the_scenario_and_its_own_law_and_gain():
    """``ddarm analyze SCENARIO`` analyses the scenario's law at its gain (integral, K_fi = 15
    on the Fig. 6.2 scenario); --law and --gain override; a plant model without --law is
    refused naming --law; --plant still works, with a note."""
    r = CliRunner().invoke(cli.app, ["analyze", "ch6_fig6_2_integral", "--json"])
    assert r.exit_code == 0, r.output
    d = json.loads(r.stdout)
    assert d["law"] == "integral" and d["gain"] == 15.0
    r = CliRunner().invoke(cli.app, ["analyze", "ch6_fig6_2_integral", "--law", "proportional",
                                     "--gain", "0.5", "--json"])  # fmt: skip
    assert json.loads(r.stdout)["law"] == "proportional" and json.loads(r.stdout)["gain"] == 0.5
    r = CliRunner().invoke(cli.app, ["analyze", "thesis4"])
    assert r.exit_code == 2 and "--law" in r.output
    r = CliRunner().invoke(cli.app, ["analyze", "--plant", "thesis4", "--law", "integral"])
    assert r.exit_code == 0 and "--plant is the SCENARIO argument" in r.output


def test_schema_prints_a_key_or_the_nearest_name():
    """``ddarm schema loop.rate_hz`` gives its unit, range and default; a table's keys are
    listed under it; a mistyped key gets the nearest name and exit 2."""
    r = CliRunner().invoke(cli.app, ["schema", "loop.rate_hz", "--json"])
    assert r.exit_code == 0, r.output
    (key,) = json.loads(r.stdout)
    assert key["unit"] == "Hz" and key["default"] == "300" and "[1, 3000]" in key["range"]
    r = CliRunner().invoke(cli.app, ["schema", "loop", "--json"])
    assert {k["path"] for k in json.loads(r.stdout)} >= {"loop.rate_hz"}
    r = CliRunner().invoke(cli.app, ["schema", "duraton_s"])
    assert r.exit_code == 2 and "did you mean 'duration_s'" in r.output
    r = CliRunner().invoke(cli.app, ["schema"])
    assert r.exit_code == 0 and "| `duration_s` |" in r.stdout


def test_sweep_writes_into_its_out_folder(tmp_path, monkeypatch):
    """``ddarm sweep --out DIR`` puts its rows file and figure in DIR, nothing in out/."""
    monkeypatch.chdir(tmp_path)
    args = ["sweep", "ch6_fig6_2_integral", "--grid", "controller.gains.k_fi=10,20",
            "--set", "duration_s=0.2", "--workers", "1", "--out", "mine"]  # fmt: skip
    r = CliRunner().invoke(cli.app, args)
    assert r.exit_code == 0, r.output
    names = sorted(p.name for p in (tmp_path / "mine").iterdir())
    assert "sweep_ch6_fig6_2_integral.png" in names and any(n.endswith(".jsonl") for n in names)
    assert not (tmp_path / "out").exists()


def test_the_examples_are_copied_out_and_a_users_file_is_kept(tmp_path, monkeypatch):
    """``ddarm example all DIR`` copies the notebook, the user's law and the comparison
    script; a file of those names that is the user's is never replaced (exit 2)."""
    monkeypatch.chdir(tmp_path)
    r = CliRunner().invoke(cli.app, ["example", "all", "ex"])
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in (tmp_path / "ex").iterdir() if not p.name.startswith(".")) == [
        "compare_laws.py", "pi_force_law.py", "reading_a_run.ipynb"]  # fmt: skip
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "pi_force_law.py").write_text("# my own\n")
    r = CliRunner().invoke(cli.app, ["example", "law", "mine"])
    assert r.exit_code == 2 and (mine / "pi_force_law.py").read_text() == "# my own\n"
    assert CliRunner().invoke(cli.app, ["example", "nope", "x"]).exit_code == 2


def test_a_cold_kernel_cache_is_said_once(tmp_path):
    """With numba's cache empty, the first ``ddarm run`` says it compiles the kernels (how
    many, about how long, where they are kept); the next run, cached, says nothing of it."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    args = [sys.executable, "-m", "ddarm", "run", "press_soft", "--set", "duration_s=0.2",
            "--no-plots"]  # fmt: skip
    first = subprocess.run([*args, "--out", "a"], cwd=tmp_path, env=env, capture_output=True,
                           text=True, timeout=600)  # fmt: skip
    assert first.returncode == 0, first.stderr
    said = " ".join(first.stderr.split())
    assert "compiling ddarm's kernels once" in said and str(tmp_path / "cache") in said
    second = subprocess.run([*args, "--out", "b"], cwd=tmp_path, env=env, capture_output=True,
                            text=True, timeout=600)  # fmt: skip
    assert second.returncode == 0 and "compiling" not in second.stderr


def test_a_variant_never_replaces_the_default_folder_of_another(tmp_path, monkeypatch):
    """The default output folder is named by what differs from the scenario's file: a run of
    another law or other overrides goes to its own folder; overrides that make no file name
    become a digest."""
    from ddarm.run.folder import default_folder

    assert default_folder("press_soft") == Path("out/press_soft")
    assert default_folder("press_soft", "integral") == Path("out/press_soft@integral")
    assert default_folder("p", "laws/mine.py:My") == Path("out/p@My")
    assert default_folder("p", None, ["duration_s=2"]) == Path("out/p+duration_s=2")
    quoted = default_folder("p", None, ['plant.environment="steel_z"'])
    assert quoted.name.startswith("p+") and len(quoted.name) == 10  # "1" and 1 differ: a digest
    assert default_folder("p", None, ["a=1+b=2"]) != default_folder("p", None, ["a=1", "b=2"])
    odd = default_folder("p", None, ["reference.force.segments=[{start_s=0, force_N=5}]"])
    assert odd.name.startswith("p+") and len(odd.name) == 10
    monkeypatch.chdir(tmp_path)
    base = ["run", "press_soft", "--set", "duration_s=0.2", "--no-plots"]
    assert CliRunner().invoke(cli.app, base).exit_code == 0
    assert CliRunner().invoke(cli.app, [*base, "--controller", "proportional"]).exit_code == 0
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "press_soft+duration_s=0.2", "press_soft@proportional+duration_s=0.2"]  # fmt: skip


def test_the_law_catalog_is_the_laws_own_word():
    """Each shipped law the catalog lists (read by ``ddarm list`` without importing it) is
    the class it names, with that class's name and description; the listed environments are
    what MuJoCo reads of the shipped files."""
    from ddarm.control.catalog import SHIPPED_LAWS
    from ddarm.control.registry import SHIPPED
    from ddarm.plant.environments import available_environments, listed_environments

    assert list(SHIPPED) == list(SHIPPED_LAWS)
    for name, (spec, description) in SHIPPED_LAWS.items():
        cls = SHIPPED[name]
        assert f"{cls.__module__}:{cls.__qualname__}" == spec and cls.law == name
        assert cls.description == description, name
    read = available_environments()
    assert listed_environments() == read and all(info is not None for info in read.values())


def test_the_cold_cache_line_is_said_when_a_kernel_compiles(tmp_path, monkeypatch):
    """The first-run line comes from numba's compile event, which fires only on a cache miss:
    said once per group (the potentials', the others), with the estimate of that group, and
    the time compiled is counted; a kernel inlined into its callers is not counted as one
    (it is compiled inside them)."""
    import importlib.util

    from ddarm.core.kernels import (
        COMPILE_S_PER_KERNEL,
        POTENTIALS_COMPILE_S,
        KernelCache,
        compile_notice,
        kernel_cache,
        notice,
    )

    cache = KernelCache(15, 15, Path("/c"), 9)
    assert f"about {round(6 * COMPILE_S_PER_KERNEL)} s" in notice("ddarm.sensing.tick", cache)
    assert f"about {POTENTIALS_COMPILE_S:.0f} s" in notice("ddarm.potentials.compiled", cache)
    source = tmp_path / "probe_kernels.py"
    source.write_text(
        "import numba\n\n"
        "@numba.njit(cache=True)\ndef plain(x):\n    return x + 1\n\n"
        "@numba.njit(cache=True)\ndef other(x):\n    return x + 3\n\n"
        "@numba.njit(cache=True, inline='always')\ndef inlined(x):\n    return x + 2\n"
    )
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "cache"))
    before = kernel_cache().kernels
    spec = importlib.util.spec_from_file_location("ddarm.probe_kernels", source)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "ddarm.probe_kernels", module)
    spec.loader.exec_module(module)
    assert kernel_cache().kernels == before + 2
    said: list[str] = []
    with compile_notice(said.append) as watch:
        assert module.plain(1) == 2 and module.other(1) == 4  # two compilations, one line
    assert len(said) == 1 and said[0].startswith("compiling ddarm's kernels once: about")
    assert watch.seconds > 0
    with compile_notice(said.append) as again:
        assert module.plain(2) == 3  # compiled in this process: nothing to say
    assert len(said) == 1 and again.seconds == 0


def test_a_missing_dependency_is_named_not_traced(tmp_path):
    """An installation that lacks a dependency (Pinocchio here) gets one line naming the
    module and the package to install, and exit 1, not a traceback."""
    probe = (
        "import sys\n"
        "sys.modules['pinocchio'] = None\n"
        "from ddarm.cli.app import main\n"
        "sys.argv = ['ddarm', 'run', 'press_soft', '--set', 'duration_s=0.2', '--no-plots']\n"
        "main()\n"
    )
    r = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, capture_output=True,
                       text=True, timeout=300)  # fmt: skip
    assert r.returncode == 1
    assert "cannot import 'pinocchio'" in r.stderr and "pip install pin" in r.stderr
    assert "Traceback" not in r.stderr
