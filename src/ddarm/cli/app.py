"""`ddarm`: run scenarios and list what ships. JSON on stdout with `--json`; everything
human goes to stderr. Exit codes: 0 success, 1 the run failed (partial log written),
2 bad input, 3 a completed run that is not stable (with --require-stable), 130 interrupted
(Ctrl-C; the ticks done are written)."""

from __future__ import annotations

import contextlib
import math
import os
import re
import sys
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from ddarm.core.jsonsafe import dumps
from ddarm.core.names import natural_key
from ddarm.errors import DdarmError, InputError, RunInterruptedError
from ddarm.results import checkpoint, outputs
from ddarm.results.runlog import RunLog
from ddarm.run import checkpointing

if TYPE_CHECKING:
    from ddarm.batch.jobs import Backend
    from ddarm.run.loop import Simulation

app = typer.Typer(add_completion=True, help=__doc__, rich_markup_mode="markdown")
# emoji off: ":abc:" in a message (an address, a key) prints as written, never as an emoji
err = Console(stderr=True, emoji=False)

#: Writing into a folder that holds files ddarm did not write (ddarm.results.outputs).
ForceOption = Annotated[
    bool,
    typer.Option(
        "--force",
        help="write into an output folder that holds files ddarm did not write: ddarm's files "
        "go beside them, and none of them is replaced or deleted (a file of a name ddarm "
        "writes is refused, --force or not)",
    ),
]


def _versions() -> str:
    from ddarm.results.provenance import versions

    v = versions()
    return (
        f"ddarm {v['ddarm']} (MuJoCo {v['mujoco']}, Pinocchio {v['pinocchio']}, "
        f"Python {v['python']})"
    )


def _version(value: bool) -> None:
    if value:
        sys.stdout.write(_versions() + "\n")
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


@contextmanager
def _ddarm_warnings() -> Iterator[None]:
    """ddarm's own warnings (:class:`~ddarm.plant.DdarmWarning`) printed as `warning:` lines
    when the block ends; any other warning goes its usual way."""
    from ddarm.plant import DdarmWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DdarmWarning)
        try:
            yield
        finally:
            ours = [w for w in caught if issubclass(w.category, DdarmWarning)]
            for w in caught:
                if w not in ours:
                    warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    from rich.markup import escape

    seen = set()
    for w in ours:
        if str(w.message) not in seen:
            seen.add(str(w.message))
            # text, not markup: a message may quote a file's "[/]" or a key's "[0]"
            err.print(f"[bold yellow]warning:[/] {escape(str(w.message))}", highlight=False,
                      soft_wrap=True)  # fmt: skip


def controller_override(spec: str) -> list[str]:
    """`--controller SPEC` as an override of the scenario's whole `[controller]` table: a
    preset name or `.toml` file, else a law spec (a relative `file.py:Class` resolves
    against the current folder). The scenario's gain overrides are dropped, as they belong to
    the law it named; `--set controller.gains.KEY=V` sets new ones."""
    import json as _json

    from ddarm.core import paths

    if spec.endswith(".py"):
        raise InputError(f"--controller {spec}: a law file needs its class too, e.g. {spec}:MyLaw")
    path = paths.locate("controller", spec)
    if path is not None or spec.endswith(".toml"):
        value = str(Path(path).resolve()) if path is not None else spec
        return [f"controller={{preset = {_json.dumps(value)}}}"]
    where, sep, name = spec.rpartition(":")
    if sep and where.endswith(".py") and not Path(where).is_absolute():
        spec = f"{Path(where).resolve()}:{name}"
    return [f"controller={{law = {_json.dumps(spec)}}}"]


#: Runs whose simulated duration exceeds this get a progress bar [s].
PROGRESS_MIN_DURATION_S = 5.0


def _fail(exc: DdarmError) -> typer.Exit:
    from rich.markup import escape

    code = 2 if isinstance(exc, InputError) else 130 if isinstance(exc, RunInterruptedError) else 1
    # the message is text, not markup: "ddarm[cluster]" or a key's "[0]" must print as written
    err.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, markup=True,
              soft_wrap=True)  # fmt: skip
    return typer.Exit(code)


def _say(text: str) -> None:
    """One line of text to the terminal as written: no markup, highlighting or emoji."""
    err.print(text, markup=False, highlight=False, emoji=False, soft_wrap=True)


