"""Checkpointing a running simulation, and recovering a killed one (issues 13 and 25): the
chunk format, its lock and its reader are :mod:`ddarm.results.checkpoint`'s; here the
:class:`Checkpointer` that a run hands its chunks to, and :func:`recover`, which turns a killed
run's chunks into its output folder (with plots and recording, as the run would have)."""

from __future__ import annotations

import contextlib
import json
import math
import os
import types
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ddarm.core.jsonsafe import dumps
from ddarm.errors import InputError
from ddarm.results import outputs
from ddarm.results.checkpoint import (
    FORMAT,
    LOCK,
    META_ENTRY,
    RECORDING_MIN_S,
    RECOVERED,
    Checkpoint,
    Invocation,
    KilledRunError,
    columns_digest,
    locked,
    read,
    read_meta,
    refuse_taken,
    remove,
    save_npz,
    try_lock,
    unlock,
)
from ddarm.results.outputs import replace_file
from ddarm.results.recorder import log_of
from ddarm.results.runlog import RunLog
from ddarm.run.loop import Simulation
from ddarm.scenario import load_scenario
from ddarm.viz import write_run_plots
from ddarm.viz.recording import write_recording


class Checkpointer:
    """Writes a running :class:`~ddarm.run.loop.Simulation`'s chunks into ``folder``: call
    :meth:`start` before the run, pass :meth:`chunk` to ``Simulation.run(on_chunk=…)`` with
    :attr:`boundaries` as its ``chunk_ticks``, and :meth:`discard` once the outputs are in
    place. ``chunk_ticks`` is a length (every chunk as long) or the chunks' end ticks."""

    def __init__(
        self,
        folder: Path,
        sim: Simulation,
        chunk_ticks: int | Sequence[int],
        invocation: Invocation,
    ) -> None:
        if isinstance(chunk_ticks, int):
            if chunk_ticks < 1:
                raise ValueError(f"chunk_ticks must be at least 1, got {chunk_ticks}")
            ends = list(range(chunk_ticks, sim.n_ticks + 1, chunk_ticks))
        else:
            ends = list(chunk_ticks)
        if not ends or any(b <= a for a, b in zip([0, *ends], ends, strict=False)):
            raise ValueError(f"chunk ends must increase from above 0, got {ends[:5]}")
        self.folder = Path(folder)
        self.sim = sim
        self.boundaries = ends
        self.invocation = invocation
        self.written = 0  # chunks on disk
        self._recorded = 0  # the ticks before this have a recording chunk
        self._lock: int | None = None

    def start(self) -> None:
        """Create the folder, take its lock and write ``meta.json``. A folder left by a killed
        run is not overwritten (:func:`refuse_stale`)."""
        refuse_taken(self.folder)
        try:
            self.folder.mkdir(parents=True)
            self._lock = try_lock(self.folder)
        except OSError as exc:
            raise InputError(f"{self.folder}: cannot write there ({exc.strerror or exc})") from None
        outputs.own_file(self.folder / LOCK)
        sim = self.sim
        meta = {
            "format": FORMAT,
            "pid": os.getpid(),
            "invocation": {**self.invocation.__dict__, "sets": list(self.invocation.sets)},
            "scenario_name": sim.resolved.scenario.name,
            "scenario_hash": sim.resolved.hash(),
            "boundaries": self.boundaries,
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
            "sha256": columns_digest(columns),
            "torque_clamp_ticks": ctx.torque_clamp_ticks,
            "switches": [s._asdict() for s in ctx.switches],
            "wall_time_s": sim.wall_time_s,
        }
        i = self.boundaries.index(k1)
        replace_file(
            self.folder / f"columns-{i:05d}.npz",
            lambda p: save_npz(p, {**columns, META_ENTRY: np.array(dumps(meta))}),
        )
        inv = self.invocation
        span = round(RECORDING_MIN_S / sim.period_s)
        if inv.rrd is not None and (k1 - self._recorded >= span or k1 == self.boundaries[-1]):
            from ddarm.viz.recording import write_recording

            log = log_of(sim.columns(self._recorded, k1), ctx, sim.wall_time_s, None)
            replace_file(
                self.folder / f"recording-{i:05d}.rrd",
                lambda p: write_recording(log, sim, p, inv.force_arrow_m_per_N),
            )
            self._recorded = k1
        self.written = i + 1

    def discard(self) -> None:
        """Remove the folder's files (the run's outputs are in place) and release its lock."""
        remove(self.folder)
        self.close()

    def close(self) -> None:
        """Release the folder's lock and keep its files (the run stopped without outputs:
        ``ddarm recover`` may take them)."""
        unlock(self._lock)
        self._lock = None


@dataclass(frozen=True)
class Recovery:
    """What ``ddarm recover`` did: the log, where its outputs went, and what was read."""

    log: RunLog
    out_dir: Path
    rrd: Path | None
    checkpoint: Checkpoint
    beside: bool  # written beside a complete result (NAME.failed) instead of in its place
    cleaned: bool


