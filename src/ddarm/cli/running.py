"""`ddarm run` and `ddarm recover`: a scenario run into its folder
(:func:`ddarm.run.folder.run_into_folder`), and a killed run's checkpoint turned into it
(:func:`ddarm.run.recover.recover`)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from ddarm import planar
from ddarm.cli.common import (
    ForceOption,
    ddarm_warnings,
    err,
    fail,
    print_summary,
    print_table,
    progress_bar,
    say,
    unstable,
    written,
)
from ddarm.cli.viewing import has_display, open_viewer
from ddarm.core.jsonsafe import dumps
from ddarm.core.kernels import compile_notice
from ddarm.errors import DdarmError, InputError
from ddarm.results import outputs
from ddarm.run.folder import FolderRun, default_folder, run_into_folder
from ddarm.run.loop import Simulation
from ddarm.run.recover import recover as recover_run
from ddarm.scenario import load_scenario, scenario_kind
from ddarm.scenario.overrides import controller_override

app = typer.Typer(rich_markup_mode="markdown")


SetOption = Annotated[
    list[str] | None, typer.Option("--set", help="override KEY=VALUE, e.g. duration_s=2")
]
ControllerOption = Annotated[
    str | None,
    typer.Option(
        help="run this controller instead of the scenario's: a preset name or file, a law "
        "name, package.module:Class or path/to/file.py:Class"
    ),
]
JsonOption = Annotated[bool, typer.Option("--json", help="print the summary as JSON on stdout")]
ViewOption = Annotated[
    bool,
    typer.Option(help="open the recording (native viewer, or the web viewer without a display)"),
]
ArrowOption = Annotated[
    float,
    typer.Option(
        help="length of the commanded-force arrow in the recording's 3D view, metres per "
        "newton (0.01: 20 N is 20 cm)"
    ),
]
StableOption = Annotated[
    bool,
    typer.Option(help="exit 3 when the run completes but its metrics say stable = false (for CI)"),
]
PortOption = Annotated[
    int, typer.Option(help="with --view: web viewer port (the data port is the next one)")
]
CheckpointOption = Annotated[
    float,
    typer.Option(
        help="the longest checkpoint chunk (seconds of simulated time): a run longer than "
        "1 s writes its columns (and recording) to OUT.checkpoint/ as it goes, in chunks "
        "from 1 s up to the lesser of this and a tenth of the run, so a killed run loses "
        "at most one chunk (ddarm recover); 0: no checkpoints"
    ),
]


@app.command()
def run(
    scenario: Annotated[str, typer.Argument(help="scenario file or name (see `ddarm list`)")],
    set_: SetOption = None,
    controller: ControllerOption = None,
    out: Annotated[
        Path | None,
        typer.Option(
            help="output folder (default out/SCENARIO, with @LAW for --controller and "
            "+KEY=VALUE for each --set, so a variant never replaces the plain run)"
        ),
    ] = None,
    json_: JsonOption = False,
    plots: Annotated[bool, typer.Option(help="write PNG plots")] = True,
    rrd: Annotated[
        Path | None, typer.Option(help="also write a rerun recording to this .rrd file")
    ] = None,
    view: ViewOption = False,
    force_arrow: ArrowOption = 0.01,
    require_stable: StableOption = False,
    port: PortOption = 9090,
    checkpoint_s: CheckpointOption = 10.0,
    force: ForceOption = False,
) -> None:
    """Run a scenario; write run.npz, summary.json and plots/ into the output folder (and a
    rerun recording with --rrd or --view)."""
    try:
        if view and not 1 <= port <= 65534:
            raise InputError(
                f"--port {port}: must be in [1, 65534] (the data port is the next one)"
            )
        if scenario_kind(scenario) == "planar":
            return _run_planar(scenario, set_ or [], out, json_, plots, force, controller)
        sets = [*(controller_override(controller) if controller else []), *(set_ or [])]
        with compile_notice(say) as compiled:  # says so when a kernel is not cached
            with ddarm_warnings():
                sim = Simulation(load_scenario(scenario, sets))
            out_dir = out or default_folder(sim.resolved.scenario.name, controller, set_ or [])
            if rrd is None and view:
                rrd = out_dir / "recording.rrd"
            with progress_bar(sim.resolved.scenario, sim.n_ticks) as progress:
                done = run_into_folder(
                    sim, out_dir, scenario=scenario, sets=sets, force=force, plots=plots, rrd=rrd,
                    force_arrow_m_per_N=force_arrow, checkpoint_s=checkpoint_s, progress=progress,
                )  # fmt: skip
    except DdarmError as exc:
        raise fail(exc) from None
    _report(done, json_)
    if compiled.said:
        say(f"({compiled.seconds:.1f} s of this run went to compiling kernels; later runs skip it)")
    if view and done.rrd is not None:
        try:
            open_viewer(done.rrd, web=not has_display(), port=port)
        except InputError as exc:
            raise fail(exc) from None
    if done.log.error is not None:
        raise fail(done.log.error)
    if require_stable and not done.log.metrics.get("stable", False):
        raise unstable(done.log.scenario_name, done.log.metrics)


def _report(done: FolderRun, json_: bool) -> None:
    """A run's summary (JSON on stdout, or the table), where it went and what MuJoCo said."""
    log = done.log
    if done.rrd is not None:
        err.print(f"recording: {done.rrd}  (open it with: ddarm view {done.rrd})", markup=False)
    summary = log.summary()
    if json_:
        sys.stdout.write(dumps(summary) + "\n")
    else:
        print_summary(summary, done.out_dir)
    if done.beside:
        say(f"the run did not complete, so its outputs went to {done.out_dir}/; the complete "
            f"result in {done.asked}/ is kept")  # fmt: skip
    for said in log.tool_messages:  # MuJoCo's warnings, one line (ddarm.core.toollogs)
        err.print(said, markup=False, highlight=False, soft_wrap=True)