@app.command()
def run(
    scenario: Annotated[str, typer.Argument(help="scenario file or name (see `ddarm list`)")],
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="override KEY=VALUE, e.g. duration_s=2")
    ] = None,
    controller: Annotated[
        str | None,
        typer.Option(
            help="run this controller instead of the scenario's: a preset name or file, a law "
            "name, package.module:Class or path/to/file.py:Class"
        ),
    ] = None,
    out: Annotated[Path | None, typer.Option(help="output folder (default out/SCENARIO)")] = None,
    json_: Annotated[
        bool, typer.Option("--json", help="print the summary as JSON on stdout")
    ] = False,
    plots: Annotated[bool, typer.Option(help="write PNG plots")] = True,
    rrd: Annotated[
        Path | None, typer.Option(help="also write a rerun recording to this .rrd file")
    ] = None,
    view: Annotated[
        bool,
        typer.Option(
            help="open the recording (native viewer, or the web viewer without a display)"
        ),
    ] = False,
    force_arrow: Annotated[
        float,
        typer.Option(
            help="length of the commanded-force arrow in the recording's 3D view, metres per "
            "newton (0.01: 20 N is 20 cm)"
        ),
    ] = 0.01,
    require_stable: Annotated[
        bool,
        typer.Option(
            help="exit 3 when the run completes but its metrics say stable = false (for CI)"
        ),
    ] = False,
    port: Annotated[
        int, typer.Option(help="with --view: web viewer port (the data port is the next one)")
    ] = 9090,
    checkpoint_s: Annotated[
        float,
        typer.Option(
            help="the longest checkpoint chunk (seconds of simulated time): a run longer than "
            "1 s writes its columns (and recording) to OUT.checkpoint/ as it goes, in chunks "
            "from 1 s up to the lesser of this and a tenth of the run, so a killed run loses "
            "at most one chunk (ddarm recover); 0: no checkpoints"
        ),
    ] = 10.0,
    force: ForceOption = False,
) -> None:
    """Run a scenario; write run.npz, summary.json and plots/ into the output folder (and a
    rerun recording with --rrd or --view)."""
    from ddarm.run import loop
    from ddarm.scenario import load_scenario, scenario_kind

    try:
        if view and not 1 <= port <= 65534:
            raise InputError(
                f"--port {port}: must be in [1, 65534] (the data port is the next one)"
            )
        if not (math.isfinite(checkpoint_s) and checkpoint_s >= 0):
            raise InputError(
                f"--checkpoint-s must be a finite number of seconds >= 0, got {checkpoint_s}"
            )
        if not (math.isfinite(force_arrow) and force_arrow > 0):
            raise InputError(f"--force-arrow must be a positive, finite length per newton "
                             f"(m/N), got {force_arrow}")  # fmt: skip
        if scenario_kind(scenario) == "planar":
            if controller:
                raise InputError(
                    f"--controller {controller}: {scenario} is a planar-arm scenario "
                    "(chapter 7), whose potentials are its controller; it takes no law"
                )
            return _run_planar(scenario, set_ or [], out, json_, plots, force)
        sets = [*(controller_override(controller) if controller else []), *(set_ or [])]
        with _ddarm_warnings():
            resolved = load_scenario(scenario, sets)
        sim = loop.Simulation(resolved)
    except DdarmError as exc:
        raise _fail(exc) from None
    out_dir = out or Path("out") / resolved.scenario.name
    if rrd is None and view:
        rrd = out_dir / "recording.rrd"
    inv = checkpoint.Invocation(
        scenario, tuple(sets), os.getcwd(), str(out_dir), None if rrd is None else str(rrd),
        force_arrow, plots,
    )  # fmt: skip
    ends = checkpoint.schedule(sim.n_ticks, resolved.scenario.loop.rate_hz, checkpoint_s)
    cp = None
    try:  # where the outputs go must be writable, and ddarm's, before anything runs
        if rrd is not None and rrd.is_dir():
            raise InputError(f"--rrd {rrd}: is a folder (a recording file goes there)")
        checkpoint.refuse_stale(out_dir)  # a killed run's chunks are never overwritten
        outside = checkpointing.outside_recording(inv, out_dir)
        if outside is not None:
            outputs.claim_file(outside, "--rrd")
        inside = [] if rrd is None or outside is not None else [rrd.name]
        staged = outputs.stage(out_dir, force, [*outputs.RUN_FILES, *inside])
        if ends:
            cp = checkpointing.Checkpointer(checkpoint.folder_for(out_dir), sim, ends, inv)
            try:
                cp.start()
            except InputError:
                outputs.discard(staged)
                raise
    except InputError as exc:
        raise _fail(exc) from None
    on_chunk = cp.chunk if cp is not None else None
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
            log = _run_keeping_ticks(
                sim, lambda k, n: bar.update(task, completed=k), on_chunk, ends
            )
    else:
        log = _run_keeping_ticks(sim, None, on_chunk, ends)
    final = out_dir
    try:  # a failed run never replaces a complete result: it goes beside it
        if log.error is not None and outputs.holds_complete_result(out_dir):
            final = outputs.failed_folder(out_dir, force)
            if rrd is not None and outside is None:  # its recording goes with it
                rrd = final / rrd.name
                inv = checkpoint.Invocation(**{**inv.__dict__, "rrd": str(rrd)})
    except InputError as exc:
        outputs.discard(staged)
        raise _fail(exc) from None
    status = err.status("writing the outputs …") if rrd is not None else contextlib.nullcontext()
    try:  # everything into the staging folder, then in place at once (ddarm.results.outputs)
        with outputs.filling(staged, final, force), status:
            checkpointing.write_outputs(log, sim, staged, final, inv)
            if outside is not None:
                from ddarm.viz.recording import write_recording

                outputs.replace_file(
                    outside, lambda tmp: write_recording(log, sim, tmp, force_arrow), "--rrd"
                )
    except DdarmError as exc:
        raise _fail(exc) from None
    except KeyboardInterrupt:  # Ctrl-C while the outputs were written: none is put in place
        kept = f"; {final}/ is as it was" if final.exists() else ""
        if cp is not None and log.error is None:
            cp.close()  # it holds every tick: a recovery is the whole run
            folder = checkpoint.folder_for(out_dir)
            _say(f"interrupted while writing the outputs{kept}. The run itself completed, and "
                 f"its checkpoint holds every tick: ddarm recover {folder}")  # fmt: skip
        else:
            _say(f"interrupted while writing the outputs{kept}; run it again")
        raise typer.Exit(130) from None
    if cp is not None:
        cp.discard()
    if rrd is not None:
        err.print(f"recording: {rrd}  (open it with: ddarm view {rrd})", markup=False)
    summary = log.summary()
    if json_:
        sys.stdout.write(dumps(summary) + "\n")
    else:
        _print_summary(summary, final)
    if final != out_dir:
        _say(f"the run did not complete, so its outputs went to {final}/; the complete result "
             f"in {out_dir}/ is kept")  # fmt: skip
    for said in log.tool_messages:  # MuJoCo's warnings, one line (ddarm.core.toollogs)
        err.print(said, markup=False, highlight=False, soft_wrap=True)
    if view and rrd is not None:
        try:
            _open_viewer(rrd, web=not _has_display(), port=port)
        except InputError as exc:
            raise _fail(exc) from None
    if log.error is not None:
        raise _fail(log.error)
    if require_stable and not log.metrics.get("stable", False):
        raise _unstable(summary["scenario"], log.metrics)


#: The exit code of a run that completed but is not stable, under --require-stable.
EXIT_UNSTABLE = 3


def _why_unstable(m: dict[str, Any]) -> str:
    """The metrics that made `stable` false (docs/guide/outputs.md: the three conditions)."""
    from ddarm.results.metrics import MAX_CONTACT_LOSSES

    why = []
    if m.get("contact_losses", 0) > MAX_CONTACT_LOSSES:
        why.append(f"{m['contact_losses']} contact losses (at most {MAX_CONTACT_LOSSES})")
    held = [s for s in m.get("segments", []) if s.get("decays") is False]
    if held:
        at = ", ".join(f"{s['start_s']:g} s" for s in held)
        why.append(f"the force oscillation does not decay in the hold from {at}")
    return "; ".join(why) or "the run did not complete"


def _unstable(name: str, m: dict[str, Any]) -> typer.Exit:
    err.print(
        f"[bold red]unstable:[/] {name} completed but is not stable: {_why_unstable(m)} "
        f"(exit {EXIT_UNSTABLE}, --require-stable)",
        highlight=False,
        markup=True,
        soft_wrap=True,
    )
    return typer.Exit(EXIT_UNSTABLE)


