"""`ddarm reproduce`: the thesis' claims by chapter, their figures and the gallery
(:mod:`ddarm.reproduce`)."""

from __future__ import annotations

import sys
from dataclasses import asdict
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table

from ddarm.cli.common import ForceOption, counting, err, fail, say
from ddarm.core.jsonsafe import dumps
from ddarm.errors import DdarmError
from ddarm.reproduce.runner import reproduce as run_reproduction
from ddarm.reproduce.runner import steps

app = typer.Typer(rich_markup_mode="markdown")


@app.command()
def reproduce(
    target: Annotated[
        str,
        typer.Argument(
            help="all, ch2, ch3, ch4, ch5, ch6, ch7, ch8, contact, perception, assembly, or a "
            "figure such as fig6.13"
        ),
    ] = "all",
    out: Annotated[Path, typer.Option(help="folder for the figures")] = Path("out/reproduce"),
    figures: Annotated[bool, typer.Option(help="write the thesis-style figures")] = True,
    json_: Annotated[bool, typer.Option("--json", help="print the claims as a JSON list")] = False,
    set_: Annotated[
        list[str] | None,
        typer.Option(
            "--set",
            help="override KEY=VALUE in every arm run and model the claims make (before "
            'their own), e.g. plant.variant="as_measured"; the planar arms of ch. 7 take none, '
            "and a DD Arm II variant does not fit ch. 8's seven-joint arm (its claims fail)",
        ),
    ] = None,
    force: ForceOption = False,
) -> None:
    """Reproduce the thesis' experiments: a table of claim, thesis, simulation, pass/fail.

    Exit code 1 if any claim fails."""
    total = steps(target, figures)
    try:
        with counting(f"reproduce {target}", total) as progress:
            done = [0]

            def step() -> None:
                done[0] += 1
                progress(done[0], total)

            r = run_reproduction(target, out, figures=figures, force=force, sets=set_ or [],
                                 progress=step)  # fmt: skip
    except DdarmError as exc:
        raise fail(exc) from None
    if json_:
        sys.stdout.write(dumps([asdict(c) for c in r.claims]) + "\n")
    else:
        table = Table(title=escape(f"reproduce {target}"))
        for col in ("fig.", "claim", "thesis", "simulated", ""):
            table.add_column(col)
        for c in r.claims:
            mark = "[green]pass" if c.passed else "[red]FAIL"
            table.add_row(*(escape(x) for x in (c.figure, c.claim, c.thesis, c.simulated)), mark)
        err.print(table)
        if r.figures:
            say(f"figures in {out}/ ({len(r.figures)} files)")
    if r.gallery is not None:
        say(f"gallery: {r.gallery[1]} (and {r.gallery[0].name})")
    if not r.passed:
        raise typer.Exit(1)
