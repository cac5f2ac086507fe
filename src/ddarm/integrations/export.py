"""A saved run exported for other tools (``ddarm export``): a rosbag2 for ROS 2's tools
(:mod:`ddarm.integrations.rosbag2`), or its per-tick arrays as one CSV or Parquet table
(:mod:`ddarm.integrations.tables`).

**What is read.** ``run`` is a run folder (``ddarm run``'s, ``RunLog.save``'s) or the path of
its ``run.npz``; its ``summary.json`` is read too (the arm model, the force direction), and
both are checked as :meth:`~ddarm.results.runlog.RunLog.load` checks them: a missing,
damaged or half-written run is bad input (exit 2) naming the file. A failed run's partial log
exports as it is (the record says its status).

**What is written.** The folder ``out`` (default: ``RUN-FORMAT`` beside the run folder) holds
the export and ``export.json``, the record of what was written (:meth:`Exported.record`):

- ``rosbag2``: the bag itself (``metadata.yaml`` and ``NAME.mcap``, NAME the folder's name), so
  that ``ros2 bag info OUT`` reads it;
- ``csv``: ``run.csv``; ``parquet``: ``run.parquet``.

**Whose folder.** The export is written in a staging folder beside ``out`` and put in place
whole (:mod:`ddarm.results.outputs`): a killed export leaves no half bag in ``out``. An export
replaces only an earlier export's files: ``out`` may be new, empty, or an earlier export's
(its manifest lists ``export.json``); a folder of files ddarm did not write is refused (exit 2)
unless ``force`` (then the export goes beside them, none replaced); a folder of another ddarm
command's outputs (a run folder) is refused, ``force`` or not.
"""

from __future__ import annotations

import importlib.util
import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import ddarm
from ddarm.core.jsonsafe import dumps
from ddarm.errors import InputError, UnknownNameError
from ddarm.integrations import tables
from ddarm.results import outputs
from ddarm.results.runlog import RunLog

FORMATS = ("rosbag2", "csv", "parquet")
#: The record of an export, in its folder; an export replaces only a folder that lists it.
RECORD = "export.json"
#: What a format needs beyond ddarm's own dependencies: (module, how to install it). Parquet's
#: pyarrow comes with rerun-sdk, one of ddarm's dependencies, so it is there unless removed.
NEEDS: dict[str, tuple[str, str]] = {
    "rosbag2": ("rosbags", "pip install 'ddarm[ros]'"),
    "parquet": ("pyarrow", "pip install pyarrow"),
}
#: How the stamps are made from the run's times (the bag's and the table's epoch).
STAMPS = "round(t_s * 1e9) ns: the run's t = 0 s is 0 ns (a run does not record its wall time)"


@dataclass(frozen=True)
class TopicWritten:
    """A topic of a written bag and the messages it holds."""

    topic: str
    msgtype: str
    frame_id: str
    messages: int


@dataclass(frozen=True)
class Exported:
    """What an export wrote: the ``format``, the folder ``path`` and the ``files`` in it, the
    ``run`` read, its ticks and their stamps' range [ns], and the bag's ``topics`` or the
    table's ``columns``."""

    format: str
    path: Path
    run: Path
    scenario: str
    status: str
    ticks: int
    start_ns: int
    end_ns: int
    files: tuple[str, ...]
    topics: tuple[TopicWritten, ...] = ()
    columns: tuple[str, ...] = ()

    @property
    def messages(self) -> int:
        """The bag's messages, all topics together (0 for a table)."""
        return sum(t.messages for t in self.topics)

    def record(self) -> dict[str, Any]:
        """The export as JSON data: ``export.json``, and what ``ddarm export --json`` prints."""
        out: dict[str, Any] = {
            "format": self.format,
            "path": str(self.path),
            "files": list(self.files),
            "run": str(self.run),
            "scenario": self.scenario,
            "status": self.status,
            "ticks": self.ticks,
            "stamps": {"epoch": STAMPS, "start_ns": self.start_ns, "end_ns": self.end_ns},
            "ddarm": ddarm.__version__,
        }
        if self.format == "rosbag2":
            out["topics"] = [
                {"topic": t.topic, "type": t.msgtype, "frame_id": t.frame_id,
                 "messages": t.messages}
                for t in self.topics
            ]  # fmt: skip
            out["messages"] = self.messages
        else:
            out["columns"] = list(self.columns)
            out["rows"] = self.ticks
        return out


def check_format(fmt: str) -> None:
    """:class:`UnknownNameError` for a format that is not one of :data:`FORMATS`; an
    :class:`InputError` naming the package to install where the format's library is missing."""
    if fmt not in FORMATS:
        raise UnknownNameError("export format", fmt, FORMATS)
    if fmt in NEEDS:
        module, how = NEEDS[fmt]
        if importlib.util.find_spec(module) is None:
            raise InputError(
                f"--format {fmt} needs the package {module!r}, which is not installed: {how}"
            )


def run_folder_of(run: Path) -> Path:
    """The run folder ``run`` names (itself, or the folder of its ``run.npz``); bad input for
    a path that is neither."""
    run = Path(run)
    if run.is_file():
        if run.name != "run.npz":
            raise InputError(f"{run}: expected a run folder or its run.npz, got another file")
        return run.parent
    if not run.exists():
        raise InputError(f"{run}: no such run folder (expected a run folder or its run.npz)")
    if not (run / "run.npz").exists() and (run / "meta.json").is_file():
        raise InputError(
            f"{run}: a killed run's checkpoint, not a run folder; turn it into one first with: "
            f"ddarm recover {run}"
        )
    if _kind(run / "summary.json") == "planar":
        raise InputError(
            f"{run}: a planar-arm run (chapter 7: t_s, q_rad, joints_xy), which has no forces, "
            "tool pose or modes to export; its run.npz is numpy's own (numpy.load reads it)"
        )
    return run