def _run_keeping_ticks(
    sim: Simulation,
    progress: Callable[[int, int], None] | None,
    on_chunk: Callable[[int, int], None] | None = None,
    chunk_ticks: int | list[int] = 0,
) -> RunLog:
    """`sim.run(progress, …)`; on Ctrl-C the log of the ticks done (its error says where)."""
    try:
        return sim.run(progress, on_chunk, chunk_ticks)
    except KeyboardInterrupt:
        return sim.log()


def _has_display() -> bool:
    import os

    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _rerun_binary() -> str | None:
    """rerun-sdk's viewer binary itself: its `rerun` script is a Python wrapper that
    starts it as a child and does not pass SIGTERM on."""
    try:
        import rerun_cli
    except ImportError:
        return None
    exe = Path(rerun_cli.__file__).parent / "rerun"
    return str(exe) if exe.is_file() else None


#: How long the viewer is given to fail at start (a port taken meanwhile) before its address
#: is printed [s].
VIEWER_START_S = 1.0


def _recordings(path: Path) -> list[Path]:
    """The recording files `path` stands for: itself, or a checkpoint folder's chunks (the
    viewer merges them: they share the run's recording id)."""
    if path.is_dir() and (path / "meta.json").is_file():
        files = checkpoint.recordings_of([path])
        if not files:
            raise InputError(f"{path}: this checkpoint holds no recording chunk (run with --rrd)")
        return files
    if not path.is_file():
        raise InputError(f"{path}: no such recording")
    return [path]


def _check_recordings(path: Path) -> None:
    """Read each recording `path` stands for through (:func:`ddarm.viz.rrdfile.
    check_recordings`): refuse, as bad input, one that is not a recording (empty, another
    file's bytes, overwritten); warn of one cut short (a killed run's), which the viewer
    shows up to its last whole message."""
    from rich.markup import escape

    from ddarm.viz.rrdfile import check_recordings

    for check in check_recordings(list(_recordings(path))):
        said = check.warning()
        if said:
            err.print(f"[bold yellow]warning:[/] {escape(said)}", highlight=False, soft_wrap=True)


def _check_viewer(path: Path, web: bool, port: int, bind: str) -> None:
    """Refuse, as bad input, what would make the viewer fail or serve something else: a file
    that is not a rerun recording (or a damaged one), a bind address that is not an IP
    address, a web port whose data port (the next one) is out of range, or either port
    already taken there."""
    import ipaddress
    import socket

    _check_recordings(path)
    if not web:
        return
    try:
        family = socket.AF_INET6 if ipaddress.ip_address(bind).version == 6 else socket.AF_INET
    except ValueError:
        raise InputError(f"--bind {bind}: not an IP address (127.0.0.1, ::1, 0.0.0.0, …)") from None
    if not 1 <= port <= 65534:
        raise InputError(f"--port {port}: must be in [1, 65534] (the data port is the next one)")
    for p in (port, port + 1):
        with socket.socket(family, socket.SOCK_STREAM) as sock:
            try:
                sock.bind((bind, p))
            except OSError as exc:
                raise InputError(
                    f"port {p} on {bind} is taken ({exc.strerror}): choose another with --port"
                ) from None


def _open_viewer(path: Path, web: bool, port: int, bind: str = "127.0.0.1") -> None:
    """The bundled rerun viewer on `path`: native, or a web viewer served on `bind` (its
    address printed) until interrupted."""
    import shutil
    import signal
    import subprocess
    import time

    _check_viewer(path, web, port, bind)
    exe = _rerun_binary() or shutil.which("rerun") or str(Path(sys.executable).parent / "rerun")
    files = [str(f) for f in _recordings(path)]
    from ddarm.core.toollogs import ToolLog

    if not web:
        native = subprocess.Popen([exe, *files], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        said = ToolLog("rerun", native.stdout, echo=sys.stderr)  # type: ignore[arg-type]
        try:
            native.wait()
        except KeyboardInterrupt:  # the window goes with ddarm
            native.terminate()
            native.wait(timeout=10)
            raise
        finally:
            said.join()
            if said.summary():  # its log counted, not streamed (errors passed on as they came)
                err.print(said.summary(), markup=False, highlight=False, soft_wrap=True)
        return
    grpc = port + 1
    host = bind if bind not in ("0.0.0.0", "::") else "localhost"
    host = f"[{host}]" if ":" in host else host
    url = f"http://{host}:{port}/?url=rerun%2Bhttp://{host}:{grpc}/proxy"
    cmd = [exe, *files, "--serve-web", "--web-viewer-port", str(port), "--port", str(grpc)]
    proc = subprocess.Popen(
        [*cmd, "--bind", bind], stdout=subprocess.PIPE, stderr=subprocess.STDOUT
    )
    said = ToolLog("rerun", proc.stdout, echo=sys.stderr)  # type: ignore[arg-type]
    t0 = time.monotonic()
    while time.monotonic() - t0 < VIEWER_START_S and proc.poll() is None:
        time.sleep(0.05)
    if proc.poll() is not None:
        said.join()
        last = f": {said.lines[-1]}" if said.lines else ""
        raise InputError(
            f"the web viewer did not start on {bind}:{port} (exit {proc.returncode}){last}"
        )

    def stop(signum: int, _frame: object) -> None:  # the viewer goes when ddarm is stopped
        proc.terminate()
        raise SystemExit(128 + signum)

    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, stop)
    err.print(f"web viewer: {url}  (Ctrl-C to stop)", markup=False)
    sys.stderr.flush()
    try:
        proc.wait()
    except KeyboardInterrupt:
        pass
    finally:
        if proc.poll() is None:
            proc.terminate()
            proc.wait(timeout=10)
        said.join()
        summary = said.summary()
        if summary:  # its INFO lines, counted, not streamed (errors were passed on as they came)
            err.print(summary, markup=False, highlight=False, soft_wrap=True)


