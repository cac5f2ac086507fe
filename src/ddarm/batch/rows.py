"""A sweep's rows and its results file: one JSON line per point (:class:`Row`, the schema
``--resume`` reads back), appended as each point finishes, so a killed sweep keeps them."""

from __future__ import annotations

import hashlib
import json
import math
import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, model_validator

from ddarm.core.jsonsafe import dumps
from ddarm.errors import InputError
from ddarm.results import outputs


#: The metrics each sweep row carries (all of a run's metrics but the per-segment table); a
#: table of metrics (metrics.perception, metrics.sliding) gives its numbers as TABLE.KEY
#: columns (perception.min_clearance_m), its words (perception.estimator) left to the summary.
def row_of(point: dict[str, Any], summary: dict[str, Any]) -> dict[str, Any]:
    m = dict(summary["metrics"])
    segments = m.pop("segments", [])
    for name in [k for k, v in m.items() if isinstance(v, dict)]:
        table = m.pop(name)
        m.update({
            f"{name}.{k}": v for k, v in table.items()
            if v is None or (isinstance(v, int | float) and not isinstance(v, bool))
        })  # fmt: skip
    row = {**point, "status": summary["status"], "law": summary["law"].get("spec"), **m}
    if summary.get("tool_messages"):  # MuJoCo's warnings at this point, one line
        row["tool_messages"] = summary["tool_messages"]
    for i, s in enumerate(segments):
        row[f"seg{i}_rms_error_N"] = s["rms_error_N"]
        row[f"seg{i}_steady_error_N"] = s["steady_error_N"]
    return row


#: The error_kind of a point whose run went unstable (MuJoCo's bad state, a non-finite
#: torque): a sweep's answer, not its failure (exit 3 only under --require-stable).
UNSTABLE = "unstable"


def failures(rows: list[dict[str, Any]]) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """The rows of points that failed (not ``ok``), split into those whose run went unstable
    and the others (a law that raised, a worker that died): (unstable, failed)."""
    bad = [r for r in rows if r.get("status") != "ok"]
    unstable = [r for r in bad if r.get("error_kind") == UNSTABLE]
    return unstable, [r for r in bad if r.get("error_kind") != UNSTABLE]


#: A point whose worker process dies is retried once, alone in a fresh worker; a second death
#: marks it failed.
ATTEMPTS = 2


class Row(BaseModel):
    """A row of a results file as ``--resume`` takes it back: its point's values (any type,
    matched against the grid's), its status and stability, its error (a text, or none), and every
    other key, a metric, a finite number or null (``ticks``, ``contact_losses`` and
    ``torque_clamp_ticks`` whole numbers). The grid's keys come in the validation context
    (``point_keys``)."""

    model_config = ConfigDict(extra="allow", strict=True, allow_inf_nan=False)

    scenario_hash: str = Field(pattern=r"^[0-9a-f]{64}$")
    status: Literal["ok", "failed"]
    stable: bool
    law: str | None = None
    error: str | None = None
    error_kind: str | None = None
    tool_messages: list[str] = Field(default_factory=list)
    ticks: int | None = Field(default=None, ge=0)
    contact_losses: int | None = Field(default=None, ge=0)
    torque_clamp_ticks: int | None = Field(default=None, ge=0)

    @model_validator(mode="after")
    def _metrics_are_numbers(self, info: ValidationInfo) -> Row:
        if self.status == "ok" and self.ticks is None:
            raise ValueError("ticks: a finished point's row counts its ticks (missing)")
        points = set((info.context or {}).get("point_keys", ()))
        for k, v in (self.model_extra or {}).items():
            if k in points or v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ValueError(f"{k}: a metric is a finite number or null, got {v!r:.40}")
        return self


@dataclass(frozen=True)
class ReadBack:
    """A results file read back: its valid rows, and the lines dropped, (line number, why)."""

    rows: list[dict[str, Any]]
    dropped: list[tuple[int, str]]

    def said(self, path: Path) -> str | None:
        """The one line that tells of the rows dropped; None if none was."""
        if not self.dropped:
            return None
        why = "; ".join(f"line {n}: {w}" for n, w in self.dropped[:3])
        more = f"; and {len(self.dropped) - 3} more" if len(self.dropped) > 3 else ""
        n = len(self.dropped)
        return (
            f"{path}: {n} row{'s' * (n != 1)} dropped ({why}{more}); a point without a row "
            "runs again"
        )


