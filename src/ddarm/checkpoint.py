"""Checkpoints of a long run (issue 13): its columns, and its recording, written in chunks
while it runs, so that a ``kill -9`` loses at most the last chunk.

``ddarm run`` checkpoints a run longer than one chunk (``--checkpoint-s``, 10 s of simulated
time by default) into ``<out>.checkpoint/`` beside its output folder:

- ``meta.json``: how the run was invoked (scenario, ``--set`` values, folder), its scenario
  hash, chunk length, loop period and output paths; written first;
- ``columns-NNNNN.npz``: the log's columns (:data:`ddarm.runlog.COLUMNS`) of chunk N, ticks
  ``N × chunk`` to ``(N + 1) × chunk``, with the switches and clamp count so far;
- ``recording-NNNNN.rrd``: that chunk's rerun recording (when the run writes one), a
  complete recording of its own under the run's recording id: the viewer merges the chunks
  (``ddarm view <out>.checkpoint``).

Every file goes through a temporary sibling and ``os.replace``: each chunk on disk is whole.
The folder is removed once the run's outputs are in place. After a kill,
``ddarm recover <out>.checkpoint`` turns the chunks into the run's output folder (status
``failed``, the error saying how many ticks survived).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import types
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ddarm import outputs
from ddarm.errors import InputError, RunFailedError
from ddarm.jsonsafe import dumps
from ddarm.outputs import replace_file

if TYPE_CHECKING:
    from ddarm.loop import Simulation
    from ddarm.runlog import RunLog

#: Default chunk length [s of simulated time].
CHECKPOINT_S = 10.0
SUFFIX = ".checkpoint"
_FORMAT = 1
_COLUMNS = re.compile(r"^columns-(\d{5})\.npz$")
_RECORDING = re.compile(r"^recording-(\d{5})\.rrd$")
_META = "_checkpoint_meta"  # the npz entry holding a chunk's switches and counts


def folder_for(out_dir: Path) -> Path:
    """The checkpoint folder of the output folder ``out_dir``: ``<out_dir>.checkpoint``."""
    out_dir = Path(out_dir)
    return out_dir.parent / (out_dir.name + SUFFIX)


class KilledRunError(RunFailedError):
    """A run killed before its end, recovered from its checkpoint: the ticks of its whole
    chunks are kept."""

    def __init__(self, ticks: int, of: int, sim_time_s: float) -> None:
        self.sim_time_s = sim_time_s
        super().__init__(
            f"killed before its end; recovered {ticks} of {of} ticks (t < {sim_time_s:.4f} s) "
            "from its checkpoint"
        )


@dataclass(frozen=True)
class Invocation:
    """How a run was asked for: enough to resolve its scenario again (``ddarm recover``)."""

    scenario: str
    sets: tuple[str, ...]
    cwd: str
    out_dir: str
    rrd: str | None = None
    force_arrow_m_per_N: float = 0.01
    plots: bool = True


class Checkpointer:
    """Writes a running :class:`~ddarm.loop.Simulation`'s chunks into ``folder``: call
    :meth:`start` before the run, pass :meth:`chunk` to ``Simulation.run(on_chunk=…)``, and
    :meth:`discard` once the outputs are in place."""

    def __init__(
        self, folder: Path, sim: Simulation, chunk_ticks: int, invocation: Invocation
    ) -> None:
        if chunk_ticks < 1:
            raise ValueError(f"chunk_ticks must be at least 1, got {chunk_ticks}")
        self.folder = Path(folder)
        self.sim = sim
        self.chunk_ticks = chunk_ticks
        self.invocation = invocation
        self.written = 0  # chunks on disk

    def start(self) -> None:
        """Create the folder and write ``meta.json``. A folder left by a killed run is not
        overwritten (:func:`refuse_stale`)."""
        _refuse(self.folder)
        try:
            self.folder.mkdir(parents=True)
        except OSError as exc:
            raise InputError(f"{self.folder}: cannot write there ({exc.strerror or exc})") from None
        sim = self.sim
        meta = {
            "format": _FORMAT,
            "pid": os.getpid(),
            "invocation": self.invocation.__dict__,
            "scenario_name": sim.resolved.scenario.name,
            "scenario_hash": sim.resolved.hash(),
            "chunk_ticks": self.chunk_ticks,
            "period_s": sim.period_s,
            "n_ticks": sim.n_ticks,
        }
        replace_file(self.folder / "meta.json", lambda p: p.write_text(dumps(meta, indent=2)))

    def chunk(self, k0: int, k1: int) -> None:
        """Write ticks ``k0`` to ``k1`` as the next chunk (and its recording)."""
        sim = self.sim
        columns = sim.columns(k0, k1)
        ctx = sim.context()
        meta = {
            "k0": k0,
            "k1": k1,
            "torque_clamp_ticks": ctx.torque_clamp_ticks,
            "switches": [s._asdict() for s in ctx.switches],
            "wall_time_s": sim.wall_time_s,
        }
        i = k0 // self.chunk_ticks
        replace_file(
            self.folder / f"columns-{i:05d}.npz",
            lambda p: _save_npz(p, {**columns, _META: np.array(dumps(meta))}),
        )
        inv = self.invocation
        if inv.rrd is not None:
            from ddarm.runlog import log_of
            from ddarm.viz.recording import write_recording

            log = log_of(dict(columns), ctx, sim.wall_time_s, None)
            replace_file(
                self.folder / f"recording-{i:05d}.rrd",
                lambda p: write_recording(log, sim, p, inv.force_arrow_m_per_N),
            )
        self.written = i + 1

    def discard(self) -> None:
        """Remove the folder (the run's outputs are in place)."""
        shutil.rmtree(self.folder, ignore_errors=True)


def refuse_stale(out_dir: Path) -> None:
    """:class:`InputError` where ``out_dir``'s checkpoint folder exists: a killed run's chunks
    (recover or remove them first) or a run in progress. Any run into ``out_dir`` checks this,
    with checkpoints or without, so that a later recovery cannot replace a newer result."""
    _refuse(folder_for(out_dir))


def _refuse(folder: Path) -> None:
    if not folder.exists():
        return
    pid = _writer(folder)
    if pid is not None and pid != os.getpid() and outputs.process_alive(pid):
        raise InputError(
            f"{folder}: a run in progress (process {pid}) is writing there; choose another "
            "output folder with --out"
        )
    raise InputError(
        f"{folder}: holds the checkpoint of an earlier run that did not finish; recover it "
        f"(ddarm recover {folder}) or remove it (rm -r {folder})"
    )


def _writer(folder: Path) -> int | None:
    """The process that wrote a checkpoint folder's meta.json, if it says."""
    try:
        return int(json.loads((folder / "meta.json").read_text())["pid"])
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _save_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    with open(path, "wb") as fh:  # a file object: numpy adds no suffix to the tmp name
        np.savez(fh, **arrays)  # type: ignore[arg-type]


@dataclass(frozen=True)
class Checkpoint:
    """A checkpoint folder as read back: its ``meta.json``, the columns of its whole
    contiguous chunks from tick 0, the last chunk's switches and counts, and its recordings."""

    folder: Path
    meta: dict[str, Any]
    arrays: dict[str, np.ndarray]
    last: dict[str, Any]
    recordings: tuple[Path, ...]

    @property
    def ticks(self) -> int:
        return len(self.arrays["t_s"]) if self.arrays else 0

    @property
    def invocation(self) -> Invocation:
        return Invocation(
            **{**self.meta["invocation"], "sets": tuple(self.meta["invocation"]["sets"])}
        )


def read(folder: str | os.PathLike[str]) -> Checkpoint:
    """Read a checkpoint folder: the chunks from 0 up to the first missing or unreadable one.
    :class:`InputError` where it is no checkpoint."""
    folder = Path(folder)
    meta_path = folder / "meta.json"
    if not meta_path.is_file():
        raise InputError(f"{folder}: not a checkpoint folder (no meta.json)")
    try:
        meta = json.loads(meta_path.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(f"{meta_path}: cannot read it: {exc}") from None
    if meta.get("format") != _FORMAT:
        raise InputError(f"{meta_path}: checkpoint format {meta.get('format')!r}, expected 1")
    chunk_ticks = int(meta["chunk_ticks"])
    found = sorted(int(m.group(1)) for p in folder.iterdir() if (m := _COLUMNS.match(p.name)))
    parts: list[dict[str, np.ndarray]] = []
    last: dict[str, Any] = {"switches": [], "torque_clamp_ticks": 0, "wall_time_s": 0.0}
    for i in found:
        if i != len(parts):
            break  # a gap: what follows it cannot be placed
        try:
            with np.load(folder / f"columns-{i:05d}.npz") as z:
                part = {k: z[k] for k in z.files}
        except (OSError, ValueError) as exc:  # pragma: no cover - files are written whole
            raise InputError(f"{folder}: chunk {i} is unreadable ({exc})") from None
        info = json.loads(str(part.pop(_META)))
        if info["k0"] != i * chunk_ticks:
            break
        parts.append(part)
        last = info
    arrays = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]} if parts else {}
    recordings = tuple(
        sorted(
            folder / p.name
            for p in folder.iterdir()
            if (m := _RECORDING.match(p.name)) and int(m.group(1)) < len(parts)
        )
    )
    return Checkpoint(folder, meta, arrays, last, recordings)


