"""`ddarm sweep`, `ddarm map` and `ddarm robustness`: many runs (:mod:`ddarm.batch`), their tables
and figures."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from ddarm.batch import robustness as rb
from ddarm.batch import stability_map as sm
from ddarm.batch.jobs import check_workers
from ddarm.batch.rows import results_name
from ddarm.batch.sweep import parse_grid
from ddarm.batch.sweep import sweep as run_sweep
from ddarm.cli.common import (
    AddressOption,
    BackendOption,
    ForceOption,
    WorkersOption,
    backend_of,
    counting,
    ddarm_warnings,
    err,
    exit_on_failures,
    fail,
    say,
)
from ddarm.cli.tables import text
from ddarm.core.jsonsafe import dumps
from ddarm.errors import DdarmError, InputError
from ddarm.results import outputs
from ddarm.scenario import load_scenario
from ddarm.scenario.overrides import controller_override
from ddarm.viz.figures import panel_figure

app = typer.Typer(rich_markup_mode="markdown")

SetOption = Annotated[list[str] | None, typer.Option("--set", help="override KEY=VALUE")]
ControllerOption = Annotated[
    str | None,
    typer.Option(help="run this controller instead of the scenario's (as `ddarm run`)"),
]
OutOption = Annotated[
    Path, typer.Option(help="the folder the results file and the figure go into by default")
]
FigureOption = Annotated[
    Path | None,
    typer.Option(help="panel figure, one panel per grid point (default OUT/sweep_NAME.png)"),
]
ResultsOption = Annotated[
    Path | None,
    typer.Option(
        help="JSON Lines file each finished point's row is appended to at once "
        "(default OUT/sweep_NAME-DIGEST.jsonl: the digest of the scenario, its overrides and "
        "the grid)"
    ),
]
ResumeOption = Annotated[
    bool, typer.Option(help="take the rows already in the results file; run only the rest")
]
FreshOption = Annotated[
    bool, typer.Option(help="start the results file again, even if it holds an unfinished sweep")
]


@app.command()
def robustness(
    scenarios: Annotated[
        list[str],
        typer.Argument(help="scenario files or names: one column each (their laws compared)"),
    ],
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="override KEY=VALUE for every run")
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option(help="folder for robustness.json and robustness.png (default out/robustness)"),
    ] = None,
    workers: WorkersOption = None,
    json_: Annotated[bool, typer.Option("--json", help="print the rows as a JSON list")] = False,
    backend: BackendOption = "local",
    address: AddressOption = None,
    force: ForceOption = False,
) -> None:
    """Run each scenario without faults and under every fault of the suite (force dropout,
    latency, bias, drift, noise, calibration, resolvers, torque ripple and saturation, model
    inertia and tool mass, environment stiffening), each at a moderate and a severe value;
    print and plot which leave its controller stable, and its true-force tracking error."""

    try:
        check_workers(workers)
        on = backend_of(backend, address)
    except InputError as exc:
        raise fail(exc) from None
    faulted = [x for x in set_ or [] if x.strip().startswith("faults")]
    if faulted:
        raise fail(
            InputError(
                f"--set {faulted[0]}: robustness sets the faults itself (one at a time, against "
                "a baseline without any); vary a fault with ddarm sweep --grid faults.KEY=…"
            )
        )
    out_dir = out or Path("out") / "robustness"
    try:
        staged = outputs.stage(out_dir, force, ["robustness.json", "robustness.png"])
    except InputError as exc:
        raise fail(exc) from None
    try:
        with outputs.filling(staged, out_dir, force):
            total = len(scenarios) * (1 + 2 * len(rb.SUITE))
            with counting("robustness", total) as progress, ddarm_warnings():
                rows = rb.run(scenarios, set_ or [], workers, progress, on)
            (staged / "robustness.json").write_text(dumps(rows, indent=2) + "\n")
            rb.plot(rows, staged / "robustness.png")
    except DdarmError as exc:
        raise fail(exc) from None
    if json_:
        sys.stdout.write(dumps(rows) + "\n")
        return
    err.print(rb.table(rows))
    for line in rb.summary_line(rows):
        err.print(line, highlight=False, markup=False)
    err.print(f"outputs in {out_dir}/ (robustness.json, robustness.png)", markup=False)


@app.command("map")
def map_(
    scenario: Annotated[str, typer.Argument(help="scenario file or name")],
    x: Annotated[str, typer.Option("--x", help="KEY=START:STOP:COUNT (or V1,V2,...) across")],
    y: Annotated[str, typer.Option("--y", help="KEY=START:STOP:COUNT (or V1,V2,...) up")],
    metric: Annotated[
        str, typer.Option(help="what the map shows: stable, growth_rate, rms_error or inserted")
    ] = "growth_rate",
    set_: Annotated[list[str] | None, typer.Option("--set", help="override KEY=VALUE")] = None,
    workers: WorkersOption = None,
    out: Annotated[
        Path | None,
        typer.Option(help="folder for map.png, map.csv and its rows (default out/map_NAME)"),
    ] = None,
    resume: Annotated[
        bool, typer.Option(help="take the points already in its rows file; run only the rest")
    ] = False,
    fresh: Annotated[bool, typer.Option(help="start its rows file again")] = False,
    json_: Annotated[bool, typer.Option("--json", help="print the rows as a JSON list")] = False,
    backend: BackendOption = "local",
    address: AddressOption = None,
    force: ForceOption = False,
) -> None:
    """Simulate a scenario over a grid of two keys and draw a metric as a heat map (map.png,
    with the points in map.csv and map-DIGEST.jsonl). Where x is the law's gain and y a plant
    parameter (the surface's stiffness, damping or mass, or K_v), the continuous model's
    stability limit is drawn over it."""
    out_dir = out or Path("out") / f"map_{Path(scenario).stem}"
    try:
        if resume and fresh:
            raise InputError("--resume and --fresh: choose one")
        check_workers(workers)
        on = backend_of(backend, address)
        gx, gy = parse_grid(x, "--x"), parse_grid(y, "--y")
        with ddarm_warnings():
            load_scenario(scenario, list(set_ or []))
        n = len(gx[1]) * len(gy[1])
        with counting("map", n) as progress, ddarm_warnings():
            done = sm.map_into_folder(scenario, gx, gy, list(set_ or []), out_dir, metric=metric,
                                      workers=workers, resume=resume, fresh=fresh,
                                      progress=progress, backend=on, force=force)  # fmt: skip
    except OSError as exc:
        raise fail(outputs.OutputError(out_dir, exc)) from None
    except DdarmError as exc:
        raise fail(exc) from None
    rows = done.map.rows
    if json_:
        sys.stdout.write(dumps(rows) + "\n")
        return
    say(f"{sum(not r.get('stable') for r in rows)} of {len(rows)} points unstable")
    if done.boundary is None:
        say("no continuous boundary: x is not the law's gain or y not a plant parameter")
    say(f"outputs in {out_dir}/ (map.png, map.csv, {done.rows_file.name})")
    exit_on_failures(rows, [gx[0], gy[0]], False)


@app.command()
def sweep(
    scenario: Annotated[str, typer.Argument(help="scenario file or name")],
    grid: Annotated[
        list[str], typer.Option(help="KEY=START:STOP:COUNT or KEY=V1,V2,... (repeatable)")
    ],
    set_: SetOption = None,
    controller: ControllerOption = None,
    workers: WorkersOption = None,
    json_: Annotated[bool, typer.Option("--json", help="print the rows as a JSON list")] = False,
    out: OutOption = Path("out"),
    figure: FigureOption = None,
    figures: Annotated[bool, typer.Option(help="write the panel figure")] = True,
    require_stable: Annotated[
        bool, typer.Option(help="exit 3 when any point completes with stable = false")
    ] = False,
    results: ResultsOption = None,
    resume: ResumeOption = False,
    fresh: FreshOption = False,
    backend: BackendOption = "local",
    address: AddressOption = None,
    force: ForceOption = False,
) -> None:
    """Run a scenario over a grid of overrides in parallel; one row of metrics per point,
    appended to the results file as each finishes (a killed sweep keeps them: --resume), and
    a figure with one panel per point (measured against reference force, as Fig. 6.1)."""
    name = Path(scenario).stem
    figure = figure or out / f"sweep_{name}.png"
    try:
        if resume and fresh:
            raise InputError("--resume and --fresh: choose one")
        check_workers(workers)
        on = backend_of(backend, address)
        grids = [parse_grid(g) for g in grid]
        sets = [*(controller_override(controller) if controller else []), *(set_ or [])]
        results = results or out / results_name(f"sweep_{name}", scenario, grids, sets)
        if not resume:  # --resume appends to its rows; otherwise the file is started anew
            outputs.claim_file(results, "--results")
        if figures:
            outputs.claim_file(figure, "--figure")
        with ddarm_warnings():
            load_scenario(scenario, sets)  # its warnings once, before the points run
        n = math.prod(len(v) for _, v in grids)
        # the sweep's own warnings too (the rows --resume dropped)
        with counting("sweep", n) as progress, ddarm_warnings():
            rows = run_sweep(scenario, grids, sets, workers, progress, traces=figures,
                             results=results, resume=resume, fresh=fresh, backend=on)  # fmt: skip
        resumed = sum(bool(r.get("resumed")) for r in rows)
        say(f"results: {results}" + (f" ({resumed} of {len(rows)} points resumed)" * resume))
        traces = [r.pop("_trace", None) for r in rows]
        if figures and any(tr is not None for tr in traces):
            title = f"sweep of {name}" + (f" under {controller}" if controller else "")
            _sweep_figure(rows, traces, [k for k, _ in grids], title, figure)
    except DdarmError as exc:
        raise fail(exc) from None
    except KeyboardInterrupt:
        say(f"interrupted: the rows finished are in {results}; continue with --resume")
        raise typer.Exit(130) from None
    _sweep_report(scenario, [k for k, _ in grids], rows, json_, require_stable)


def _sweep_figure(
    rows: list[dict[str, Any]], traces: list[Any], keys: list[str], title: str, path: Path
) -> None:
    """The panel figure of the points that ran here (a resumed or failed point has none)."""
    panels = [
        (", ".join(f"{k.rsplit('.', 1)[-1]} = {r[k]}" for k in keys), SimpleNamespace(arrays=tr))
        for r, tr in zip(rows, traces, strict=True)
        if tr is not None
    ]
    outputs.replace_file(path, lambda p: panel_figure(panels, title, p), "--figure")
    say(f"figure: {path}")


def _sweep_report(
    scenario: str, keys: list[str], rows: list[dict[str, Any]], json_: bool, require_stable: bool
) -> None:
    """The rows (JSON on stdout, or the table), the unstable points, and the exit code."""
    if json_:
        sys.stdout.write(dumps(rows) + "\n")
    else:
        _sweep_table(scenario, keys, rows)
    unstable = [r for r in rows if not r.get("stable", False)]
    where = "; ".join(", ".join(f"{k.rsplit('.', 1)[-1]} = {r[k]}" for k in keys) for r in unstable)
    say(f"{len(unstable)} of {len(rows)} points unstable (stable = false)"
        + (f": {where}" if unstable else ""))  # fmt: skip
    exit_on_failures(rows, keys, require_stable)


def _sweep_table(scenario: str, keys: list[str], rows: list[dict[str, Any]]) -> None:
    shown = [*keys, "stable", "contact_losses", "peak_force_meas_N", "dominant_freq_rad_s"]
    table = Table(title=escape(f"sweep of {scenario}"))
    for k in shown:  # the whole key: its table path over its name, wrapped but never cut
        path, dot, name = k.rpartition(".")
        table.add_column(f"{path}{dot}\n{name}" if path else k, overflow="fold")
    for r in rows:
        table.add_row(*(escape(text(k, r.get(k))) for k in shown))
    err.print(table)
    warned = sum(1 for r in rows if r.get("tool_messages"))
    if warned:  # each row keeps its own line; here, one line for the sweep
        err.print(f"MuJoCo warned at {warned} of {len(rows)} points (tool_messages in their rows)",
                  markup=False, highlight=False, soft_wrap=True)  # fmt: skip
