"""The one writer of a run's folder: ``ddarm run``, ``ddarm.simulate(out=...)`` and
``ddarm recover`` write it here. A run is staged beside its folder, checkpointed as it goes
(:class:`~ddarm.run.checkpointing.Checkpointer`), and its arrays, summary, plots and recording
put in place at once (:mod:`ddarm.results.outputs`). A failed run never replaces a complete
result: it goes beside it (``NAME.failed``). Only ddarm's own files are ever replaced."""

from __future__ import annotations

import hashlib
import math
import os
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from ddarm.errors import InputError, OutputsInterruptedError
from ddarm.results import outputs
from ddarm.results.checkpoint import (
    FORCE_ARROW_M_PER_N,
    Invocation,
    folder_for,
    refuse_stale,
    schedule,
)
from ddarm.results.runlog import RunLog
from ddarm.run.checkpointing import Checkpointer
from ddarm.run.loop import Simulation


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
        from ddarm.viz import write_run_plots  # lazy: matplotlib, only when plots are asked for

        write_run_plots(log, staged / "plots")
    if inv.rrd is not None and outside_recording(inv, final) is None:
        from ddarm.viz.recording import write_recording  # lazy: rerun, only for a recording

        write_recording(log, sim, staged / Path(inv.rrd).name, inv.force_arrow_m_per_N)


#: The longest name of a default output folder before its overrides are a digest instead.
MAX_NAME = 80


def default_folder(scenario: str, controller: str | None = None, sets: Sequence[str] = ()) -> Path:
    """``out/NAME``, named by what differs from the scenario as its file says, so that a run of
    another law or other overrides never replaces it: ``out/press_soft``,
    ``out/press_soft@integral`` (``--controller integral``; a law file by its class),
    ``out/press_soft+duration_s=2`` (``--set duration_s=2``; overrides too long or odd for a
    name become a digest of them, ``+3fa2c1d0``)."""
    name = scenario
    if controller:
        name += "@" + re.sub(r"[^\w.-]", "_", controller.rsplit(":", 1)[-1].rsplit("/", 1)[-1])
    if sets:
        plain = [s.replace('"', "").replace("'", "") for s in sets]
        readable = "+" + "+".join(plain)
        odd = any(re.search(r"[^\w.=,-]", s) for s in plain) or plain != list(sets)
        if len(name + readable) > MAX_NAME or odd:
            readable = "+" + hashlib.sha256("\n".join(sets).encode()).hexdigest()[:8]
        name += readable
    return Path("out") / name


@dataclass(frozen=True)
class FolderRun:
    """What :func:`run_into_folder` did: the log, where its outputs went (``out_dir``, or
    ``NAME.failed`` beside a complete result), where the run asked them to go, and its
    recording."""

    log: RunLog
    out_dir: Path
    asked: Path
    rrd: Path | None

    @property
    def beside(self) -> bool:
        """The outputs went beside a complete result instead of over it."""
        return self.out_dir != self.asked


