"""A run's log and its file format: the arrays of ``run.npz`` (:data:`ARRAYS`), the
:class:`RunLog` (arrays, metrics, provenance) and ``summary.json``, written and read back
with every field checked."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ddarm.core.jsonsafe import dumps
from ddarm.errors import InputError, RunFailedError
from ddarm.results import outputs
from ddarm.results.outputs import check_complete
from ddarm.results.provenance import git_commit, versions
from ddarm.scenario.schema import direction_vector

if TYPE_CHECKING:
    pass


#: Every array of run.npz: (shape, unit, frame, meaning). n is the number of ticks. A law
#: with telemetry (Controller.telemetry) adds its own (n,) columns, law_NAME.
ARRAYS: dict[str, tuple[str, str, str, str]] = {
    "t_s": ("(n,)", "s", "-", "tick time"),
    "q": (
        "(n, joints)",
        "rad, rad, m, rad, rad, rad",
        "joint",
        "true arm joint positions j1-j6 (the Panda: j1-j7, rad)",
    ),
    "qd": ("(n, joints)", "rad/s or m/s", "joint", "true arm joint velocities"),
    "qpos": ("(n, nq)", "mixed", "MuJoCo", "full MuJoCo qpos (arm, sensor slides, environment)"),
    "qvel": ("(n, nv)", "mixed", "MuJoCo", "full MuJoCo qvel"),
    "q_meas": ("(n, joints)", "rad / m", "joint", "resolver readings the controller saw"),
    "qd_meas": (
        "(n, joints)",
        "rad/s or m/s",
        "joint",
        "averaged velocities the controller saw (eq. 6.11)",
    ),
    "sensor_deflection_m": ("(n, 3)", "m", "tool", "deflection of the sensor slides"),
    "force_meas_world_N": (
        "(n, 3)",
        "N",
        "world",
        "measured force, tool on environment, weight-compensated",
    ),
    "force_true_world_N": (
        "(n, 3)",
        "N",
        "world",
        "k_s × deflection in the true tool frame at the tick: no noise, sampling, resolver error",
    ),
    "force_meas_N": (
        "(n,)",
        "N",
        "along force direction",
        "measured force along the reference direction",
    ),
    "force_true_N": (
        "(n,)",
        "N",
        "along force direction",
        "true force along the reference direction",
    ),
    "force_ref_N": ("(n,)", "N", "along force direction", "reference force magnitude"),
    "force_age_s": ("(n,)", "s", "-", "age of the held force sample (< 1/400 s)"),
    "force_cmd_world_N": ("(n, 3)", "N", "world", "Cartesian force the controller commanded"),
    "tau_Nm": ("(n, joints)", "N·m or N", "joint", "torques sent to the motors, after clamping"),
    "x_tool_world_m": ("(n, 3)", "m", "world", "true tool-tip position"),
    "xd_tool_world_m_s": ("(n, 3)", "m/s", "world", "true tool-tip velocity"),
    "x_tool_meas_world_m": ("(n, 3)", "m", "world", "tool-tip position the controller computed"),
    "xd_tool_meas_world_m_s": (
        "(n, 3)",
        "m/s",
        "world",
        "tool-tip velocity the controller computed",
    ),
    "x_ref_world_m": ("(n, 3)", "m", "world", "reference tool position"),
    "mode": ("(n,)", "-", "-", "controller mode: 0 position, 1 impact, 2 blend, 3 force"),
    "in_contact": ("(n,)", "bool", "-", "the tool tip touches the environment (MuJoCo contact)"),
}

#: The arrays only some runs write, in the same form: a run with a camera (``[perception]``)
#: logs each watched obstacle's centre as the law saw it and as it was (NaN on a planar
#: obstacle's z).
OPTIONAL_ARRAYS: dict[str, tuple[str, str, str, str]] = {
    "obstacle_centre_est_world_m": (
        "(n, obstacles, 3)",
        "m",
        "world",
        "each moving obstacle's centre as the potential field read it (the camera's estimate)",
    ),
    "obstacle_centre_true_world_m": (
        "(n, obstacles, 3)",
        "m",
        "world",
        "each moving obstacle's true centre",
    ),
}


@dataclass(frozen=True)
class RunLog:
    """A run's arrays (read-only), metrics and identity. ``error`` is set for a failed run."""

    arrays: dict[str, np.ndarray]
    metrics: dict[str, Any]
    sim_time_s: float
    wall_time_s: float
    error: RunFailedError | None
    scenario: dict[str, Any]
    scenario_name: str
    scenario_source: str
    scenario_hash: str
    seed: int
    switches: list[dict[str, Any]] = field(default_factory=list)
    sensor_model: str = "dd_arm"
    environment: dict[str, Any] = field(default_factory=dict)
    #: the versions and ddarm commit the run was made with (those of this process by default;
    #: a loaded run keeps its own)
    versions: dict[str, str] = field(default_factory=lambda: versions())
    git_commit: str | None = field(default_factory=lambda: git_commit())
    #: other tools' messages during the run, one line each (ddarm.core.toollogs): "MuJoCo: 55
    #: solver warnings (linesearch not convex)"
    tool_messages: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        return self.error is None

    def summary(self) -> dict[str, Any]:
        """The content of ``summary.json``."""
        return {
            "scenario": self.scenario_name,
            "source": self.scenario_source,
            "scenario_hash": self.scenario_hash,
            "seed": self.seed,
            "law": {
                k: v
                for k, v in self.scenario.get("controller", {}).items()
                if k in ("preset", "law", "spec", "class", "source_sha256")
            },
            "sensor_model": self.sensor_model,
            "environment": self.environment,
            "status": "ok" if self.ok else "failed",
            "error": None if self.ok else str(self.error),
            "duration_s": self.scenario["duration_s"],
            "sim_time_s": self.sim_time_s,
            "wall_time_s": self.wall_time_s,
            "real_time_factor": self.sim_time_s / self.wall_time_s
            if self.wall_time_s > 0
            else None,
            "loop_rate_hz": self.scenario["loop"]["rate_hz"],
            "physics_timestep_s": self.scenario["plant"]["timestep_s"],
            "metrics": self.metrics,
            "switches": self.switches,
            "tool_messages": list(self.tool_messages),
            "versions": self.versions,
            "git_commit": self.git_commit,
            "resolved_scenario": self.scenario,
        }

    def save(self, out_dir: str | os.PathLike[str], force: bool = False) -> dict[str, Path]:
        """Write ``run.npz`` and ``summary.json`` as the folder ``out_dir``, whole or not at
        all (:mod:`ddarm.results.outputs`: ddarm's earlier files there are replaced in one step,
        anything else is left; a folder of someone else's files is refused unless
        ``force``); return their paths. A failed run never replaces a complete result: it
        goes beside it, as ``NAME.failed`` (the paths say where)."""

        final = Path(out_dir)
        outputs.claim(final, force, outputs.RUN_FILES)
        if self.error is not None and outputs.holds_complete_result(final):
            final = outputs.failed_folder(final, force)
        with outputs.output_folder(final, force, names=outputs.RUN_FILES) as staged:
            self.write_into(staged)
        return {"npz": final / "run.npz", "summary": final / "summary.json"}

    def write_into(self, folder: str | os.PathLike[str]) -> dict[str, Path]:
        """Write ``run.npz`` and ``summary.json`` into an existing ``folder`` as they are (the
        command line's staging folder); return their paths."""
        out = Path(folder)
        npz = out / "run.npz"
        np.savez_compressed(npz, **self.arrays)  # type: ignore[arg-type]
        js = out / "summary.json"
        js.write_text(dumps(self.summary(), indent=2) + "\n")
        return {"npz": npz, "summary": js}

    @classmethod
    def load(cls, folder: str | os.PathLike[str]) -> RunLog:
        """Read a run saved by :meth:`save`: a folder holding ``run.npz`` and
        ``summary.json`` (or the path of its ``run.npz``). A failed run's error comes back
        as a :class:`~ddarm.errors.RunFailedError` with its message. A file that is not what
        :meth:`save` writes (cut short, overwritten, a key missing or of the wrong type) is
        bad input naming the file and what is wrong (:func:`read_summary`,
        :func:`read_arrays`)."""
        p = Path(folder)
        d = p.parent if p.is_file() else p
        npz, js = d / "run.npz", d / "summary.json"
        missing = [x.name for x in (npz, js) if not x.is_file()]
        if missing:
            raise InputError(f"{d}: not a saved run (no {' or '.join(missing)})")

        check_complete(d)  # not a folder ddarm was stopped while writing (a mix of two runs)
        summary = read_summary(js)
        arrays = read_arrays(npz)
        error = RunFailedError(summary["error"]) if summary["status"] == "failed" else None
        return cls(
            arrays=arrays,
            metrics=summary["metrics"],
            sim_time_s=summary["sim_time_s"],
            wall_time_s=summary["wall_time_s"],
            error=error,
            scenario=summary["resolved_scenario"],
            scenario_name=summary["scenario"],
            scenario_source=summary["source"],
            scenario_hash=summary["scenario_hash"],
            seed=summary["seed"],
            switches=summary.get("switches", []),
            sensor_model=summary.get("sensor_model", "dd_arm"),
            environment=summary.get("environment", {}),
            versions=summary.get("versions", {}),
            tool_messages=tuple(summary.get("tool_messages", ())),
            git_commit=summary.get("git_commit"),
        )