@app.command()
def recover(
    folder: Annotated[
        Path, typer.Argument(help="a killed run's checkpoint folder (OUT.checkpoint)")
    ],
    out: Annotated[
        Path | None,
        typer.Option(help="output folder (default: the run's own); the recording goes in it too"),
    ] = None,
    rrd: Annotated[
        Path | None, typer.Option(help="write the recording here (default: where the run did)")
    ] = None,
    clean: Annotated[
        bool,
        typer.Option(help="remove the checkpoint after a successful recovery (kept otherwise)"),
    ] = False,
    json_: Annotated[
        bool, typer.Option("--json", help="print the summary as JSON on stdout")
    ] = False,
    force: ForceOption = False,
) -> None:
    """Turn a killed run's checkpoint into its output folder: run.npz, summary.json, plots and
    recording, from every chunk that was written whole (those after a missing or damaged chunk
    too; the missing ticks are named). A run recovered whole has the status it would have had;
    a partial one is failed, and goes beside a complete result (NAME.failed) rather than
    replacing it. The scenario is resolved again as the run was invoked. The checkpoint is
    kept unless --clean; a running run's checkpoint is refused. Exit 0 when the recovery
    succeeds, whatever the run's status (summary.json says it)."""
    try:
        with ddarm_warnings():
            r = recover_run(folder, out, rrd, clean, force)
    except OSError as exc:
        raise fail(outputs.OutputError(out or folder, exc)) from None
    except DdarmError as exc:
        raise fail(exc) from None
    summary = r.log.summary()
    if json_:
        sys.stdout.write(dumps(summary) + "\n")
    else:
        print_summary(summary, r.out_dir)
    cp = r.checkpoint
    for i, why in cp.damaged:
        say(f"chunk {i} of {folder} was not used: {why}")
    if r.log.error is not None:
        say(f"recovered: {r.log.error}")
    else:
        say(f"recovered whole: all {cp.ticks} ticks (status {summary['status']})")
    if r.beside:
        say(f"written beside the complete result it would have replaced: {r.out_dir}/")
    if r.rrd is not None:
        say(f"recording: {r.rrd}")
    if r.cleaned:
        say(f"removed the checkpoint {folder}")
    else:
        say(f"the checkpoint is kept; remove it with: ddarm recover {folder} --clean")


def _run_planar(
    scenario: str,
    sets: list[str],
    out: Path | None,
    json_: bool,
    plots: bool,
    force: bool,
    controller: str | None,
) -> None:
    """A chapter-7 planar-arm scenario: run.npz (t_s, q_rad, joints_xy), summary.json and
    plots/path.png."""

    if controller:
        raise InputError(
            f"--controller {controller}: {scenario} is a planar-arm scenario "
            "(chapter 7), whose potentials are its controller; it takes no law"
        )

    sc = planar.load_planar_scenario(scenario, sets)
    out_dir = out or default_folder(sc.name, None, sets)
    outputs.claim(out_dir, force, outputs.RUN_FILES)  # before the run
    with err.status(f"{sc.name} …"):
        run = planar.run_scenario(sc)
    with outputs.output_folder(out_dir, force, names=outputs.RUN_FILES) as staged:
        planar.write_into(sc, run, staged)
        if plots:
            from ddarm.viz.planar_plots import write_planar_plots  # lazy: matplotlib, for plots

            write_planar_plots(sc, run, staged / "plots")
    summary = planar.summary(sc, run)
    if json_:
        sys.stdout.write(dumps(summary) + "\n")
        return
    print_table(f"{sc.name} (planar)", [], summary)
    err.print(written(out_dir), markup=False)
