"""Checkpointing a running simulation (issues 13 and 25): the :class:`Checkpointer` a run hands
its chunks to, as they are simulated. The chunk format, its lock and its reader are
:mod:`ddarm.results.checkpoint`'s; :mod:`ddarm.run.recover` turns a killed run's chunks into
its output folder."""

from __future__ import annotations

import os
from collections.abc import Sequence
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
    Invocation,
    columns_digest,
    refuse_taken,
    remove,
    save_npz,
    try_lock,
    unlock,
)
from ddarm.results.outputs import replace_file
from ddarm.results.recorder import log_of
from ddarm.run.loop import Simulation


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
        try:
            self._write_meta()
        except BaseException:  # a folder with only its lock would block every later run
            self.close()
            remove(self.folder)
            raise

    def _write_meta(self) -> None:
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
            from ddarm.viz.recording import write_recording  # lazy: defers matplotlib, rerun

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
