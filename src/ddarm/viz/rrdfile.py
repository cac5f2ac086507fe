"""What a ``.rrd`` file holds, read before a viewer is given it: a whole rerun recording, one cut
short (a run killed while writing it: no end-of-stream footer, but readable up to its last
whole message), or something that is not a recording at all (empty, another file's bytes,
overwritten or corrupted), which is bad input naming the file.

rerun's own reader (:class:`rerun.chunk.RrdReader`) decodes every message, so a damaged one
is found here rather than in the viewer. It reads in a child process: on some damaged files it
aborts the process it runs in.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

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


#: The reading itself, run in a child process of its own: rerun's reader aborts the whole
#: process on some damaged files (a Rust panic in its decoding thread, e.g. one flipped bit in
#: an Arrow schema), which no ``except`` catches. It prints, per file, one JSON line: the chunk
#: count, the last ``sim_time`` [ns], the footer, or rerun's error.
READER = r"""
import json, sys, warnings

from rerun.chunk import RrdReader

try:
    from rerun_bindings import check_for_rrd_footer
except ImportError:  # another rerun: its reader warns of a file without a footer
    check_for_rrd_footer = None
for path in sys.argv[1:]:
    out = {"chunks": 0, "last_ns": None, "recordings": 0}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            reader = RrdReader(path)
            out["recordings"] = len(reader.recordings())
            for chunk in reader.stream() if out["recordings"] else ():
                out["chunks"] += 1
                if "sim_time" in chunk.timeline_names:
                    import pyarrow.compute as pc

                    batch = chunk.to_record_batch()
                    col = batch.column(batch.schema.get_field_index("sim_time"))
                    ns = pc.max(col.cast("int64")).as_py()
                    if ns is not None and (out["last_ns"] is None or ns > out["last_ns"]):
                        out["last_ns"] = ns
        except RuntimeError as exc:
            out["error"] = str(exc).split("\n")[0]
    whole = check_for_rrd_footer(path) if check_for_rrd_footer else not caught
    out["whole"] = bool(whole)
    print(json.dumps(out), flush=True)
"""


def check_recording(path: str | os.PathLike[str]) -> RecordingCheck:
    """Read the recording in ``path`` through and say what it holds (:class:`RecordingCheck`);
    bad input naming the file when it is not one: missing, empty, not starting with rerun's
    header, holding no recording, or a message that does not decode."""
    return check_recordings([path])[0]


def check_recordings(paths: list[str | os.PathLike[str]]) -> list[RecordingCheck]:
    """:func:`check_recording` of each file, all read in one child process (:data:`READER`);
    the first that is not a recording is bad input naming it."""
    files = [Path(p) for p in paths]
    for p in files:  # the header here: no child for a file that is not one at all
        try:
            with p.open("rb") as fh:
                head = fh.read(len(RRD_MAGIC))
        except OSError as exc:
            raise InputError(f"{p}: cannot read the recording ({exc.strerror})") from None
        if not head:
            raise InputError(f"{p}: not a rerun recording: the file is empty")
        if head != RRD_MAGIC:
            raise InputError(
                f"{p}: not a rerun recording: it starts with {head!r}, not rerun's "
                f"{RRD_MAGIC!r} (write one with ddarm run --rrd)"
            )
    env = {**os.environ, "RUST_BACKTRACE": "0"}
    env.setdefault("RUST_LOG", "error")  # its warning of a cut file is said once, by ddarm
    done = subprocess.run(
        [sys.executable, "-c", READER, *map(str, files)],
        capture_output=True, text=True, env=env, check=False,
    )  # fmt: skip
    read = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    checks = []
    for p, out in zip(files, read, strict=False):
        if "error" in out:
            why = out["error"].removeprefix(f"Failed to read RRD file at {p}: ")
            raise InputError(
                f"{p}: a rerun recording that cannot be read (cut short, overwritten or "
                f"corrupted?): {why}"
            )
        if not out["recordings"]:
            raise InputError(
                f"{p}: not a rerun recording: it holds no recorded data (cut short before "
                "its first whole message?)"
            )
        last = None if out["last_ns"] is None else out["last_ns"] / 1e9
        checks.append(RecordingCheck(p, out["chunks"], out["whole"], last))
    if len(checks) < len(files):  # the reader died on the next file
        p = files[len(checks)]
        lines = [ln.strip() for ln in done.stderr.splitlines() if ln.strip()]
        at = next((i for i, ln in enumerate(lines) if "panicked at" in ln), None)
        # what a Rust panic says is the line after its "panicked at"; else the last line
        if at is not None and at + 1 < len(lines):
            why = f": {lines[at + 1]}"
        else:
            why = f": {lines[-1]}" if lines else ""
        raise InputError(
            f"{p}: a rerun recording that cannot be read (overwritten or corrupted?): rerun's "
            f"reader crashed on it (exit {done.returncode}){why}"
        )
    return checks
