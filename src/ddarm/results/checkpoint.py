"""Checkpoints of a run (issues 13 and 25): its columns, and its recording, written in chunks
while it runs, so that a ``kill -9`` loses at most the chunk in progress.

``ddarm run`` checkpoints a run longer than :data:`MIN_RUN_S` into ``<out>.checkpoint/``
beside its output folder. The chunks grow from :data:`FIRST_CHUNK_S` (a run killed after
2 s simulated keeps at least its first second), doubling up to the lesser of ``--checkpoint-s``
(10 s by default) and a tenth of the run, so that a kill loses at most the lesser of 10 s
simulated and 10 % of the run (:func:`schedule`). The last chunk ends at the run's last tick:
a run killed while writing its outputs is recovered whole.

- ``meta.json``: how the run was invoked (scenario, ``--set`` values, folder), its scenario
  hash, the chunks' boundaries, loop period and output paths; written first;
- ``columns-NNNNN.npz``: the log's columns (:data:`ddarm.results.runlog.ARRAYS`) of chunk N,
  with its first and last tick and the switches and clamp count so far;
- ``recording-NNNNN.rrd``: the rerun recording of the ticks since the last one, written with
  chunk N once they span :data:`RECORDING_MIN_S` (when the run writes a recording), each a
  complete recording of its own under the run's recording id: the viewer merges them
  (``ddarm view <out>.checkpoint``);
- ``lock``: held (``flock``) by the running process, so that ``ddarm recover`` and other runs
  can tell a live run from a killed one.

Every file goes through a temporary sibling and ``os.replace``: each chunk on disk is whole.
The folder is removed once the run's outputs are in place. After a kill,
``ddarm recover <out>.checkpoint`` turns the chunks into the run's output folder: every whole
chunk, those after a missing or damaged one too, with the missing ticks named; it never
deletes the checkpoint unless asked (``--clean``, after a successful recovery).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import re
import zipfile
import zlib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ddarm.errors import InputError, RunFailedError
from ddarm.results import outputs

try:
    import fcntl
except ImportError:  # pragma: no cover - not on Linux or macOS: the writer's pid is checked
    fcntl = None  # type: ignore[assignment]


#: Default longest chunk [s of simulated time] (``--checkpoint-s``).
CHECKPOINT_S = 10.0
#: The first chunk's length [s]: a run killed after twice this keeps at least this.
FIRST_CHUNK_S = 1.0
#: A chunk is at most this fraction of the run.
MAX_CHUNK_FRACTION = 0.1
#: A recording chunk spans at least this [s simulated] (and the last ends at the run's end):
#: a recording costs 0.1-0.25 s to write whatever its length, and only the viewer of a killed
#: run reads them (``recover`` records the run anew from its columns).
RECORDING_MIN_S = 3.0
#: Runs of at most this many seconds simulated are not checkpointed: a tenth of them is a few
#: ticks, and their whole run takes about as long as writing chunks would.
MIN_RUN_S = 1.0
SUFFIX = ".checkpoint"
LOCK = "lock"
RECOVERED = "recovered.json"  # where a recovery went (written by ddarm recover)
FORMAT = 2
_COLUMNS = re.compile(r"^columns-(\d{5})\.npz$")
_RECORDING = re.compile(r"^recording-(\d{5})\.rrd$")
META_ENTRY = "_checkpoint_meta"  # the npz entry holding a chunk's ticks, switches and counts


def folder_for(out_dir: Path) -> Path:
    """The checkpoint folder of the output folder ``out_dir``: ``<out_dir>.checkpoint``."""
    out_dir = Path(out_dir)
    return out_dir.parent / (out_dir.name + SUFFIX)


def schedule(n_ticks: int, rate_hz: float, longest_s: float = CHECKPOINT_S) -> list[int]:
    """The ticks at which a run of ``n_ticks`` at ``rate_hz`` ends its chunks (the last is
    ``n_ticks``): the first after :data:`FIRST_CHUNK_S`, each next twice as long, none longer
    than the lesser of ``longest_s`` and a tenth of the run. Empty where the run is not
    checkpointed (``longest_s`` 0, or a run of at most :data:`MIN_RUN_S`)."""
    if longest_s <= 0 or n_ticks <= round(MIN_RUN_S * rate_hz):
        return []
    cap = max(1, min(round(longest_s * rate_hz), math.floor(MAX_CHUNK_FRACTION * n_ticks)))
    size = max(1, min(round(FIRST_CHUNK_S * rate_hz), cap))
    out, k = [], 0
    while k + size < n_ticks:
        k += size
        out.append(k)
        size = min(2 * size, cap)
    out.append(n_ticks)
    return out


class KilledRunError(RunFailedError):
    """A run killed before its end, recovered from its checkpoint: the ticks of its whole
    chunks are kept, and those missing are named."""

    def __init__(
        self, ticks: int, of: int, period_s: float, missing: Sequence[tuple[int, int]] = ()
    ) -> None:
        self.ticks = ticks
        self.missing = tuple(missing)
        self.sim_time_s = ticks * period_s
        gaps = "; ".join(f"{a}-{b - 1} (t = {a * period_s:.4f}-{b * period_s:.4f} s)"
                         for a, b in self.missing)  # fmt: skip
        super().__init__(
            f"killed before its end; recovered {ticks} of {of} ticks from its checkpoint"
            + (f"; missing ticks {gaps}" if gaps else "")
        )


#: The recording's commanded-force arrow, its default length per newton [m/N]: 20 N is 20 cm.
FORCE_ARROW_M_PER_N = 0.01


@dataclass(frozen=True)
class Invocation:
    """How a run was asked for: enough to resolve its scenario again (``ddarm recover``)."""

    scenario: str
    sets: tuple[str, ...]
    cwd: str
    out_dir: str
    rrd: str | None = None
    force_arrow_m_per_N: float = FORCE_ARROW_M_PER_N
    plots: bool = True


class _InvocationSchema(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    scenario: str
    sets: list[str]
    cwd: str
    out_dir: str
    rrd: str | None = None
    force_arrow_m_per_N: float = Field(FORCE_ARROW_M_PER_N, gt=0, allow_inf_nan=False)
    plots: bool = True


class _MetaSchema(BaseModel):
    """What ``meta.json`` must hold."""

    model_config = ConfigDict(extra="ignore", strict=True)
    format: int
    pid: int
    invocation: _InvocationSchema
    scenario_name: str
    scenario_hash: str
    boundaries: list[int] = Field(min_length=1)
    period_s: float = Field(gt=0, allow_inf_nan=False)
    n_ticks: int = Field(ge=1)


class _ChunkSchema(BaseModel):
    """What a chunk's ``_checkpoint_meta`` entry must hold."""

    model_config = ConfigDict(extra="ignore", strict=True)
    k0: int = Field(ge=0)
    k1: int = Field(ge=1)
    sha256: str
    torque_clamp_ticks: int = Field(ge=0)
    switches: list[dict[str, Any]]
    wall_time_s: float = Field(ge=0, allow_inf_nan=False)


