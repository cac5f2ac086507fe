"""The command line as a reference page, generated from the typer app itself (typer's own
Markdown generator): every command, argument and option with its help and default. The
documentation site's "Command line" reference is :func:`cli_markdown`."""

from __future__ import annotations

import re

import typer
import typer.main
from typer.cli import get_docs_for_click

from ddarm.cli.app import app


def cli_markdown(heading_shift: int = 1) -> str:
    """Markdown for ``ddarm`` and each of its commands; headings shifted down by
    ``heading_shift`` levels so the page's own title stays the only top-level one."""

    command = typer.main.get_command(app)
    ctx = typer.Context(command, info_name="ddarm")
    text = get_docs_for_click(obj=command, ctx=ctx, name="ddarm")
    return re.sub(
        r"^(#+) ", lambda m: "#" * (len(m.group(1)) + heading_shift) + " ", text, flags=re.M
    )