class _Open(BaseModel):
    """A table of summary.json of which only some keys are read back: those typed, the
    others kept as they are."""

    model_config = ConfigDict(extra="allow", strict=True, allow_inf_nan=False)


class _Tap(_Open):
    start_s: float
    duration_s: float


class _Force(_Open):
    direction: str | list[float]

    @field_validator("direction")
    @classmethod
    def _known(cls, v: str | list[float]) -> str | list[float]:
        direction_vector(v)  # a world axis or a unit vector
        return v


class _Reference(_Open):
    force: _Force | None = None


class _Loop(_Open):
    rate_hz: float = Field(gt=0)


class _Plant(_Open):
    timestep_s: float = Field(gt=0)


class _Controller(_Open):
    gains: dict[str, Any] | None = None


class _Resolved(_Open):
    """What a saved run's resolved scenario must hold for ddarm to read it back (the
    summary's own keys, identify's tap and force direction, the law's damping)."""

    duration_s: float
    loop: _Loop
    plant: _Plant
    controller: _Controller = Field(default_factory=_Controller)
    reference: _Reference = Field(default_factory=_Reference)
    disturbances: list[_Tap] = Field(default_factory=list)


class _Metrics(_Open):
    ticks: int = Field(ge=0)
    stable: bool


class _Summary(_Open):
    """The keys of ``summary.json`` that :meth:`RunLog.load` reads, with their types."""

    scenario: str
    source: str
    scenario_hash: str
    seed: int
    status: Literal["ok", "failed"]
    error: str | None
    sim_time_s: float
    wall_time_s: float
    metrics: _Metrics
    resolved_scenario: _Resolved
    switches: list[dict[str, Any]] = Field(default_factory=list)
    sensor_model: str = "dd_arm"
    environment: dict[str, Any] = Field(default_factory=dict)
    versions: dict[str, str] = Field(default_factory=dict)
    tool_messages: list[str] = Field(default_factory=list)
    git_commit: str | None = None

    @model_validator(mode="after")
    def _failed_says_why(self) -> _Summary:
        if self.status == "failed" and self.error is None:
            raise ValueError("status is 'failed' but error is null (a failed run says why)")
        return self