def _error_text(exc: ValidationError) -> str:
    e = exc.errors()[0]
    where = ".".join(str(x) for x in e["loc"])
    return f"{where}: {e['msg']}" + (
        f" (and {len(exc.errors()) - 1} more)" if len(exc.errors()) > 1 else ""
    )


# --- the lock -------------------------------------------------------------------------------


def try_lock(folder: Path) -> int | None:
    """An open, exclusively locked descriptor of ``folder``'s lock file; None where another
    process holds it (a live run)."""
    path = folder / LOCK
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    if fcntl is None:  # pragma: no cover
        return fd
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        return None
    return fd


def unlock(fd: int | None) -> None:
    if fd is not None:
        with contextlib.suppress(OSError):
            os.close(fd)  # closing releases the flock


def live(folder: Path) -> bool:
    """A running process holds ``folder``'s lock (its run is in progress)."""
    folder = Path(folder)
    if not (folder / LOCK).is_file():
        pid = _writer(folder)  # a checkpoint from before the lock: its writer's pid
        return pid is not None and pid != os.getpid() and outputs.process_alive(pid)
    try:
        fd = try_lock(folder)
    except OSError:
        return False
    unlock(fd)
    return fd is None


@contextlib.contextmanager
def locked(folder: Path) -> Iterator[None]:
    """Hold ``folder``'s lock for the block; :class:`InputError` where a live run holds it."""
    folder = Path(folder)
    if fcntl is None and live(folder):  # pragma: no cover
        raise _in_progress(folder)
    try:
        fd = try_lock(folder)
    except OSError as exc:
        raise InputError(f"{folder}: cannot open its lock ({exc.strerror or exc})") from None
    if fd is None:
        raise _in_progress(folder)
    try:
        yield
    finally:
        unlock(fd)


