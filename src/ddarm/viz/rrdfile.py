"""What a ``.rrd`` file holds, read before a viewer is given it: a whole rerun recording, one cut
short (a run killed while writing it: no end-of-stream footer, but readable up to its last
whole message), or something that is not a recording at all (empty, another file's bytes,
overwritten or corrupted), which is bad input naming the file.

rerun's own reader (:class:`rerun.chunk.RrdReader`) decodes every message, so a damaged one
is found here rather than in the viewer.
"""

from __future__ import annotations

import os
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ddarm.errors import InputError

#: A rerun recording's first bytes (its stream header).
RRD_MAGIC = b"RRF2"


@dataclass(frozen=True)
class RecordingCheck:
    """A readable recording: how many chunks it holds, whether it ends with rerun's footer
    (``whole``), and the last time on its ``sim_time`` timeline [s] (None without one)."""

    path: Path
    chunks: int
    whole: bool
    last_time_s: float | None

    def warning(self) -> str | None:
        """What to tell a user of a recording cut short; None for a whole one."""
        if self.whole:
            return None
        until = (
            f", up to t = {self.last_time_s:.4g} s of the run"
            if self.last_time_s is not None
            else ""
        )
        return (
            f"{self.path}: the recording is cut short (no end-of-recording footer: the run "
            f"was killed while writing it?); its {self.chunks} whole chunks are shown{until}"
        )


def _rerun_chunk() -> Any:
    """rerun's chunk reader, imported with rerun's own log quiet (its warning of a cut file
    is said once, by ddarm) unless the user set ``RUST_LOG``; rerun reads it at import."""
    if "rerun_bindings" in sys.modules or "RUST_LOG" in os.environ:
        import rerun.chunk

        return rerun.chunk
    os.environ["RUST_LOG"] = "error"
    try:
        import rerun.chunk
    finally:
        del os.environ["RUST_LOG"]  # not passed on to a viewer started afterwards
    return rerun.chunk


def _has_footer(path: Path, caught: list[warnings.WarningMessage]) -> bool:
    try:
        from rerun_bindings import check_for_rrd_footer
    except ImportError:  # another rerun: its reader warns of a file without a footer
        return not caught
    return bool(check_for_rrd_footer(str(path)))


def check_recording(path: str | os.PathLike[str]) -> RecordingCheck:
    """Read the recording in ``path`` through and say what it holds (:class:`RecordingCheck`);
    bad input naming the file when it is not one: missing, empty, not starting with rerun's
    header, holding no recording, or a message that does not decode."""
    p = Path(path)
    try:
        with p.open("rb") as fh:
            head = fh.read(len(RRD_MAGIC))
    except OSError as exc:
        raise InputError(f"{p}: cannot read the recording ({exc.strerror})") from None
    if not head:
        raise InputError(f"{p}: not a rerun recording: the file is empty")
    if head != RRD_MAGIC:
        raise InputError(
            f"{p}: not a rerun recording: it starts with {head!r}, not rerun's {RRD_MAGIC!r} "
            "(write one with ddarm run --rrd)"
        )
    chunk = _rerun_chunk()
    chunks, last = 0, None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            reader = chunk.RrdReader(p)
            if not reader.recordings():
                raise InputError(
                    f"{p}: not a rerun recording: it holds no recorded data (cut short before "
                    "its first whole message?)"
                )
            for c in reader.stream():
                chunks += 1
                if "sim_time" in c.timeline_names:
                    t = _last_time_s(c)
                    last = t if last is None or (t is not None and t > last) else last
        except RuntimeError as exc:
            said = str(exc).split("\n")[0].removeprefix(f"Failed to read RRD file at {p}: ")
            raise InputError(
                f"{p}: a rerun recording that cannot be read (cut short, overwritten or "
                f"corrupted?): {said}"
            ) from None
    return RecordingCheck(p, chunks, _has_footer(p, caught), last)


def _last_time_s(c: Any) -> float | None:
    """The largest ``sim_time`` of a chunk [s] (rerun stores it as a duration in ns)."""
    import pyarrow.compute as pc

    batch = c.to_record_batch()
    col = batch.column(batch.schema.get_field_index("sim_time"))
    ns = pc.max(col.cast("int64")).as_py()
    return None if ns is None else ns / 1e9
