"""`ddarm view`: a recording (or a checkpoint's chunks) in the rerun viewer, native or served on
the web."""

from __future__ import annotations

import ipaddress
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.markup import escape

from ddarm.cli.common import err, fail
from ddarm.errors import InputError
from ddarm.results import checkpoint

app = typer.Typer(rich_markup_mode="markdown")


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _rerun_binary() -> str | None:
    """rerun-sdk's viewer binary itself: its `rerun` script is a Python wrapper that
    starts it as a child and does not pass SIGTERM on."""
    try:
        import rerun_cli  # lazy: defers rerun_cli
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

    # lazy: defers matplotlib, mujoco, numba, pinocchio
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


def open_viewer(path: Path, web: bool, port: int, bind: str = "127.0.0.1") -> None:
    """The bundled rerun viewer on `path`: native, or a web viewer served on `bind` (its
    address printed) until interrupted."""

    _check_viewer(path, web, port, bind)
    exe = _rerun_binary() or shutil.which("rerun") or str(Path(sys.executable).parent / "rerun")
    files = [str(f) for f in _recordings(path)]
    from ddarm.core.toollogs import ToolLog  # lazy: defers mujoco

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
        open_viewer(recording, web=web or not has_display(), port=port, bind=bind)
    except InputError as exc:
        raise fail(exc) from None