def _in_progress(folder: Path) -> InputError:
    pid = _writer(folder)
    who = f" (process {pid})" if pid is not None else ""
    return InputError(
        f"{folder}: a run in progress{who} is writing this checkpoint; wait for it to end, or "
        "stop it first (it is recovered after a kill)"
    )


# --- writing --------------------------------------------------------------------------------


def remove(folder: Path) -> None:
    """Remove what ddarm wrote in a checkpoint ``folder``, and the folder if that empties it
    (a file a user put there stays)."""
    folder = Path(folder)
    try:
        m = outputs.read_manifest(folder)
    except InputError:
        m = None
    names = set(m.files) if m is not None else set()
    names |= {
        p.name for p in folder.glob("*") if _COLUMNS.match(p.name) or _RECORDING.match(p.name)
    }
    names |= {"meta.json", LOCK, RECOVERED, outputs.MANIFEST}
    for name in names:
        with contextlib.suppress(OSError):
            (folder / name).unlink()
    outputs.sweep_stale(folder)
    with contextlib.suppress(OSError):
        folder.rmdir()


def refuse_stale(out_dir: Path) -> None:
    """:class:`InputError` where ``out_dir``'s checkpoint folder exists: a killed run's chunks
    (recover or remove them first) or a run in progress. Any run into ``out_dir`` checks this,
    with checkpoints or without, so that a later recovery cannot replace a newer result."""
    refuse_taken(folder_for(out_dir))


def refuse_taken(folder: Path) -> None:
    if not folder.exists():
        return
    if live(folder):
        pid = _writer(folder)
        raise InputError(
            f"{folder}: a run in progress{f' (process {pid})' if pid else ''} is writing "
            "there; choose another output folder with --out"
        )
    raise InputError(
        f"{folder}: holds the checkpoint of an earlier run that did not finish; recover it "
        f"(ddarm recover {folder}), then remove it (ddarm recover {folder} --clean)"
    )