@app.command()
def view(
    recording: Annotated[
        Path,
        typer.Argument(help="a .rrd recording (ddarm run --rrd), or a killed run's OUT.checkpoint"),
    ],
    web: Annotated[
        bool, typer.Option(help="serve the web viewer on localhost instead of a native window")
    ] = False,
    port: Annotated[
        int, typer.Option(help="web viewer port (the data port is the next one)")
    ] = 9090,
    bind: Annotated[
        str,
        typer.Option(help="address the web viewer listens on (0.0.0.0: every interface)"),
    ] = "127.0.0.1",
    check: Annotated[
        bool,
        typer.Option(
            "--check", help="read the recording through and say what it holds; open no viewer"
        ),
    ] = False,
) -> None:
    """Open a recording in the rerun viewer; without a display, or with --web, serve the web
    viewer on this machine only (127.0.0.1, unless --bind says otherwise) and print its
    address. A recording cut short (a killed run's) is shown up to its last whole message,
    with a warning; a file that is not a recording is refused (exit 2)."""
    try:
        if check:
            _check_recordings(recording)
            err.print(f"{recording}: a readable rerun recording", highlight=False)
            return
        _open_viewer(recording, web=web or not _has_display(), port=port, bind=bind)
    except InputError as exc:
        raise _fail(exc) from None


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
        with _ddarm_warnings():
            r = checkpointing.recover(folder, out, rrd, clean, force)
    except OSError as exc:
        raise _fail(outputs.OutputError(out or folder, exc)) from None
    except DdarmError as exc:
        raise _fail(exc) from None
    summary = r.log.summary()
    if json_:
        sys.stdout.write(dumps(summary) + "\n")
    else:
        _print_summary(summary, r.out_dir)
    cp = r.checkpoint
    for i, why in cp.damaged:
        _say(f"chunk {i} of {folder} was not used: {why}")
    if r.log.error is not None:
        _say(f"recovered: {r.log.error}")
    else:
        _say(f"recovered whole: all {cp.ticks} ticks (status {summary['status']})")
    if r.beside:
        _say(f"written beside the complete result it would have replaced: {r.out_dir}/")
    if r.rrd is not None:
        _say(f"recording: {r.rrd}")
    if r.cleaned:
        _say(f"removed the checkpoint {folder}")
    else:
        _say(f"the checkpoint is kept; remove it with: ddarm recover {folder} --clean")


def _run_planar(
    scenario: str, sets: list[str], out: Path | None, json_: bool, plots: bool, force: bool
) -> None:
    """A chapter-7 planar-arm scenario: run.npz (t_s, q_rad, joints_xy), summary.json and
    plots/path.png."""
    from ddarm import planar
    from ddarm.planar import load_planar_scenario

    sc = load_planar_scenario(scenario, sets)
    out_dir = out or Path("out") / sc.name
    outputs.claim(out_dir, force, outputs.RUN_FILES)  # before the run
    with err.status(f"{sc.name} …"):
        run = planar.run_scenario(sc)
    with outputs.output_folder(out_dir, force, names=outputs.RUN_FILES) as staged:
        planar.write_into(sc, run, staged)
        if plots:
            from ddarm.viz.planar_plots import write_planar_plots

            write_planar_plots(sc, run, staged / "plots")
    summary = planar.summary(sc, run)
    if json_:
        sys.stdout.write(dumps(summary) + "\n")
        return
    _print_table(f"{sc.name} (planar)", [], summary)
    err.print(_written(out_dir), markup=False)


def _written(out_dir: Path) -> str:
    """What a run's output folder holds, for the closing line."""
    names = ["run.npz", "summary.json"]
    if (out_dir / "plots").is_dir():
        names.append("plots/")
    names += sorted(p.name for p in out_dir.glob("*.rrd"))
    return f"outputs in {out_dir}/ ({', '.join(names)})"


def _print_summary(summary: dict, out_dir: Path) -> None:
    rtf = summary["real_time_factor"]
    head = [
        ("simulated", f"{summary['sim_time_s']:.3f} s"),
        ("wall time", f"{summary['wall_time_s']:.2f} s"),
        ("real-time factor", f"{rtf:.1f}" if rtf else "–"),
    ]
    _print_table(f"{summary['scenario']} ({summary['status']})", head, summary["metrics"])
    err.print(_written(out_dir), markup=False)


def _print_table(title: str, head: list[tuple[str, str]], values: dict) -> None:
    """A summary as a two-column table (numbers to 4 significant figures with their units, no
    Python reprs), and each list of records in it (a run's segments) as a table of its own."""
    from rich.markup import escape

    from ddarm.cli.tables import is_records, records, text

    t = Table(title=escape(title), show_header=False)
    for k, v in head:
        t.add_row(k, v)
    nested = []
    for k, v in values.items():
        if is_records(v):
            nested.append((k, v))
            t.add_row(k, f"{len(v)}, below")
        else:
            t.add_row(escape(k), escape(text(k, v)))
    err.print(t)
    for k, v in nested:
        err.print(records(k, v))


@contextmanager
def _counting(label: str, total: int) -> Iterator[Callable[[int, int], None]]:
    """A bar counting points done of `total` with an ETA, on a terminal's stderr (sweep,
    map, robustness); yields the `progress(done, n)` callback their runners take."""
    with Progress(
        TextColumn(f"[bold]{label}"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total}"),
        TimeRemainingColumn(),
        console=err,
        transient=True,
        disable=not err.is_terminal,
    ) as bar:
        task = bar.add_task(label, total=total)
        yield lambda k, _n: bar.update(task, completed=k)


#: How many points of a sweep, map or robustness suite run at once.
WorkersOption = Annotated[
    int | None,
    typer.Option(
        help="worker processes (default: all cores); with --backend ray, the tasks in "
        "flight (default: twice the cluster's CPUs)"
    ),
]
#: Where a sweep, map or robustness suite runs (see ddarm.batch.cluster).
BackendOption = Annotated[
    str,
    typer.Option(
        help="local (worker processes, the default) or ray (tasks on a Ray cluster: "
        "pip install 'ddarm[cluster]')"
    ),
]
AddressOption = Annotated[
    str | None,
    typer.Option(
        help="the Ray cluster's HOST:PORT (default: RAY_ADDRESS, else a local Ray instance)"
    ),
]


