"""Other tools' messages, collected rather than streamed, and summarized in one line each.

- MuJoCo's warnings (``mju_warning``: "Linesearch objective is not convex", "Nan, Inf or huge
  value in QACC ...") go by default to stderr, one line each, and to ``MUJOCO_LOG.TXT`` in the
  current folder; a failing run can print dozens. :func:`mujoco_messages` takes them for the
  length of a run: counted by kind, with the time MuJoCo gives for a bad state (which the
  unstable-run error then reports exactly), and :meth:`MujocoMessages.summary` says it in one
  line: ``MuJoCo: 55 solver warnings (linesearch not convex)``.
- The rerun viewer's log (its INFO lines, coloured with ANSI escapes even when stderr is not a
  terminal): :class:`ToolLog` reads a child process's output, keeps its lines without the
  escapes, passes on nothing but errors, and :meth:`ToolLog.summary` counts them by level.
"""

from __future__ import annotations

import _thread
import re
import threading
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import IO

import mujoco

_TIME = re.compile(r"Time = ([-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?)")
_BAD_STATE = re.compile(r"Nan, Inf or huge value in (\w+) at DOF (\d+)")
#: MuJoCo's warning texts (as ``mju_warning`` words them) → (kind, short name)
_KNOWN = (
    ("Linesearch objective is not convex", "solver", "linesearch not convex"),
    ("Inertia matrix is too close to singular", "solver", "inertia matrix near singular"),
    ("Constraint buffer full", "solver", "constraint buffer full"),
    ("Contact buffer full", "solver", "contact buffer full"),
    ("Pre-allocated", "memory", "arena full"),
)
_ANSI = re.compile(r"\x1b\[[0-9;?]*[ -/]*[@-~]")


def kind_of(message: str) -> tuple[str, str]:
    """(kind, short name) of a MuJoCo warning: "solver", "unstable-state", "memory" or
    "other"."""
    bad = _BAD_STATE.search(message)
    if bad:
        return "unstable-state", f"bad {bad.group(1)} at DOF {bad.group(2)}"
    for text, kind, short in _KNOWN:
        if text in message:
            return kind, short
    return "other", message.split(". ")[0][:70]


@dataclass(frozen=True)
class BadState:
    """MuJoCo's first unstable-state warning of a run: what went bad, where and when."""

    field: str  # "QACC", "QVEL", "QPOS" or "CTRL"
    dof: int
    time_s: float | None  # MuJoCo's own time ("Time = 0.0013"), where the message gives it


@dataclass
class MujocoMessages:
    """MuJoCo's warnings while a run was collecting them: kept as they came (the callback
    only appends: it runs inside MuJoCo's C code) and read when asked."""

    raw: list[str] = field(default_factory=list)

    @property
    def counts(self) -> Counter[tuple[str, str]]:
        return Counter(kind_of(m) for m in self.raw)

    @property
    def first_bad_state(self) -> BadState | None:
        for m in self.raw:
            bad = _BAD_STATE.search(m)
            if bad:
                t = _TIME.search(m)
                time_s = float(t.group(1)) if t else None
                return BadState(bad.group(1), int(bad.group(2)), time_s)
        return None

    def summary(self) -> str | None:
        """``MuJoCo: 55 solver warnings (linesearch not convex), 1 unstable-state warning
        (bad QACC at DOF 0, first at t = 0.0013 s)``; None when there were none."""
        counts = self.counts
        if not counts:
            return None
        by_kind: dict[str, list[tuple[str, int]]] = {}
        for (kind, short), n in counts.most_common():
            by_kind.setdefault(kind, []).append((short, n))
        bad = self.first_bad_state
        parts = []
        for kind, items in by_kind.items():
            n = sum(c for _, c in items)
            what = ", ".join(s if len(items) == 1 else f"{s} ×{c}" for s, c in items[:3])
            if kind == "unstable-state" and bad is not None and bad.time_s is not None:
                what += f", first at t = {bad.time_s:g} s"
            parts.append(f"{n} {kind} warning{'s' if n != 1 else ''} ({what})")
        return "MuJoCo: " + ", ".join(parts)


_active: list[MujocoMessages] = []
_lock = threading.Lock()


def _handler(message: str) -> None:
    # MuJoCo calls this from its C code: an exception leaving it would abort the process (or
    # come out of mj_step as a FatalError), so nothing leaves it. A Ctrl-C that lands here is
    # handed back to the main thread, to be raised as soon as MuJoCo returns.
    try:
        if _active:
            _active[-1].raw.append(message)
    except KeyboardInterrupt:
        _thread.interrupt_main()
    except BaseException:
        pass


@contextmanager
def mujoco_messages() -> Iterator[MujocoMessages]:
    """Collect MuJoCo's warnings for the length of the ``with``; the handler that was there
    before (MuJoCo's default: print and log to MUJOCO_LOG.TXT) comes back after it."""
    got = MujocoMessages()
    with _lock:
        previous = mujoco.get_mju_user_warning()
        _active.append(got)
        mujoco.set_mju_user_warning(_handler)
    try:
        yield got
    finally:
        with _lock:
            _active.remove(got)
            mujoco.set_mju_user_warning(previous if not _active else _handler)


def first_bad_state() -> BadState | None:
    """MuJoCo's first unstable-state warning in the run collecting now (None if none, or if
    no run is collecting)."""
    return _active[-1].first_bad_state if _active else None


class ToolLog:
    """Another program's output (a child's stderr), read on a thread: its lines kept without
    ANSI escapes, counted by level (INFO, WARN, ERROR ...), only its errors passed on."""

    _LEVEL = re.compile(r"\b(TRACE|DEBUG|INFO|WARN|WARNING|ERROR)\b")

    def __init__(self, name: str, stream: IO[bytes], echo: IO[str] | None = None) -> None:
        self.name = name
        self.lines: list[str] = []
        self.levels: Counter[str] = Counter()
        self._echo = echo
        self._thread = threading.Thread(target=self._read, args=(stream,), daemon=True)
        self._thread.start()

    def _read(self, stream: IO[bytes]) -> None:
        with stream:
            self._lines(stream)

    def _lines(self, stream: IO[bytes]) -> None:
        for raw in iter(stream.readline, b""):
            line = _ANSI.sub("", raw.decode("utf-8", "replace")).rstrip()
            if not line:
                continue
            self.lines.append(line)
            level = self._LEVEL.search(line)
            name = level.group(1).replace("WARNING", "WARN") if level else "other"
            self.levels[name] += 1
            if name == "ERROR" and self._echo is not None:
                self._echo.write(f"{self.name}: {line}\n")
                self._echo.flush()

    def join(self, timeout_s: float = 5.0) -> None:
        self._thread.join(timeout_s)

    def summary(self) -> str | None:
        """``rerun: 4 log lines (3 INFO, 1 WARN)``; None when it said nothing."""
        if not self.lines:
            return None
        counts = ", ".join(f"{n} {lvl}" for lvl, n in self.levels.most_common())
        n = len(self.lines)
        return f"{self.name}: {n} log line{'s' if n != 1 else ''} ({counts})"