def problems_of(exc: ValidationError, most: int = 3) -> str:
    """A pydantic validation error as one line: each problem's key path and message (the
    first ``most`` of them, and how many more)."""
    found = exc.errors()
    said = []
    for e in found[:most]:
        key = ".".join(str(x) for x in e["loc"]) or "(the whole file)"
        got = e.get("input")
        shown = "" if isinstance(got, dict | list) else f" (got {got!r:.40})"
        said.append(f"{key}: {e['msg'].removeprefix('Value error, ')}{shown}")
    more = f"; and {len(found) - most} more" if len(found) > most else ""
    return "; ".join(said) + more


def read_summary(path: Path) -> dict[str, Any]:
    """A saved run's ``summary.json`` as written, checked to hold what :meth:`RunLog.load` and
    the commands reading a run use (:class:`_Summary`): bad input naming the file and the key
    otherwise (not UTF-8, not JSON, cut short, a key missing or of the wrong type)."""

    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"{path}: not a run's summary: not UTF-8 text ({exc.reason} at byte {exc.start})"
        ) from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read it ({exc.strerror})") from None
    if not text.strip():
        raise InputError(f"{path}: not a run's summary: the file is empty")
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise InputError(
            f"{path}: not a run's summary: not valid JSON ({exc}; cut short or overwritten?)"
        ) from None
    except RecursionError:
        raise InputError(f"{path}: not a run's summary: nested too deeply") from None
    try:
        _Summary.model_validate(data)
    except ValidationError as exc:
        raise InputError(f"{path}: not a run's summary: {problems_of(exc)}") from None
    return dict(data)