def recover(folder: str | os.PathLike[str], out_dir: Path | None = None) -> tuple[RunLog, Path]:
    """The killed run of a checkpoint as a :class:`~ddarm.runlog.RunLog` of its whole chunks
    (its error a :class:`KilledRunError`), written as its output folder (``out_dir``, default
    the run's own) with its plots and recording, whole or not at all; the checkpoint is removed
    after. The scenario is resolved again as the run was invoked, and must be unchanged."""
    from ddarm.loop import Simulation
    from ddarm.runlog import log_of
    from ddarm.scenario import load_scenario

    cp = read(folder)
    if cp.ticks == 0:
        raise InputError(
            f"{cp.folder}: no whole chunk was written before the run stopped: nothing to "
            f"recover; remove it (rm -r {cp.folder})"
        )
    inv = cp.invocation
    try:
        with contextlib.chdir(inv.cwd):
            resolved = load_scenario(inv.scenario, list(inv.sets))
    except (InputError, OSError) as exc:
        raise InputError(
            f"{cp.folder}: cannot resolve the run's scenario again ({inv.scenario!r} with "
            f"{list(inv.sets)} in {inv.cwd}): {exc}"
        ) from None
    if resolved.hash() != cp.meta["scenario_hash"]:
        raise InputError(
            f"{cp.folder}: the scenario {inv.scenario!r} changed since the run (its hash "
            f"differs), so it cannot be recovered as that run; its columns are in "
            f"{cp.folder}/columns-*.npz and its recordings beside them"
        )
    sim = Simulation(resolved)
    switches = [types.SimpleNamespace(**s) for s in cp.last["switches"]]
    ctx = replace(
        sim.context(), switches=switches, torque_clamp_ticks=cp.last["torque_clamp_ticks"]
    )
    error = KilledRunError(cp.ticks, int(cp.meta["n_ticks"]), cp.ticks * sim.period_s)
    log = log_of(dict(cp.arrays), ctx, float(cp.last["wall_time_s"]), error)
    final = Path(out_dir) if out_dir is not None else Path(inv.cwd) / inv.out_dir
    summary = final / "summary.json"
    if summary.is_file() and summary.stat().st_mtime > (cp.folder / "meta.json").stat().st_mtime:
        raise InputError(
            f"{final}: holds a run newer than the checkpoint's; recover into another folder "
            f"(ddarm recover {cp.folder} --out OTHER)"
        )
    with outputs.output_folder(final) as staged:
        write_outputs(log, sim, staged, final, inv)
    cp_rrd = outside_recording(inv, final)
    if cp_rrd is not None:
        from ddarm.viz.recording import write_recording

        outputs.replace_file(
            cp_rrd, lambda p: write_recording(log, sim, p, inv.force_arrow_m_per_N)
        )
    shutil.rmtree(cp.folder, ignore_errors=True)
    return log, final