def run_into_folder(
    sim: Simulation,
    out_dir: Path,
    *,
    scenario: str,
    sets: Sequence[str] = (),
    force: bool = False,
    plots: bool = True,
    rrd: Path | None = None,
    force_arrow_m_per_N: float = FORCE_ARROW_M_PER_N,
    checkpoint_s: float = 0.0,
    progress: Callable[[int, int], None] | None = None,
) -> FolderRun:
    """Run ``sim`` to its end (or its failure, or Ctrl-C: the ticks done) and write its folder
    ``out_dir``: ``run.npz``, ``summary.json``, ``plots/`` (with ``plots``) and the recording
    (``rrd``: inside ``out_dir`` or anywhere else). With ``checkpoint_s`` > 0 a run longer
    than 1 s is checkpointed into ``OUT.checkpoint/`` as it goes (chunks of at most the lesser
    of ``checkpoint_s`` and a tenth of the run), for ``ddarm recover``; ``scenario`` and
    ``sets`` say how to resolve the scenario again there. Everything that can be refused is
    refused before the run (:class:`~ddarm.errors.InputError`); Ctrl-C while the outputs are
    written leaves the folder as it was (:class:`~ddarm.errors.OutputsInterruptedError`)."""
    if not (math.isfinite(checkpoint_s) and checkpoint_s >= 0):
        raise InputError(
            f"--checkpoint-s must be a finite number of seconds >= 0, got {checkpoint_s}"
        )
    if not (math.isfinite(force_arrow_m_per_N) and force_arrow_m_per_N > 0):
        raise InputError(f"--force-arrow must be a positive, finite length per newton "
                         f"(m/N), got {force_arrow_m_per_N}")  # fmt: skip
    inv = Invocation(
        scenario, tuple(sets), os.getcwd(), str(out_dir), None if rrd is None else str(rrd),
        force_arrow_m_per_N, plots,
    )  # fmt: skip
    rate_hz = sim.resolved.scenario.loop.rate_hz
    ends = schedule(sim.n_ticks, rate_hz, checkpoint_s) if checkpoint_s else []
    cp: Checkpointer | None = None
    # where the outputs go must be writable, and ddarm's, before anything runs
    if rrd is not None and rrd.is_dir():
        raise InputError(f"--rrd {rrd}: is a folder (a recording file goes there)")
    refuse_stale(out_dir)  # a killed run's chunks are never overwritten
    outside = outside_recording(inv, out_dir)
    if outside is not None:
        outputs.claim_file(outside, "--rrd")
    inside = [] if rrd is None or outside is not None else [rrd.name]
    staged = outputs.stage(out_dir, force, [*outputs.RUN_FILES, *inside])
    try:  # whatever escapes before the outputs are written leaves no staging folder or lock
        if ends:
            cp = Checkpointer(folder_for(out_dir), sim, ends, inv)
            cp.start()
        try:
            log = sim.run(progress, cp.chunk if cp is not None else None, ends)
        except KeyboardInterrupt:  # the ticks done are the log (its error says where it stopped)
            log = sim.log()
        final = out_dir
        # a failed run never replaces a complete result: it goes beside it
        if log.error is not None and outputs.holds_complete_result(out_dir):
            final = outputs.failed_folder(out_dir, force)
            if rrd is not None and outside is None:  # its recording goes with it
                rrd = final / rrd.name
                inv = replace(inv, rrd=str(rrd))
    except BaseException:
        outputs.discard(staged)
        if cp is not None:
            cp.close()  # the chunks written stay, for ddarm recover
        raise
    try:  # everything into the staging folder, then in place at once
        with outputs.filling(staged, final, force):
            write_outputs(log, sim, staged, final, inv)
            if outside is not None:
                from ddarm.viz.recording import write_recording  # lazy: rerun, asked by --rrd

                outputs.replace_file(
                    outside,
                    lambda tmp: write_recording(log, sim, tmp, force_arrow_m_per_N),
                    "--rrd",
                )
    except KeyboardInterrupt:  # none of the outputs is put in place
        kept = f"; {final}/ is as it was" if final.exists() else ""
        if cp is None:
            raise OutputsInterruptedError(
                f"interrupted while writing the outputs{kept}; run it again"
            ) from None
        cp.close()  # its chunks hold the ticks done: a recovery writes them
        what = "The run itself completed, and its checkpoint holds every tick" if (
            log.error is None) else "Its checkpoint holds the ticks done"  # fmt: skip
        raise OutputsInterruptedError(
            f"interrupted while writing the outputs{kept}. {what}: "
            f"ddarm recover {folder_for(out_dir)}"
        ) from None
    except BaseException:
        if cp is not None:
            cp.close()  # a run that could not write its outputs is recovered from its chunks
        raise
    if cp is not None:
        cp.discard()
    return FolderRun(log, final, out_dir, rrd)
