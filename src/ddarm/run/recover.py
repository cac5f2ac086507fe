"""Recovering a killed run (``ddarm recover``, issues 13 and 25): every whole chunk of its
checkpoint, those after a missing or damaged one too, written as the run's output folder by
the one writer of a run's folder (:mod:`ddarm.run.folder`), with the missing ticks named. The
checkpoint is never deleted unless asked (``--clean``, after a recovery of every tick)."""

from __future__ import annotations

import contextlib
import json
import math
import os
import types
from dataclasses import dataclass, replace
from pathlib import Path

from ddarm.core.jsonsafe import dumps
from ddarm.errors import InputError
from ddarm.results import outputs
from ddarm.results.checkpoint import (
    RECOVERED,
    Checkpoint,
    KilledRunError,
    locked,
    read,
    read_meta,
    remove,
)
from ddarm.results.outputs import replace_file
from ddarm.results.recorder import log_of
from ddarm.results.runlog import RunLog
from ddarm.run.folder import outside_recording, write_outputs
from ddarm.run.loop import Simulation
from ddarm.scenario import load_scenario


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
    if sim.perception is not None:  # its frame counts, as the run had them at its last tick
        sim.perception.replay(cp.arrays["t_s"], resolved.scenario.seed)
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
        from ddarm.viz.recording import write_recording  # lazy: rerun, asked by --rrd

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