def _kind(summary: Path) -> str | None:
    """The ``kind`` a run's summary gives (``"planar"``); None where it gives none or cannot
    be read (:meth:`RunLog.load` then says what is wrong with it)."""
    try:
        data = json.loads(summary.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return None
    kind = data.get("kind") if isinstance(data, dict) else None
    return kind if isinstance(kind, str) else None


def default_out(run_folder: Path, fmt: str) -> Path:
    """Where an export goes without ``out``: ``RUN-FORMAT`` beside the run folder."""
    folder = Path(os.path.abspath(run_folder))
    return folder.parent / f"{folder.name}-{fmt}"


def _names(fmt: str, out: Path) -> tuple[str, ...]:
    """The files an export of ``fmt`` writes into ``out`` (top level)."""
    if fmt == "rosbag2":
        return ("metadata.yaml", f"{_bag_stem(out)}.mcap", RECORD)
    return (f"run.{fmt}", RECORD)


def _bag_stem(out: Path) -> str:
    """The name of a bag's .mcap file in ``out``: the folder's own name (as ``rosbags``
    names it)."""
    return Path(os.path.abspath(out)).name or "rosbag2"


def claim_export(out: Path, force: bool, names: tuple[str, ...]) -> None:
    """Check, before anything is written, that an export may go into ``out`` (see the
    module): a new or empty folder, an earlier export's, or (with ``force``) one of files
    ddarm did not write; never another ddarm command's folder."""
    out = Path(out)
    if out.is_dir():
        m = outputs.read_manifest(out)
        if m is not None and RECORD not in m.files:
            shown = ", ".join(sorted(m.files)[:5])
            raise InputError(
                f"{out}: holds the outputs of another ddarm command ({shown}), not an export; "
                "an export never replaces them, --force or not: choose another --out"
            )
    outputs.claim(out, force, names)


def _check_ticks(log: RunLog, where: Path) -> np.ndarray:
    """The run's stamps [ns]; bad input where it has no tick, or times that are not finite,
    non-negative and increasing (a damaged file: a stamp must tell the ticks apart)."""
    t = log.arrays["t_s"]
    if len(t) == 0:
        raise InputError(f"{where}: the run has no tick to export")
    if not (np.all(np.isfinite(t)) and t[0] >= 0 and np.all(np.diff(t) > 0)):
        raise InputError(f"{where}/run.npz: t_s: expected finite, non-negative, increasing times")
    return np.round(t * 1e9).astype(np.int64)


def export_run(
    run: Path,
    fmt: str,
    out: Path | None = None,
    force: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> Exported:
    """Export the saved run ``run`` as ``fmt`` (one of :data:`FORMATS`) into the folder ``out``
    (see the module); return what was written."""
    check_format(fmt)
    folder = run_folder_of(run)
    log = RunLog.load(folder)
    stamps = _check_ticks(log, folder)
    out = Path(out) if out is not None else default_out(folder, fmt)
    names = _names(fmt, out)
    claim_export(out, force, names)

    # lazy: defers pinocchio (the arm's model)
    from ddarm.integrations.run_arm import arm_model_of, run_arm, tool_quaternions_xyzw

    model = arm_model_of(log, str(folder))
    arm = run_arm(log, model)
    about = {
        "ddarm.scenario": log.scenario_name,
        "ddarm.scenario_hash": log.scenario_hash,
        "ddarm.status": "ok" if log.ok else "failed",
        "ddarm.stamps": STAMPS,
        "ddarm.version": ddarm.__version__,
    }
    topics: tuple[TopicWritten, ...] = ()
    cols: tuple[str, ...] = ()
    with outputs.output_folder(out, force, names=names) as staged:
        if fmt == "rosbag2":
            # lazy: defers rosbags, the optional extra ddarm[ros]
            from ddarm.integrations import rosbag2

            quats = tool_quaternions_xyzw(model, log.arrays["q"])
            inner = staged / _bag_stem(out)  # rosbags names the .mcap after its folder
            counts = rosbag2.write_bag(log, arm, quats, inner, about, str(folder), progress)
            for name in os.listdir(inner):
                os.rename(inner / name, staged / name)
            inner.rmdir()
            topics = tuple(
                TopicWritten(t.name, t.msgtype, t.frame_id, counts[t.name]) for t in rosbag2.TOPICS
            )
        else:
            table = tables.columns(dict(log.arrays), arm)
            if fmt == "csv":
                tables.write_csv(table, staged / "run.csv")
            else:
                tables.write_parquet(table, staged / "run.parquet", about)
            cols = tuple(c.name for c in table)
        done = Exported(
            format=fmt,
            path=out,
            run=folder,
            scenario=log.scenario_name,
            status="ok" if log.ok else "failed",
            ticks=len(stamps),
            start_ns=int(stamps[0]),
            end_ns=int(stamps[-1]),
            files=names,
            topics=topics,
            columns=cols,
        )
        (staged / RECORD).write_text(dumps(done.record(), indent=1) + "\n", encoding="utf-8")
    return done