def _backend(kind: str, address: str | None) -> Backend:
    from ddarm.batch.jobs import Backend

    return Backend(kind, address)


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
    from ddarm.batch import robustness as rb
    from ddarm.batch.jobs import check_workers

    try:
        check_workers(workers)
        on = _backend(backend, address)
    except InputError as exc:
        raise _fail(exc) from None
    faulted = [x for x in set_ or [] if x.strip().startswith("faults")]
    if faulted:
        raise _fail(
            InputError(
                f"--set {faulted[0]}: robustness sets the faults itself (one at a time, against "
                "a baseline without any); vary a fault with ddarm sweep --grid faults.KEY=…"
            )
        )
    out_dir = out or Path("out") / "robustness"
    try:
        staged = outputs.stage(out_dir, force, ["robustness.json", "robustness.png"])
    except InputError as exc:
        raise _fail(exc) from None
    try:
        with outputs.filling(staged, out_dir, force):
            total = len(scenarios) * (1 + 2 * len(rb.SUITE))
            with _counting("robustness", total) as progress, _ddarm_warnings():
                rows = rb.run(scenarios, set_ or [], workers, progress, on)
            (staged / "robustness.json").write_text(dumps(rows, indent=2) + "\n")
            rb.plot(rows, staged / "robustness.png")
    except DdarmError as exc:
        raise _fail(exc) from None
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
        str, typer.Option(help="what the map shows: stable, growth_rate or rms_error")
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
    from ddarm.batch import stability_map as sm
    from ddarm.batch.jobs import check_workers
    from ddarm.batch.rows import results_name
    from ddarm.batch.sweep import parse_grid

    name = Path(scenario).stem
    out_dir = out or Path("out") / f"map_{name}"
    try:
        if metric not in sm.METRICS:
            raise InputError(f"--metric {metric}: expected one of {', '.join(sm.METRICS)}")
        if resume and fresh:
            raise InputError("--resume and --fresh: choose one")
        check_workers(workers)
        on = _backend(backend, address)
        gx, gy = parse_grid(x, "--x"), parse_grid(y, "--y")
        sets = list(set_ or [])
        with _ddarm_warnings():
            from ddarm.scenario import load_scenario

            load_scenario(scenario, sets)
        outputs.claim(out_dir, force)
        out_dir.mkdir(parents=True, exist_ok=True)
        store = out_dir / results_name("map", scenario, [gy, gx], sets)
        if not resume:  # --resume appends to its rows; otherwise the file is started anew
            outputs.claim_file(store, "--out")
        with _counting("map", len(gx[1]) * len(gy[1])) as progress, _ddarm_warnings():
            m = sm.run_map(scenario, gx, gy, sets, workers, store, resume, fresh, progress, on)
        boundary = sm.continuous_boundary(scenario, gx[0], gy[0], gy[1], sets)
        sampled = sm.sampled_boundary(scenario, gx[0], gy[0], gy[1], sets)
        for r in m.rows:
            r.pop("_trace", None)
        outputs.replace_file(out_dir / "map.csv", lambda p: sm.write_table(m, p), "--out")
        outputs.replace_file(
            out_dir / "map.png", lambda p: sm.plot(m, metric, p, boundary, sampled), "--out"
        )
    except OSError as exc:
        raise _fail(outputs.OutputError(out_dir, exc)) from None
    except DdarmError as exc:
        raise _fail(exc) from None
    if json_:
        sys.stdout.write(dumps(m.rows) + "\n")
        return
    unstable = sum(not r.get("stable") for r in m.rows)
    err.print(f"{unstable} of {len(m.rows)} points unstable", highlight=False, markup=False)
    if boundary is None:
        err.print("no continuous boundary: x is not the law's gain or y not a plant parameter")
    err.print(f"outputs in {out_dir}/ (map.png, map.csv, {store.name})", highlight=False,
              markup=False)  # fmt: skip
    _exit_on_failures(m.rows, [gx[0], gy[0]], False)


def _exit_on_failures(rows: list[dict[str, Any]], keys: list[str], require_stable: bool) -> None:
    """Exit 1 where points failed other than by going unstable (a law that raised, a worker
    that died), saying how many; else 3 where, under --require-stable, points are unstable."""
    from ddarm.batch.rows import failures

    _, failed = failures(rows)
    if failed:
        where = "; ".join(
            ", ".join(f"{k.rsplit('.', 1)[-1]} = {r.get(k)}" for k in keys)
            + (f" ({r['error']})" if r.get("error") else "")
            for r in failed[:20]
        )
        more = f"; and {len(failed) - 20} more" if len(failed) > 20 else ""
        err.print(f"error: {len(failed)} of {len(rows)} points failed: {where}{more}",
                  highlight=False, markup=False, emoji=False, soft_wrap=True)  # fmt: skip
        raise typer.Exit(1)
    if require_stable and any(not r.get("stable", False) for r in rows):
        raise typer.Exit(EXIT_UNSTABLE)


