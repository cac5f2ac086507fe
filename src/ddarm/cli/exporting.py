"""`ddarm export`: a saved run as a rosbag2 for ROS 2's tools, or as a CSV or Parquet table
(:func:`ddarm.integrations.export.export_run`)."""

from __future__ import annotations

import sys
from contextlib import nullcontext
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape
from rich.table import Table

from ddarm.cli.common import ForceOption, err, fail, say
from ddarm.core.jsonsafe import dumps
from ddarm.errors import DdarmError, InputError
from ddarm.integrations.export import FORMATS, Exported, export_run

app = typer.Typer(rich_markup_mode="markdown")


@app.command()
def export(
    run: Annotated[Path, typer.Argument(help="a run folder (ddarm run's --out) or its run.npz")],
    format_: Annotated[
        str,
        typer.Option(
            "--format",
            help=f"what to write: {', '.join(FORMATS)} (rosbag2 needs pip install 'ddarm[ros]')",
        ),
    ],
    out: Annotated[
        Path | None,
        typer.Option(help="the export's folder (default: RUN-FORMAT beside the run folder)"),
    ] = None,
    json_: Annotated[
        bool, typer.Option("--json", help="print what was written as JSON on stdout")
    ] = False,
    force: ForceOption = False,
) -> None:
    """Export a saved run for other tools: a rosbag2 (MCAP) of standard ROS 2 messages (joint
    states, the measured, true and reference force, the tool's pose on /tf, the controller
    mode) stamped at the run's tick times, or its per-tick arrays as one CSV or Parquet table.
    The folder is written whole or not at all; only an earlier export's files are replaced."""
    try:
        status = err.status("exporting …") if not json_ and err.is_terminal else nullcontext()
        with status:
            done = export_run(run, format_, out, force)
    except OSError as exc:  # reading the run (writing it is OutputError, exit 1)
        raise fail(InputError(f"{run}: cannot read it ({exc.strerror or exc})")) from None
    except DdarmError as exc:
        raise fail(exc) from None
    if json_:
        sys.stdout.write(dumps(done.record()) + "\n")
        return
    _report(done)


def _report(done: Exported) -> None:
    """What was written, on stderr: the topics (or the columns) and how to open it."""
    span = f"{done.ticks} ticks, {done.start_ns} to {done.end_ns} ns from the run's t = 0"
    files = ", ".join(done.files)
    say(f"{done.format} of {done.scenario} ({done.status}; {span}) in {done.path}/ ({files})")
    if done.format != "rosbag2":
        say(f"{len(done.columns)} columns, {done.ticks} rows")
        return
    t = Table(show_header=True, header_style="bold")
    for head in ("topic", "type", "frame_id", "messages"):
        t.add_column(head)
    for topic in done.topics:
        t.add_row(escape(topic.topic), topic.msgtype, topic.frame_id or "-", str(topic.messages))
    err.print(t)
    mcap = next(f for f in done.files if f.endswith(".mcap"))
    say(f"open it with: ros2 bag info {done.path}; or {done.path / mcap} in Foxglove or "
        "PlotJuggler")  # fmt: skip