class Results:
    """A sweep's results file, JSON Lines: one row per finished point, appended and flushed to
    disk as it finishes, so that a killed sweep keeps every row it finished (a row cut by the
    kill is the last line, and is dropped when the file is read). Each row carries its
    point's ``scenario_hash``: ``--resume`` takes a row only for the identical run, and only a
    row that is one (:class:`Row`)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._fh: Any = None

    def read(self) -> list[dict[str, Any]]:
        """The whole, valid rows of the file (none if there is no file)."""
        return self.read_back().rows

    def read_back(self, point_keys: Sequence[str] = ()) -> ReadBack:
        """The file's valid rows (:class:`Row`; ``point_keys``: the grid's keys, whatever
        their values) and the lines dropped with why: not JSON (the last one: cut by a
        kill), not a row, or a row that fails the schema."""
        if not self.path.is_file():
            return ReadBack([], [])
        rows: list[dict[str, Any]] = []
        dropped: list[tuple[int, str]] = []
        try:
            data = self.path.read_bytes()
        except OSError as exc:
            raise InputError(f"{self.path}: cannot read the results ({exc.strerror})") from None
        lines = data.split(b"\n")
        for n, raw in enumerate(lines, 1):
            if not raw.strip():
                continue
            try:
                row = json.loads(raw.decode("utf-8"))
            except (ValueError, RecursionError):
                last = n == len(lines)  # no newline after it: the row a kill cut
                dropped.append((n, "cut short (by a kill)" if last else "not JSON"))
                continue
            if not isinstance(row, dict):
                dropped.append((n, f"not a row (a JSON {type(row).__name__})"))
                continue
            try:
                Row.model_validate(row, context={"point_keys": list(point_keys)})
            except ValidationError as exc:
                e = exc.errors()[0]
                key = ".".join(str(x) for x in e["loc"])
                got = e.get("input")
                shown = "" if isinstance(got, dict | list) else f" (got {got!r:.40})"
                msg = e["msg"].removeprefix("Value error, ")
                dropped.append((n, f"{key}: {msg}{shown}" if key else msg))
                continue
            rows.append(row)
        return ReadBack(rows, dropped)

    def open(self, fresh: bool) -> None:
        """Start the file (``fresh``) or append to it."""
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if not fresh and self.path.is_file():
                with open(self.path, "rb+") as fh:  # a row cut by a kill: end it
                    fh.seek(0, os.SEEK_END)
                    if fh.tell():
                        fh.seek(-1, os.SEEK_END)
                        if fh.read(1) != b"\n":
                            fh.write(b"\n")
            # kept open across appends, closed by close()
            self._fh = open(self.path, "w" if fresh else "a", encoding="utf-8")  # noqa: SIM115
            outputs.own_file(self.path)  # ddarm's to append to, and to start again
        except OSError as exc:
            raise InputError(
                f"{self.path}: cannot write the results there ({exc.strerror})"
            ) from None

    def append(self, row: dict[str, Any]) -> None:
        fh = self._fh
        fh.write(dumps({k: v for k, v in row.items() if k != "_trace"}) + "\n")
        fh.flush()
        os.fsync(fh.fileno())

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None


def point_key(point: dict[str, Any], scenario_hash: str) -> str:
    return dumps({"point": point, "scenario_hash": scenario_hash}, sort_keys=True)


def failed_row(point: dict[str, Any], scenario_hash: str, why: str) -> dict[str, Any]:
    return {**point, "status": "failed", "error": why, "scenario_hash": scenario_hash,
            "stable": False}  # fmt: skip


def results_name(prefix: str, scenario: str, grids: list[tuple[str, list[Any]]],
                 overrides: list[str]) -> str:  # fmt: skip
    """A results file's default name, ``<prefix>-<8 hex>.jsonl``: the digest of the sweep
    (scenario, grids, overrides) and of the scenario as it resolves now, so that two
    different sweeps never share a file, the same sweep finds its own again (``--resume``),
    and a scenario file or a ddarm that changed since starts a file of its own instead of
    meeting rows it cannot take."""

    from ddarm.scenario import load_scenario  # lazy: defers mujoco, numba, pinocchio

    with warnings.catch_warnings():  # said once, where the sweep loads it
        warnings.simplefilter("ignore")
        resolved = load_scenario(scenario, overrides).hash()
    sweep_ = {"scenario": scenario, "grids": grids, "overrides": overrides, "resolved": resolved}
    digest = hashlib.sha256(dumps(sweep_).encode()).hexdigest()[:8]
    return f"{prefix}-{digest}.jsonl"