@app.command()
def sweep(
    scenario: Annotated[str, typer.Argument(help="scenario file or name")],
    grid: Annotated[
        list[str], typer.Option(help="KEY=START:STOP:COUNT or KEY=V1,V2,... (repeatable)")
    ],
    set_: Annotated[list[str] | None, typer.Option("--set", help="override KEY=VALUE")] = None,
    controller: Annotated[
        str | None,
        typer.Option(help="run this controller instead of the scenario's (as `ddarm run`)"),
    ] = None,
    workers: WorkersOption = None,
    json_: Annotated[bool, typer.Option("--json", help="print the rows as a JSON list")] = False,
    figure: Annotated[
        Path | None,
        typer.Option(help="panel figure, one panel per grid point (default out/sweep_NAME.png)"),
    ] = None,
    figures: Annotated[bool, typer.Option(help="write the panel figure")] = True,
    require_stable: Annotated[
        bool, typer.Option(help="exit 3 when any point completes with stable = false")
    ] = False,
    results: Annotated[
        Path | None,
        typer.Option(
            help="JSON Lines file each finished point's row is appended to at once "
            "(default out/sweep_NAME-DIGEST.jsonl: the digest of the scenario, its overrides and "
            "the grid)"
        ),
    ] = None,
    resume: Annotated[
        bool,
        typer.Option(help="take the rows already in the results file; run only the rest"),
    ] = False,
    fresh: Annotated[
        bool,
        typer.Option(help="start the results file again, even if it holds an unfinished sweep"),
    ] = False,
    backend: BackendOption = "local",
    address: AddressOption = None,
    force: ForceOption = False,
) -> None:
    """Run a scenario over a grid of overrides in parallel; one row of metrics per point,
    appended to the results file as each finishes (a killed sweep keeps them: --resume), and
    a figure with one panel per point (measured against reference force, as Fig. 6.1)."""
    from ddarm.batch.jobs import check_workers
    from ddarm.batch.rows import results_name
    from ddarm.batch.sweep import parse_grid
    from ddarm.batch.sweep import sweep as run_sweep

    name = Path(scenario).stem
    try:
        if resume and fresh:
            raise InputError("--resume and --fresh: choose one")
        check_workers(workers)
        on = _backend(backend, address)
        grids = [parse_grid(g) for g in grid]
        sets = [*(controller_override(controller) if controller else []), *(set_ or [])]
        results = results or Path("out") / results_name(f"sweep_{name}", scenario, grids, sets)
        if not resume:  # --resume appends to its rows; otherwise the file is started anew
            outputs.claim_file(results, "--results")
        if figures:
            outputs.claim_file(figure or Path("out") / f"sweep_{name}.png", "--figure")
        n = 1
        for _, values in grids:
            n *= len(values)
        with _counting("sweep", n) as progress:
            with _ddarm_warnings():
                from ddarm.scenario import load_scenario

                load_scenario(scenario, sets)  # its warnings once, before the points run
            with _ddarm_warnings():  # and the sweep's own (the rows --resume dropped)
                rows = run_sweep(
                    scenario,
                    grids,
                    sets,
                    workers,
                    progress,
                    traces=figures,
                    results=results,
                    resume=resume,
                    fresh=fresh,
                    backend=on,
                )
    except DdarmError as exc:
        raise _fail(exc) from None
    except KeyboardInterrupt:
        err.print(f"interrupted: the rows finished are in {results}; continue with --resume",
                  highlight=False, markup=False)  # fmt: skip
        raise typer.Exit(130) from None
    resumed = sum(bool(r.get("resumed")) for r in rows)
    err.print(
        f"results: {results}" + (f" ({resumed} of {len(rows)} points resumed)" if resume else ""),
        highlight=False,
    )
    traces = [r.pop("_trace", None) for r in rows]
    if figures and any(tr is not None for tr in traces):
        from types import SimpleNamespace

        from ddarm.viz.figures import panel_figure

        path = figure or Path("out") / f"sweep_{name}.png"
        keys = [k for k, _ in grids]
        panels = [
            (
                ", ".join(f"{k.rsplit('.', 1)[-1]} = {r[k]}" for k in keys),
                SimpleNamespace(arrays=tr),
            )
            for r, tr in zip(rows, traces, strict=True)
            if tr is not None  # a resumed or failed point has no traces here
        ]
        title = f"sweep of {name}" + (f" under {controller}" if controller else "")
        try:
            outputs.replace_file(path, lambda p: panel_figure(panels, title, p), "--figure")
        except DdarmError as exc:
            raise _fail(exc) from None
        err.print(f"figure: {path}", markup=False)
    unstable = [r for r in rows if not r.get("stable", False)]
    if json_:
        sys.stdout.write(dumps(rows) + "\n")
    else:
        _sweep_table(scenario, [k for k, _ in grids], rows)
    keys = [k for k, _ in grids]
    where = "; ".join(", ".join(f"{k.rsplit('.', 1)[-1]} = {r[k]}" for k in keys) for r in unstable)
    err.print(
        f"{len(unstable)} of {len(rows)} points unstable (stable = false)"
        + (f": {where}" if unstable else ""),
        highlight=False,
        markup=False,
        soft_wrap=True,
    )
    _exit_on_failures(rows, keys, require_stable)


def _sweep_table(scenario: str, keys: list[str], rows: list[dict[str, Any]]) -> None:
    from rich.markup import escape

    from ddarm.cli.tables import text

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