def _writer(folder: Path) -> int | None:
    """The process that wrote a checkpoint folder's meta.json, if it says."""
    try:
        pid = json.loads((folder / "meta.json").read_text())["pid"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return pid if isinstance(pid, int) and pid > 0 else None


def columns_digest(columns: dict[str, np.ndarray]) -> str:
    """The SHA-256 of a chunk's columns (names, shapes, types and bytes): damage that the zip
    container does not catch, such as overwritten bytes, is caught by this."""
    h = hashlib.sha256()
    for k in sorted(columns):
        a = np.ascontiguousarray(columns[k])
        h.update(f"{k}:{a.dtype.str}:{a.shape};".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def save_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    with open(path, "wb") as fh:  # a file object: numpy adds no suffix to the tmp name
        np.savez(fh, **arrays)  # type: ignore[arg-type]


# --- reading --------------------------------------------------------------------------------


@dataclass(frozen=True)
class Checkpoint:
    """A checkpoint folder as read back: its ``meta.json``, the columns of every whole chunk
    placed at their ticks (the ticks of missing or damaged chunks filled: NaN, mode -1, no
    contact), the last chunk's switches and counts, its recordings, and what is missing."""

    folder: Path
    meta: dict[str, Any]
    arrays: dict[str, np.ndarray]
    last: dict[str, Any]
    recordings: tuple[Path, ...]
    present: tuple[int, ...] = ()  # the chunks read whole
    damaged: tuple[tuple[int, str], ...] = ()  # (chunk, why) of those on disk but unreadable
    missing: tuple[tuple[int, int], ...] = field(default=())  # tick ranges [k0, k1) not recovered

    @property
    def ticks(self) -> int:
        """The ticks recovered (those of the whole chunks)."""
        return len(self.arrays["t_s"]) - sum(b - a for a, b in self.missing) if self.arrays else 0

    @property
    def span(self) -> int:
        """The ticks the recovered columns span, from tick 0 to the last whole chunk's end."""
        return len(self.arrays["t_s"]) if self.arrays else 0

    @property
    def whole(self) -> bool:
        """Every tick of the run was recovered."""
        return self.arrays != {} and not self.missing and self.span == self.meta["n_ticks"]

    @property
    def invocation(self) -> Invocation:
        inv = self.meta["invocation"]
        return Invocation(**{**inv, "sets": tuple(inv["sets"])})


def read_meta(folder: Path) -> dict[str, Any]:
    """A checkpoint folder's ``meta.json``, checked: :class:`InputError` naming the file and
    what is wrong."""
    folder = Path(folder)
    meta_path = folder / "meta.json"
    if not meta_path.is_file():
        beside = folder.parent / f"{folder.name}.checkpoint"
        found = folder.name and (beside / "meta.json").is_file()
        hint = f"; the run's checkpoint is {beside}" if found else ""
        raise InputError(f"{folder}: not a checkpoint folder (no meta.json){hint}")
    try:
        raw = json.loads(meta_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(f"{meta_path}: cannot read it: {exc}") from None
    if not isinstance(raw, dict):
        raise InputError(f"{meta_path}: expected a JSON object, got {type(raw).__name__}")
    if raw.get("format") != FORMAT:
        raise InputError(
            f"{meta_path}: checkpoint format {raw.get('format')!r}, expected {FORMAT} (written "
            "by another version of ddarm)"
        )
    try:
        meta = _MetaSchema.model_validate(raw)
    except ValidationError as exc:
        raise InputError(f"{meta_path}: {_error_text(exc)}") from None
    b = meta.boundaries
    if any(y <= x for x, y in zip([0, *b], b, strict=False)) or b[-1] != meta.n_ticks:
        raise InputError(
            f"{meta_path}: boundaries: expected increasing ticks ending at n_ticks "
            f"({meta.n_ticks}), got {b[:5]}{' …' if len(b) > 5 else ''}"
        )
    return {**raw, **meta.model_dump()}


def _read_chunk(path: Path, k0: int, k1: int) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """One chunk's columns and its meta; ValueError saying why it cannot be used."""
    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:
            part = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        raise ValueError(f"unreadable ({type(exc).__name__}: {exc})") from None
    if META_ENTRY not in part:
        raise ValueError("no chunk record in it")
    try:
        info = _ChunkSchema.model_validate(json.loads(str(part.pop(META_ENTRY)))).model_dump()
    except (ValueError, ValidationError) as exc:
        raise ValueError(f"its chunk record is damaged ({exc})") from None
    if (info["k0"], info["k1"]) != (k0, k1):
        raise ValueError(f"holds ticks {info['k0']}-{info['k1']}, expected {k0}-{k1}")
    from ddarm.results.runlog import ARRAYS, OPTIONAL_ARRAYS  # lazy: defers mujoco

    absent = sorted(set(ARRAYS) - set(part))
    if absent:
        raise ValueError(f"lacks the columns {', '.join(absent[:4])}")
    kept = [*ARRAYS, *(k for k in OPTIONAL_ARRAYS if k in part)]  # a camera's columns too
    bad = [k for k in kept if part[k].ndim < 1 or len(part[k]) != k1 - k0]
    if bad:
        raise ValueError(f"the column {bad[0]} holds {len(part[bad[0]])} rows, expected {k1 - k0}")
    if columns_digest(part) != info["sha256"]:  # every column the chunk holds (its meta popped)
        raise ValueError("its columns do not match their checksum (bytes overwritten)")
    return {k: part[k] for k in kept}, info


def read(folder: str | os.PathLike[str]) -> Checkpoint:
    """Read a checkpoint folder: every whole chunk, placed at its ticks, including those after
    a missing or damaged one. :class:`InputError` where it is no checkpoint or its
    ``meta.json`` is damaged."""
    folder = Path(folder)
    meta = read_meta(folder)
    ends = meta["boundaries"]
    starts = [0, *ends[:-1]]
    parts: dict[int, dict[str, np.ndarray]] = {}
    infos: dict[int, dict[str, Any]] = {}
    damaged: list[tuple[int, str]] = []
    on_disk = {int(m.group(1)) for p in folder.iterdir() if (m := _COLUMNS.match(p.name))}
    for i in sorted(on_disk):
        if i >= len(ends):
            damaged.append((i, f"beyond the run's {len(ends)} chunks"))
            continue
        try:
            parts[i], infos[i] = _read_chunk(folder / f"columns-{i:05d}.npz", starts[i], ends[i])
        except ValueError as exc:
            damaged.append((i, str(exc)))
    shapes = {}
    if parts:  # every chunk must have the first's columns' shapes beyond the rows
        first = parts[min(parts)]
        shapes = {k: (v.shape[1:], v.dtype) for k, v in first.items()}
        for i in sorted(parts):
            off = [k for k, v in parts[i].items() if (v.shape[1:], v.dtype) != shapes[k]]
            if off:
                damaged.append((i, f"its column {off[0]} has another shape or type"))
                del parts[i], infos[i]
    if not parts:
        return Checkpoint(folder, meta, {}, _empty_last(), (), (), tuple(damaged), ())
    last_i = max(parts)
    span = ends[last_i]
    arrays: dict[str, np.ndarray] = {}
    for k, (tail, dtype) in shapes.items():
        fill: Any = np.nan if dtype.kind == "f" else (-1 if dtype.kind in "iu" else False)
        arrays[k] = np.full((span, *tail), fill, dtype=dtype)
    arrays["t_s"][:] = np.arange(span) * meta["period_s"]  # every tick's time, known or not
    missing: list[tuple[int, int]] = []
    for i in range(last_i + 1):
        if i in parts:
            for k, v in parts[i].items():
                arrays[k][starts[i] : ends[i]] = v
        elif missing and missing[-1][1] == starts[i]:
            missing[-1] = (missing[-1][0], ends[i])
        else:
            missing.append((starts[i], ends[i]))
    recordings = tuple(
        sorted(
            folder / p.name
            for p in folder.iterdir()
            if (m := _RECORDING.match(p.name)) and int(m.group(1)) <= last_i
        )
    )
    return Checkpoint(
        folder, meta, arrays, infos[last_i], recordings, tuple(sorted(parts)), tuple(damaged),
        tuple(missing),
    )  # fmt: skip


def _empty_last() -> dict[str, Any]:
    return {"switches": [], "torque_clamp_ticks": 0, "wall_time_s": 0.0}


def recordings_of(paths: Sequence[Path]) -> list[Path]:
    """The recordings a viewer should open for ``paths``: a checkpoint folder's chunks."""
    out: list[Path] = []
    for p in paths:
        if p.is_dir() and (p / "meta.json").is_file():
            out.extend(read(p).recordings)
        else:
            out.append(p)
    return out