def recover(
    folder: str | os.PathLike[str],
    out_dir: Path | None = None,
    rrd: Path | None = None,
    clean: bool = False,
    force: bool = False,
) -> Recovery:
    """The killed run of a checkpoint as a :class:`~ddarm.results.runlog.RunLog` of its whole
    chunks, written as its output folder (``out_dir``, default the run's own) with its plots and
    recording (``rrd``, default where the run put it; inside ``out_dir`` where ``out_dir`` is
    given), whole or not at all. A run recovered whole has the status it would have had;
    otherwise its error (a :class:`KilledRunError`) names the missing ticks, and where the
    folder holds a complete result it goes beside it (``NAME.failed``). The checkpoint is kept
    unless ``clean``; a live run's is refused. The scenario is resolved again as the run was
    invoked, and must be unchanged."""
    folder = Path(folder)
    try:  # no checkpoint, or a damaged meta.json: refused before the lock
        read_meta(folder)
    except InputError as exc:
        if not (folder / "meta.json").is_file():
            raise
        raise InputError(
            f"{exc}; this checkpoint cannot be recovered (its chunks are as they were): "
            f"remove it with rm -r {folder}"
        ) from None
    with locked(folder):
        return _recover(folder, out_dir, rrd, clean, force)


def _recover(
    folder: Path, out_dir: Path | None, rrd: Path | None, clean: bool, force: bool
) -> Recovery:
    from ddarm.run.loop import Simulation

    cp = read(folder)
    if cp.ticks == 0:
        why = "; ".join(f"chunk {i}: {w}" for i, w in cp.damaged[:3])
        raise InputError(
            f"{cp.folder}: no whole chunk was written before the run stopped: nothing to "
            f"recover{f' ({why})' if why else ''}; remove it (rm -r {cp.folder})"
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
    if sim.n_ticks != cp.meta["n_ticks"] or not math.isclose(sim.period_s, cp.meta["period_s"]):
        raise InputError(f"{cp.folder}/meta.json: its ticks and period do not match its scenario")
    switches = [types.SimpleNamespace(**s) for s in cp.last["switches"]]
    ctx = replace(
        sim.context(), switches=switches, torque_clamp_ticks=cp.last["torque_clamp_ticks"]
    )
    error = None if cp.whole else KilledRunError(
        cp.ticks, int(cp.meta["n_ticks"]), sim.period_s, cp.missing
    )  # fmt: skip
    log = log_of(dict(cp.arrays), ctx, float(cp.last["wall_time_s"]), error)
    explicit = out_dir is not None
    final = Path(out_dir) if out_dir is not None else Path(inv.cwd) / inv.out_dir
    beside = False
    if error is not None and outputs.holds_complete_result(final):
        final, beside = outputs.failed_folder(final, force), True
    elif error is None and _newer(final, cp.folder) and not _recovered_into(cp.folder, final):
        raise InputError(
            f"{final}: holds a run newer than the checkpoint's; recover into another folder "
            f"(ddarm recover {cp.folder} --out OTHER)"
        )
    rec: Path | None
    if rrd is not None:
        rec = Path(rrd)
        inv = replace(inv, rrd=str(rec.resolve()))
    elif inv.rrd is not None and (explicit or beside):  # everything goes where it was sent
        rec = final / Path(inv.rrd).name
        inv = replace(inv, rrd=str(rec.resolve()))
    else:
        rec = None if inv.rrd is None else Path(inv.cwd) / inv.rrd
    if rec is not None and rec.is_dir():
        raise InputError(f"--rrd {rec}: is a folder (a recording file goes there)")
    outside = outside_recording(inv, final)
    if outside is not None:
        outputs.claim_file(outside, "--rrd")
    inside = [] if inv.rrd is None or outside is not None else [Path(inv.rrd).name]
    with outputs.output_folder(final, force, names=[*outputs.RUN_FILES, *inside]) as staged:
        write_outputs(log, sim, staged, final, inv)
    if outside is not None:
        outputs.replace_file(
            outside, lambda p: write_recording(log, sim, p, inv.force_arrow_m_per_N), "--rrd"
        )
    if clean:
        remove(cp.folder)
    else:  # where it went: recovering again into the same folder replaces that recovery
        note = {"out_dir": str(final.resolve()), "ticks": cp.ticks}
        replace_file(cp.folder / RECOVERED, lambda p: p.write_text(dumps(note)))
    return Recovery(log, final, rec, cp, beside, clean)


def _recovered_into(folder: Path, final: Path) -> bool:
    """``final`` holds this checkpoint's own earlier recovery (nothing newer since)."""
    note = folder / RECOVERED
    try:
        said = json.loads(note.read_text())
        summary = (final / "summary.json").stat().st_mtime
        return bool(said["out_dir"] == str(final.resolve()) and summary <= note.stat().st_mtime)
    except (OSError, ValueError, KeyError, TypeError):
        return False


def _newer(final: Path, folder: Path) -> bool:
    summary = final / "summary.json"
    try:
        return (
            summary.is_file() and summary.stat().st_mtime > (folder / "meta.json").stat().st_mtime
        )
    except OSError:
        return False


def outside_recording(inv: Invocation, final: Path) -> Path | None:
    """The recording file of ``inv`` where it goes outside the output folder ``final``."""
    if inv.rrd is None:
        return None
    rrd = Path(inv.cwd) / inv.rrd
    return None if rrd.resolve().parent == final.resolve() else rrd


def write_outputs(log: RunLog, sim: Simulation, staged: Path, final: Path, inv: Invocation) -> None:
    """A run's outputs into its staging folder: run.npz, summary.json, plots and, when the
    recording goes inside the output folder, the recording."""

    log.write_into(staged)
    if inv.plots and log.arrays["t_s"].size > 1:
        write_run_plots(log, staged / "plots")
    if inv.rrd is not None and outside_recording(inv, final) is None:
        write_recording(log, sim, staged / Path(inv.rrd).name, inv.force_arrow_m_per_N)