def read_arrays(path: Path) -> dict[str, np.ndarray]:
    """A saved run's ``run.npz``, its arrays read-only, checked to be what a run writes: every
    array of :data:`ARRAYS`, numbers (or booleans), one row per tick (``t_s``'s), the shapes
    the table gives; bad input naming the file and the array otherwise (cut short,
    overwritten, a member missing, no zip file at all)."""
    if path.stat().st_size == 0:
        raise InputError(f"{path}: not a run's arrays: the file is empty")
    arrays: dict[str, Any] = {}
    try:
        with open(path, "rb") as fh:  # closed here, whatever numpy meets in it
            z = np.load(fh, allow_pickle=False)
            if not isinstance(z, np.lib.npyio.NpzFile):
                raise InputError(f"{path}: not a run's arrays: one array, not an .npz archive")
            with z:
                for k in z.files:
                    arrays[k] = z[k]
    except InputError:
        raise
    except Exception as exc:  # numpy's and zipfile's decoders raise a dozen kinds on damaged
        # bytes (a bad CRC, a cut stream, a header that is not one, a compression method or a
        # flag that is not there): only the file is read in this block
        what = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
        raise InputError(
            f"{path}: not a whole run's arrays (cut short or overwritten?): {what}"
        ) from None
    missing = [k for k in ARRAYS if k not in arrays]
    if missing:
        raise InputError(
            f"{path}: not a whole run's arrays: missing "
            f"{', '.join(missing[:5])}"
            + (f" and {len(missing) - 5} more" if len(missing) > 5 else "")
        )
    t = arrays["t_s"]
    if t.ndim != 1:
        raise InputError(f"{path}: t_s: expected one time per tick, (n,), got shape {t.shape}")
    n = len(t)
    joints: tuple[str, int] | None = None
    for k, a in arrays.items():
        if not isinstance(a, np.ndarray):
            raise InputError(f"{path}: {k}: not an array (a member that is not .npy data)")
        if a.dtype.kind not in "biuf":
            raise InputError(f"{path}: {k}: expected numbers, got an array of {a.dtype}")
        known = ARRAYS.get(k) or OPTIONAL_ARRAYS.get(k)
        shape = known[0] if known else "(n,)"  # a law's telemetry: one per tick
        cols = shape.removeprefix("(n").removesuffix(")").lstrip(", ")
        ndim = 1 + len(cols.split(", ")) if cols else 1
        if a.ndim != ndim or a.shape[0] != n or (cols.endswith("3") and a.shape[-1] != 3):
            raise InputError(
                f"{path}: {k}: expected shape {shape.replace('n', str(n), 1)} "
                f"(one row per tick of t_s), got {a.shape}"
            )
        if cols == "joints":
            if joints is not None and a.shape[1] != joints[1]:
                raise InputError(
                    f"{path}: {k}: {a.shape[1]} joints, but {joints[0]} has {joints[1]}"
                )
            joints = (k, a.shape[1])
        a.flags.writeable = False
    return arrays
