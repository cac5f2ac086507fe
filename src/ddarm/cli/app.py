"""``ddarm``: run scenarios and list what ships. JSON on stdout with ``--json``; everything
human goes to stderr. Exit codes: 0 success, 1 the run failed (partial log written),
2 bad input."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from ddarm.errors import DdarmError, InputError

app = typer.Typer(add_completion=False, no_args_is_help=True, help=__doc__)
err = Console(stderr=True)

#: Runs whose simulated duration exceeds this get a progress bar [s].
PROGRESS_MIN_DURATION_S = 5.0


def _fail(exc: DdarmError) -> typer.Exit:
    code = 2 if isinstance(exc, InputError) else 1
    err.print(f"[bold red]error:[/] {exc}", highlight=False, markup=True, soft_wrap=True)
    return typer.Exit(code)


@app.command()
def run(
    scenario: Annotated[str, typer.Argument(help="scenario file or name (see `ddarm list`)")],
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="override KEY=VALUE, e.g. duration_s=2")
    ] = None,
    out: Annotated[Path | None, typer.Option(help="output folder (default out/<scenario>)")] = None,
    json_: Annotated[
        bool, typer.Option("--json", help="print the summary as JSON on stdout")
    ] = False,
    plots: Annotated[bool, typer.Option(help="write PNG plots")] = True,
) -> None:
    """Run a scenario; write run.npz, summary.json and plots/ into the output folder."""
    from ddarm import loop
    from ddarm.scenario import load_scenario
    from ddarm.viz import write_run_plots

    try:
        resolved = load_scenario(scenario, set_ or [])
        sim = loop.build(resolved)
    except DdarmError as exc:
        raise _fail(exc) from None
    out_dir = out or Path("out") / resolved.scenario.name
    show = resolved.scenario.duration_s > PROGRESS_MIN_DURATION_S and err.is_terminal
    if show:
        with Progress(
            TextColumn(f"[bold]{resolved.scenario.name}"),
            BarColumn(),
            TextColumn("{task.percentage:>3.0f}%"),
            TimeRemainingColumn(),
            console=err,
            transient=True,
        ) as bar:
            task = bar.add_task("run", total=sim.n_ticks)
            log = loop.run(sim, lambda k, n: bar.update(task, completed=k))
    else:
        log = loop.run(sim)
    paths = log.save(out_dir)
    if plots and log.arrays["t_s"].size > 1:
        write_run_plots(log, out_dir / "plots")
    summary = log.summary()
    if json_:
        sys.stdout.write(json.dumps(summary) + "\n")
    else:
        _print_summary(summary, paths["summary"].parent)
    if log.error is not None:
        raise _fail(log.error)


def _print_summary(summary: dict, out_dir: Path) -> None:
    t = Table(title=f"{summary['scenario']} ({summary['status']})", show_header=False)
    t.add_row("simulated", f"{summary['sim_time_s']:.3f} s")
    t.add_row("wall time", f"{summary['wall_time_s']:.2f} s")
    rtf = summary["real_time_factor"]
    t.add_row("real-time factor", f"{rtf:.1f}" if rtf else "-")
    for k, v in summary["metrics"].items():
        t.add_row(k, f"{v:.4g}" if isinstance(v, float) else str(v))
    err.print(t)
    err.print(f"outputs in {out_dir}/ (run.npz, summary.json, plots/)")


@app.command()
def sweep(
    scenario: Annotated[str, typer.Argument(help="scenario file or name")],
    grid: Annotated[
        list[str], typer.Option(help="KEY=START:STOP:COUNT or KEY=V1,V2,... (repeatable)")
    ],
    set_: Annotated[list[str] | None, typer.Option("--set", help="override KEY=VALUE")] = None,
    workers: Annotated[
        int | None, typer.Option(help="worker processes (default: all cores)")
    ] = None,
    json_: Annotated[bool, typer.Option("--json", help="print the rows as a JSON list")] = False,
) -> None:
    """Run a scenario over a grid of overrides in parallel; one row of metrics per point."""
    from ddarm.sweep import parse_grid
    from ddarm.sweep import sweep as run_sweep

    try:
        grids = [parse_grid(g) for g in grid]
        with Progress(
            TextColumn("[bold]sweep"),
            BarColumn(),
            TextColumn("{task.completed}/{task.total}"),
            TimeRemainingColumn(),
            console=err,
            transient=True,
            disable=not err.is_terminal,
        ) as bar:
            n = 1
            for _, values in grids:
                n *= len(values)
            task = bar.add_task("sweep", total=n)
            rows = run_sweep(
                scenario, grids, set_ or [], workers, lambda k, _n: bar.update(task, completed=k)
            )
    except DdarmError as exc:
        raise _fail(exc) from None
    if json_:
        sys.stdout.write(json.dumps(rows) + "\n")
        return
    keys = [k for k, _ in grids]
    shown = [*keys, "stable", "contact_losses", "peak_force_meas_N", "dominant_freq_rad_s"]
    table = Table(title=f"sweep of {scenario}")
    for k in shown:
        table.add_column(k)
    for r in rows:
        table.add_row(
            *(f"{r[k]:.4g}" if isinstance(r.get(k), float) else str(r.get(k)) for k in shown)
        )
    err.print(table)


@app.command()
def reproduce(
    target: Annotated[str, typer.Argument(help="all, ch6, or a figure such as fig6.13")] = "all",
    out: Annotated[Path, typer.Option(help="folder for the figures")] = Path("out/reproduce"),
    figures: Annotated[bool, typer.Option(help="write the thesis-style figures")] = True,
    json_: Annotated[bool, typer.Option("--json", help="print the claims as a JSON list")] = False,
) -> None:
    """Reproduce the thesis' experiments: a table of claim, thesis, simulation, pass/fail.

    Exit code 1 if any claim fails."""
    from dataclasses import asdict

    from ddarm.reproduce import run_claims
    from ddarm.reproduce.figures import figure_scenarios, write_figure

    with err.status(f"reproducing {target} …"):
        claims = run_claims(target)
        written = [write_figure(n, out) for n in figure_scenarios(target)] if figures else []
    if not claims:
        raise _fail(InputError(f"no claims for {target!r}; expected all, ch6 or e.g. fig6.13"))
    if json_:
        sys.stdout.write(json.dumps([asdict(c) for c in claims]) + "\n")
    else:
        table = Table(title=f"reproduce {target}")
        for col in ("fig.", "claim", "thesis", "simulated", ""):
            table.add_column(col)
        for c in claims:
            mark = "[green]pass" if c.passed else "[red]FAIL"
            table.add_row(c.figure, c.claim, c.thesis, c.simulated, mark)
        err.print(table)
        if written:
            err.print(f"figures in {out}/ ({len(written)} files)")
    if not all(c.passed for c in claims):
        raise typer.Exit(1)


@app.command("list")
def list_(
    json_: Annotated[bool, typer.Option("--json", help="print as JSON on stdout")] = False,
) -> None:
    """List scenarios, controllers, models and environments."""
    import tomllib

    from ddarm.plant import ENVIRONMENTS, available_models
    from ddarm.scenario import available_controllers, available_scenarios, load_controller_preset

    items: dict[str, dict[str, str]] = {
        "scenarios": {},
        "controllers": {},
        "models": {},
        "environments": {},
    }
    for name, path in available_scenarios().items():
        with path.open("rb") as fh:
            items["scenarios"][name] = str(tomllib.load(fh).get("description", ""))
    for name in available_controllers():
        try:
            items["controllers"][name] = load_controller_preset(name).description
        except DdarmError as exc:
            items["controllers"][name] = f"(invalid: {exc})"
    for name in available_models():
        items["models"][name] = _model_description(name)
    items["environments"] = dict(ENVIRONMENTS)
    if json_:
        sys.stdout.write(json.dumps(items) + "\n")
        return
    for kind, entries in items.items():
        table = Table(title=kind, show_header=False, title_justify="left")
        for name, desc in entries.items():
            table.add_row(f"[bold]{name}", desc)
        err.print(table)


def _model_description(name: str) -> str:
    from ddarm.paths import MODELS_DIR

    text = (MODELS_DIR / f"{name}.xml").read_text()
    if "<!--" in text:
        first = text.split("<!--", 1)[1].split("-->", 1)[0].strip().splitlines()[0]
        return first.removeprefix("ddarm: ").strip()
    return ""


def main() -> None:
    """Console entry point."""
    app()
