"""`ddarm`: run scenarios and list what ships. JSON on stdout with `--json`; everything
human goes to stderr. Exit codes: 0 success, 1 the run failed (partial log written),
2 bad input, 3 a completed run that is not stable (with --require-stable), 130 interrupted
(Ctrl-C; the ticks done are written)."""

from __future__ import annotations

import ast
import importlib
import importlib.util
import sys
from functools import cache
from importlib.metadata import PackageNotFoundError, version
from typing import Annotated, Any

import typer
import typer.main
from typer.core import TyperCommand, TyperGroup

from ddarm import __version__
from ddarm.core.names import nearest

#: Each command and the module that holds it, in the order the help lists them. A command's
#: module is imported only when the command runs (or its own help is asked for), so that
#: ``ddarm --help`` and ``ddarm --version`` import no simulation library; the listing reads
#: each command's help off its module's source.
COMMANDS: dict[str, str] = {
    "run": "ddarm.cli.running",
    "view": "ddarm.cli.viewing",
    "recover": "ddarm.cli.running",
    "robustness": "ddarm.cli.batch",
    "map": "ddarm.cli.batch",
    "sweep": "ddarm.cli.batch",
    "reproduce": "ddarm.cli.reproducing",
    "analyze": "ddarm.cli.studies",
    "identify": "ddarm.cli.studies",
    "export": "ddarm.cli.exporting",
    "list": "ddarm.cli.listing",
    "schema": "ddarm.cli.listing",
    "example": "ddarm.cli.examples",
}


@cache
def command_helps(module: str) -> dict[str, str]:
    """The help of each command of ``module`` (its function's docstring), by command name,
    read off the module's source without importing it."""
    spec = importlib.util.find_spec(module)
    get_source = getattr(getattr(spec, "loader", None), "get_source", None)
    source = get_source(module) if get_source is not None else None
    if source is None:  # no source to read (an install of bytecode only): its own helps
        group = typer.main.get_group(importlib.import_module(module).app)
        return {name: c.help or "" for name, c in group.commands.items()}
    tree = ast.parse(source)
    helps: dict[str, str] = {}
    for node in tree.body:
        if not isinstance(node, ast.FunctionDef):
            continue
        for deco in node.decorator_list:
            if isinstance(deco, ast.Call) and ast.unparse(deco.func) == "app.command":
                named = [a.value for a in deco.args if isinstance(a, ast.Constant)]
                named += [k.value.value for k in deco.keywords
                          if k.arg == "name" and isinstance(k.value, ast.Constant)]  # fmt: skip
                name = named[0] if named else node.name.lower().replace("_", "-")  # as typer
                helps[str(name)] = ast.get_docstring(node) or ""
    return helps


def load_command(name: str) -> Any:
    """The command ``name``, its module imported."""
    group = typer.main.get_group(importlib.import_module(COMMANDS[name]).app)
    command = group.commands[name]
    command.name = name
    return command


class LazyGroup(TyperGroup):
    """The ``ddarm`` group: its commands are loaded when they run, and listed from their
    source (:func:`command_helps`) in the help."""

    listing = False  # set on the instance while its help is formatted

    def list_commands(self, ctx: Any) -> list[str]:
        return list(COMMANDS)

    def get_command(self, ctx: Any, cmd_name: str) -> Any:
        if cmd_name not in COMMANDS:
            return None
        if self.listing:  # the help's table: the name and the help, nothing imported
            text = command_helps(COMMANDS[cmd_name]).get(cmd_name, "")
            return TyperCommand(cmd_name, help=text)
        return load_command(cmd_name)

    def resolve_command(self, ctx: Any, args: list[str]) -> Any:
        name = args[0] if args else ""
        if name not in COMMANDS and not name.startswith("-") and not ctx.resilient_parsing:
            close = nearest(name, COMMANDS)
            hint = f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""
            ctx.fail(f"no such command {name!r}{hint}; the commands: {', '.join(COMMANDS)}")
        return super().resolve_command(ctx, args)

    def format_help(self, ctx: Any, formatter: Any) -> None:
        self.listing = True
        try:
            super().format_help(ctx, formatter)
        finally:
            self.listing = False


app = typer.Typer(cls=LazyGroup, add_completion=True, help=__doc__, rich_markup_mode="markdown")


#: ddarm's dependencies by the module they import as -> the distribution that provides it.
DEPENDENCIES = {
    "mujoco": "mujoco", "pinocchio": "pin", "numpy": "numpy", "scipy": "scipy",
    "numba": "numba", "rerun": "rerun-sdk", "control": "control", "matplotlib": "matplotlib",
    "pydantic": "pydantic", "rich": "rich",
}  # fmt: skip


def versions_line() -> str:
    """ddarm's version and those of the libraries that compute a run, read off the installed
    distributions' metadata (nothing is imported)."""

    def of(*dists: str) -> str:
        for dist in dists:  # the first distribution name that is installed (pip's, conda's)
            try:
                return version(dist)
            except PackageNotFoundError:
                continue
        return "not installed"

    python = ".".join(str(v) for v in sys.version_info[:3])
    pinocchio = of(DEPENDENCIES["pinocchio"])
    return f"ddarm {__version__} (MuJoCo {of('mujoco')}, Pinocchio {pinocchio}, Python {python})"


def _version(value: bool) -> None:
    if value:
        sys.stdout.write(versions_line() + "\n")
        raise typer.Exit(0)


@app.callback(invoke_without_command=True)
def _main(
    ctx: typer.Context,
    version: Annotated[
        bool,
        typer.Option(
            "--version", callback=_version, is_eager=True, help="print the versions and exit"
        ),
    ] = False,
) -> None:
    """ddarm: force control of the CMU DD Arm II in MuJoCo (Volpe, 1990)."""
    if ctx.invoked_subcommand is None:  # no command: the help, and success
        typer.echo(ctx.get_help())
        raise typer.Exit(0)


def main() -> Any:
    """Console entry point."""
    try:
        app()
    except KeyboardInterrupt:  # outside a run (a run keeps its ticks and exits 130 itself)
        sys.stderr.write("interrupted\n")
        raise SystemExit(130) from None
    except ModuleNotFoundError as exc:  # an installation without one of its dependencies
        missing = (exc.name or "").split(".")[0]
        if missing not in DEPENDENCIES:
            raise
        sys.stderr.write(
            f"error: ddarm cannot import {missing!r} ({exc}): the installation lacks the "
            f"package {DEPENDENCIES[missing]!r}; install it (pip install "
            f"{DEPENDENCIES[missing]}) or reinstall ddarm\n"
        )
        raise SystemExit(1) from None