@app.command()
def reproduce(
    target: Annotated[
        str,
        typer.Argument(help="all, ch2, ch3, ch4, ch5, ch6, ch7, ch8, or a figure such as fig6.13"),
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
    from dataclasses import asdict

    from rich.markup import escape

    from ddarm.reproduce import count_claims, run_claims
    from ddarm.reproduce.claims import overlay
    from ddarm.reproduce.figures import analysis_figures, figure_scenarios, write_figure

    if set_:
        from ddarm.scenario import load_scenario

        try:
            load_scenario("press_soft", list(set_))  # a bad value: exit 2 before any claim
        except DdarmError as exc:
            raise _fail(exc) from None
    staged = None
    if figures:  # the folder must be ddarm's before the claims run; its files join it at the end
        try:
            staged = outputs.stage(out, force)
        except InputError as exc:
            raise _fail(exc) from None
    drawn = figure_scenarios(target) if figures else []
    total = count_claims(target) + len(drawn) + (1 if figures else 0)
    with _counting(f"reproduce {target}", total) as progress, overlay(*(set_ or [])):
        done = 0

        def step(_: object = None) -> None:
            nonlocal done
            done += 1
            progress(done, total)

        claims = run_claims(target, step)
        written = []
        try:
            for n in drawn:
                written.append(write_figure(n, staged))  # type: ignore[arg-type]
                step()
            if staged is not None:
                written += analysis_figures(target, staged)
                step()
        except BaseException:
            if staged is not None:
                outputs.discard(staged)
            raise
    if not claims:
        if staged is not None:
            outputs.discard(staged)
        raise _fail(
            InputError(
                f"no claims for {target!r}; expected all, ch2, ch3, ch4, ch5, ch6, ch7, ch8 or "
                "e.g. fig6.13"
            )
        )
    if json_:
        sys.stdout.write(dumps([asdict(c) for c in claims]) + "\n")
    else:
        table = Table(title=escape(f"reproduce {target}"))
        for col in ("fig.", "claim", "thesis", "simulated", ""):
            table.add_column(col)
        for c in claims:
            mark = "[green]pass" if c.passed else "[red]FAIL"
            table.add_row(*(escape(x) for x in (c.figure, c.claim, c.thesis, c.simulated)), mark)
        err.print(table)
        if written:
            err.print(f"figures in {out}/ ({len(written)} files)", markup=False)
    if staged is not None:
        from ddarm.reproduce.gallery import write_gallery

        try:
            with outputs.filling(staged, out, force, merge=True):
                md, page = write_gallery(claims, written, staged)
        except DdarmError as exc:
            raise _fail(exc) from None
        err.print(f"gallery: {out / page.name} (and {md.name})", markup=False)
    if not all(c.passed for c in claims):
        raise typer.Exit(1)


@app.command()
def analyze(
    law: Annotated[
        str,
        typer.Option(
            help="proportional, integral, proportional_integral, pd, pd_filtered or low_pass"
        ),
    ],
    plant: Annotated[
        str, typer.Option(help="thesis4, thesis4_first, thesis2 or a scenario")
    ] = "thesis4",
    gain: Annotated[float | None, typer.Option(help="the law's gain for the margins")] = None,
    gains: Annotated[str | None, typer.Option(help="START:STOP:COUNT for the root locus")] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option(
            "--set", help="plant (mA, k3, …), law (k_fi, k_fd, filter_a_rad_s) or scenario keys"
        ),
    ] = None,
    linearize: Annotated[
        bool, typer.Option(help="also linearize the MuJoCo plant (scenario)")
    ] = False,
    simulate: Annotated[bool, typer.Option(help="also sweep the scenario over --gains")] = False,
    discrete: Annotated[
        bool,
        typer.Option(
            help="also the sampled-data loop model of the scenario (P, I): its stability limit "
            "and poles in z and s"
        ),
    ] = False,
    out: Annotated[Path | None, typer.Option(help="write root locus and Bode figures here")] = None,
    json_: Annotated[bool, typer.Option("--json", help="print the result as JSON")] = False,
    force: ForceOption = False,
) -> None:
    """Margins, crossover frequencies, stability-limit gain and poles of a chapter-3 law."""
    import numpy as np

    from ddarm.batch.sweep import parse_grid
    from ddarm.studies.analyze import analyze as run_analysis

    try:
        grid = np.array(parse_grid(f"gain={gains}", "--gains")[1], dtype=float) if gains else None
        result = run_analysis(
            plant, law, gain, grid, set_ or [], linearize, simulate, out, discrete, force
        )
    except DdarmError as exc:
        raise _fail(exc) from None
    if json_:
        sys.stdout.write(dumps(result) + "\n")
        return
    t = Table(title=escape(f"{law} on {plant} ({result['model']}-order model)"), show_header=False)
    for k in (
        "gain",
        "gain_margin",
        "gain_margin_freq_rad_s",
        "phase_margin_deg",
        "phase_margin_freq_rad_s",
        "stability_limit_gain",
    ):
        v = result[k]
        t.add_row(k, f"{v:.5g}" if isinstance(v, float) else str(v))
    for row in result["poles"]:
        poles = ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in row["poles"])
        t.add_row(f"poles at {row['gain']:g}", poles)
    if "discrete" in result:
        d = result["discrete"]
        lim = d["stability_limit_gain"]
        t.add_row("sampled-data limit", "none" if lim is None else f"{lim:.5g}")
        for row in d["poles"]:
            slow = sorted(row["s"], key=lambda p: -p[0])[:4]
            shown = ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in slow)
            t.add_row(f"sampled-data s at {row['gain']:g}", shown)
    if "linearization" in result:
        lin = result["linearization"]
        t.add_row(
            "MuJoCo force-axis poles",
            ", ".join(f"{a:.4g}{b:+.4g}j" for a, b in lin["mujoco_axis_poles"]),
        )
        t.add_row("eq. 2.32 poles", ", ".join(f"{a:.4g}{b:+.4g}j" for a, b in lin["model_poles"]))
    if "simulated" in result:
        t.add_row("simulated first unstable gain", str(result["simulated"]["first_unstable_gain"]))
    err.print(t)
    if "caveat" in result:
        err.print(f"[yellow]note:[/yellow] {escape(result['caveat'])}")
    if out is not None:
        err.print(f"figures in {out}/", markup=False)


@app.command()
def identify(
    run: Annotated[
        str, typer.Argument(help="a run folder or run.npz with its summary.json, or a scenario")
    ],
    out: Annotated[Path | None, typer.Option(help="write the hysteresis figures here")] = None,
    json_: Annotated[bool, typer.Option("--json", help="print the result as JSON")] = False,
    force: ForceOption = False,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="override KEY=VALUE of a scenario (not of a saved run)"),
    ] = None,
) -> None:
    """Identify a tap test (§2.7.4): ω, σ, K', C', m_A + m_B and c3 beside the thesis'. ω and
    σ come from a damped sinusoid fitted to the ring after the tap; c1 is the law's K_v. No
    ring to stand by exits 1 with the reason."""
    from ddarm.studies.identify import IDENTIFY_NOTES, THESIS_TAP, identify_tap
    from ddarm.viz.analysis_plots import hysteresis_figures

    try:
        if out is not None:
            outputs.claim(out, force)  # before any work
        with _ddarm_warnings():
            log = _load_run_or_scenario(run, set_)
        model = None
        if not _is_saved_run(run):  # a scenario: its sampled-data loop corrects the mass
            from ddarm.run.models import sampled_loop

            try:
                with _ddarm_warnings():
                    model = sampled_loop(run, set_ or [])
            except (DdarmError, KeyError, ValueError):  # no model of it: no correction
                model = None
        ident = identify_tap(log, loop_model=model)
    except DdarmError as exc:
        raise _fail(exc) from None
    if out is not None:
        dx, dxd, df = ident.window
        K, C = ident.K_prime_N_per_m, ident.C_prime_Ns_per_m
        try:
            with outputs.output_folder(out, force, merge=True) as staged:
                hysteresis_figures(dx, dxd, df, K, C, staged)
        except DdarmError as exc:
            raise _fail(exc) from None
        _say(f"figures in {out}/ (hysteresis_position.png, hysteresis_velocity.png)")
    d = ident.as_dict()
    if json_:
        sys.stdout.write(dumps(d) + "\n")
        return
    t = Table(title=escape(f"tap-test identification of {log.scenario_name}"))
    for col in ("quantity", "ddarm", "thesis", "note"):
        t.add_column(col)
    for k, v in THESIS_TAP.items():
        t.add_row(k, f"{d[k]:.4g}", f"{v:.4g}", IDENTIFY_NOTES.get(k, ""))
    if d["mass_total_corrected_kg"] is not None:
        t.add_row(
            "mass_total_corrected_kg",
            f"{d['mass_total_corrected_kg']:.4g} (×{d['mass_correction']:.4g})",
            "",
        )
    err.print(t)


def _is_saved_run(run: str) -> bool:
    p = Path(run)
    folder = p if p.is_dir() else p.parent
    return (folder / "run.npz").is_file() and (folder / "summary.json").is_file()