def outside_recording(inv: Invocation, final: Path) -> Path | None:
    """The recording file of ``inv`` where it goes outside the output folder ``final``."""
    if inv.rrd is None:
        return None
    rrd = Path(inv.cwd) / inv.rrd
    return None if rrd.resolve().parent == final.resolve() else rrd


def write_outputs(log: RunLog, sim: Simulation, staged: Path, final: Path, inv: Invocation) -> None:
    """A run's outputs into its staging folder: run.npz, summary.json, plots and, when the
    recording goes inside the output folder, the recording."""
    from ddarm.viz import write_run_plots

    log.write_into(staged)
    if inv.plots and log.arrays["t_s"].size > 1:
        write_run_plots(log, staged / "plots")
    if inv.rrd is not None and outside_recording(inv, final) is None:
        from ddarm.viz.recording import write_recording

        write_recording(log, sim, staged / Path(inv.rrd).name, inv.force_arrow_m_per_N)


def recordings_of(paths: Sequence[Path]) -> list[Path]:
    """The recordings a viewer should open for ``paths``: a checkpoint folder's chunks."""
    out: list[Path] = []
    for p in paths:
        if p.is_dir() and (p / "meta.json").is_file():
            out.extend(read(p).recordings)
        else:
            out.append(p)
    return out
