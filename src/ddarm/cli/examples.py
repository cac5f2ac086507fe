"""`ddarm example`: the examples that ship with ddarm (the notebook that reads a run, a user's
PI force law and the script that compares it with the shipped law), copied into a folder."""

from __future__ import annotations

import shutil
from functools import partial
from pathlib import Path
from typing import Annotated

import typer

from ddarm.cli.common import fail, say
from ddarm.core import paths
from ddarm.errors import DdarmError, InputError
from ddarm.results import outputs

app = typer.Typer(rich_markup_mode="markdown")

#: What ``ddarm example`` copies, by name: the files of ``examples/``.
EXAMPLES = {
    "notebook": ("reading_a_run.ipynb",),
    "law": ("pi_force_law.py",),
    "compare": ("compare_laws.py", "pi_force_law.py"),
}


def examples_folder() -> Path:
    """Where the shipped examples are (inside the wheel, or a source checkout's examples/)."""
    return paths.packaged_root() / "examples"


def _copy(source: Path, target: Path) -> None:
    shutil.copyfile(source, target)


@app.command("example")
def example(
    name: Annotated[str, typer.Argument(help=f"which: {', '.join(EXAMPLES)} or all")],
    folder: Annotated[Path, typer.Argument(help="the folder to copy it into")] = Path("."),
) -> None:
    """Copy a shipped example into a folder: the notebook that loads a run, plots it and shows
    its recording inline (notebook), a user's PI force law (law), or the script that runs it
    beside the shipped integral law (compare). A file of the same name that is not ddarm's is
    never replaced."""
    try:
        if name != "all" and name not in EXAMPLES:
            raise InputError(
                f"unknown example {name!r}; expected one of {', '.join(EXAMPLES)} or all"
            )
        files = sorted({f for n, fs in EXAMPLES.items() if name in (n, "all") for f in fs})
        source = examples_folder()
        for f in files:
            if not (source / f).is_file():
                raise InputError(f"{source / f}: not found (is ddarm installed whole?)")
            outputs.claim_file(folder / f)
        for f in files:
            outputs.replace_file(folder / f, partial(_copy, source / f))
    except DdarmError as exc:
        raise fail(exc) from None
    say(f"copied into {folder}/: {', '.join(files)}")