def _load_run_or_scenario(run: str, sets: list[str] | None = None) -> RunLog:
    """A RunLog from a saved run (its folder, or run.npz beside summary.json), or by running
    a scenario (with `sets`, its overrides)."""
    from ddarm.run import loop
    from ddarm.scenario import load_scenario

    p = Path(run)
    folder = p if p.is_dir() else p.parent
    if _is_saved_run(run):
        if sets:
            raise InputError(f"--set: {run} is a saved run; overrides apply to a scenario")
        return RunLog.load(folder)
    return loop.run(loop.build(load_scenario(run, sets or [])))


@app.command("list")
def list_(
    json_: Annotated[bool, typer.Option("--json", help="print as JSON on stdout")] = False,
    stale: Annotated[
        Path | None,
        typer.Option(
            help="instead: list what killed ddarm processes left under this folder (staging "
            "folders, temporary files, checkpoints of runs that did not finish), e.g. out"
        ),
    ] = None,
    clean: Annotated[
        bool, typer.Option(help="with --stale: remove the staging folders and temporary files")
    ] = False,
) -> None:
    """List scenarios, controller presets, laws, models and environments, with where each
    comes from (the current folder, DDARM_PATH, an installed package, or packaged with ddarm)."""
    import tomllib

    if stale is not None:
        return _list_stale(stale, clean, json_)
    if clean:
        raise _fail(InputError("--clean goes with --stale FOLDER"))

    from ddarm.control import available_laws, resolve_law
    from ddarm.core import paths
    from ddarm.plant import available_environments
    from ddarm.scenario import load_controller_preset

    Entry = dict[str, str | bool]
    items: dict[str, dict[str, Entry]] = {
        "scenarios": {},
        "controllers": {},
        "laws": {},
        "models": {},
        "environments": {},
    }

    def entry(description: str, origin: str, path: Path | None) -> Entry:
        valid = not description.startswith("(invalid")
        return {
            "description": description,
            "origin": origin,
            "path": str(path or ""),
            "valid": valid,
        }

    for name, hit in paths.available("scenario").items():
        try:
            with hit.path.open("rb") as fh:
                desc = str(tomllib.load(fh).get("description", ""))
        except (OSError, tomllib.TOMLDecodeError) as exc:
            desc = f"(invalid: {exc})"
        items["scenarios"][name] = entry(desc, hit.origin, hit.path)
    for name, hit in paths.available("controller").items():
        try:
            desc = load_controller_preset(hit.path).description
        except DdarmError as exc:
            desc = f"(invalid: {exc})"
        items["controllers"][name] = entry(desc, hit.origin, hit.path)
    for name, origin in available_laws().items():
        try:
            cls = resolve_law(name).cls
            items["laws"][name] = entry(cls.description, origin, None)
        except DdarmError as exc:
            items["laws"][name] = entry(f"(invalid: {exc})", origin, None)
    for name, hit in paths.available("model").items():
        items["models"][name] = entry(_model_description(hit.path), hit.origin, hit.path)
    for name, info in available_environments().items():
        if info is None:
            hit = paths.available("environment")[name]
            items["environments"][name] = entry(
                "(invalid: does not meet the environment contract)", hit.origin, hit.path
            )
        else:
            items["environments"][name] = entry(info.description, info.origin, info.path)
    for kind in items:  # natural order: fig6_2 before fig6_10
        items[kind] = dict(sorted(items[kind].items(), key=lambda kv: natural_key(kv[0])))
    if json_:
        sys.stdout.write(dumps(items) + "\n")
        return
    for kind, entries in items.items():
        table = Table(title=kind, show_header=False, title_justify="left")
        table.add_column(no_wrap=True)
        table.add_column(overflow="fold")  # wrapped whole, never cut
        table.add_column(no_wrap=True)
        for name, e in entries.items():
            origin = escape(str(e["origin"]))
            table.add_row(f"[bold]{escape(name)}", escape(str(e["description"])), f"[dim]{origin}")
        err.print(table)


def _list_stale(folder: Path, clean: bool, json_: bool) -> None:
    """`ddarm list --stale FOLDER`: the leftovers of killed processes under ``folder`` (three
    levels down), and checkpoints no live run holds (they are recovered, not removed, here)."""
    if not folder.is_dir():
        raise _fail(InputError(f"--stale {folder}: no such folder"))
    found: list[dict[str, Any]] = []
    folders = [folder, *(p for p in folder.glob("*/") if p.is_dir())]
    folders += [p for d in folders[1:] for p in d.glob("*/") if p.is_dir()]
    for d in folders:
        for x in outputs.stale(d):
            found.append({"kind": "staging", "path": str(x.path), "bytes": x.size_bytes,
                          "process": x.pid})  # fmt: skip
        left = d.name.endswith(checkpoint.SUFFIX) and (d / "meta.json").is_file()
        if left and not checkpoint.live(d):
            size = sum(f.stat().st_size for f in d.rglob("*") if f.is_file())
            try:
                checkpoint.read_meta(d)
                damaged = None
            except InputError as exc:
                damaged = str(exc)
            found.append({"kind": "checkpoint", "path": str(d), "bytes": size,
                          "damaged": damaged})  # fmt: skip
    if clean:
        for d in folders:
            outputs.sweep_stale(d)
    if json_:
        sys.stdout.write(dumps(found) + "\n")
        return
    for f in found:
        what = "removed" if clean and f["kind"] == "staging" else f["kind"]
        hint = ""
        if f["kind"] == "checkpoint":
            hint = (f"  (damaged, cannot be recovered: remove it with rm -r {f['path']})"
                    if f.get("damaged") else f"  (ddarm recover {f['path']})")  # fmt: skip
        _say(f"{what:10s} {f['bytes'] / 1e6:8.2f} MB  {f['path']}{hint}")
    n = sum(f["kind"] == "staging" for f in found)
    _say(f"{len(found)} left by killed runs under {folder}/"
         + (f"; {n} removed" if clean else (f"; remove the {n} staging leftovers with --clean"
                                            if n else "")))  # fmt: skip


def _model_description(path: Path) -> str:
    text = path.read_text(errors="replace")
    if "<!--" in text:  # the comment's first sentence, whole (it may run over lines)
        comment = " ".join(text.split("<!--", 1)[1].split("-->", 1)[0].split())
        first = comment.split(". ", 1)[0].rstrip(".") + "."
        return re.sub(r"^ddarm(?: [\w.-]+)?: ", "", first).strip()
    return ""


def main() -> None:
    """Console entry point."""
    try:
        app()
    except KeyboardInterrupt:  # outside a run (a run keeps its ticks and exits 130 itself)
        err.print("[bold red]interrupted[/]")
        raise SystemExit(130) from None
