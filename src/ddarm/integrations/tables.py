"""A run's per-tick arrays as one flat table: CSV (``run.csv``) or Parquet (``run.parquet``).

Each array of ``run.npz`` becomes one column per component, in :data:`~ddarm.results.runlog.
ARRAYS`'s order (a law's telemetry after), named by the array, its unit and its index:

- a per-tick scalar keeps its name, which carries its unit (``t_s``, ``force_meas_N``; ``mode``
  is the mode's code, ``in_contact`` 0 or 1);
- a world or tool vector adds its index, 0, 1, 2 for x, y, z (``force_meas_world_N[2]``);
- a joint array names its unit per joint, read off the arm's model: ``q_rad[0]`` … ``q_m[2]``
  (the DD Arm II's third joint is a slide), ``qd_rad_s[0]``, ``q_meas_rad[0]``,
  ``qd_meas_m_s[2]``, ``tau_Nm[0]`` … ``tau_N[2]``;
- MuJoCo's whole state, whose units are those of each of its joints (arm, sensor slides,
  environment), is ``qpos[i]`` and ``qvel[i]``.

The CSV writes each float as Python's ``repr`` (the shortest text that reads back to the same
float64 bits; ``nan``, ``inf``); the Parquet keeps each column's type (float64, int8, bool)
and gives each field its unit, array and index as field metadata.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ddarm.results.runlog import ARRAYS

if TYPE_CHECKING:
    from ddarm.integrations.run_arm import RunArm

#: The joint arrays: the name's stem and each joint's unit, (revolute, prismatic).
JOINT_UNITS: dict[str, tuple[str, str, str]] = {
    "q": ("q", "rad", "m"),
    "qd": ("qd", "rad_s", "m_s"),
    "q_meas": ("q_meas", "rad", "m"),
    "qd_meas": ("qd_meas", "rad_s", "m_s"),
    "tau_Nm": ("tau", "Nm", "N"),
}
#: The arrays of MuJoCo's whole state (units mixed, one per MuJoCo joint).
MIXED = ("qpos", "qvel")


@dataclass(frozen=True)
class Column:
    """One column of the table: its ``name`` (array, unit, index), the ``array`` of run.npz it
    comes from and the ``index`` in it (None for a per-tick scalar), its ``unit`` as text
    (``"-"`` without one, ``"mixed"`` for MuJoCo's state)."""

    name: str
    array: str
    index: int | None
    unit: str
    values: np.ndarray  # (n,)


def _unit_of(array: str) -> str:
    """The unit :data:`ARRAYS` gives an array (a law's telemetry has none it can state)."""
    return ARRAYS[array][1] if array in ARRAYS else "-"


def columns(arrays: dict[str, np.ndarray], arm: RunArm) -> list[Column]:
    """The table's columns of a run's ``arrays`` (see the module), with the units of ``arm``'s
    joints."""
    order = [k for k in ARRAYS if k in arrays] + sorted(k for k in arrays if k not in ARRAYS)
    out: list[Column] = []
    for name in order:
        a = arrays[name]
        if a.ndim == 1:
            out.append(Column(name, name, None, _unit_of(name), a))
        elif name in JOINT_UNITS:
            stem, revolute, prismatic = JOINT_UNITS[name]
            for i in range(a.shape[1]):
                unit = prismatic if arm.prismatic[i] else revolute
                out.append(Column(f"{stem}_{unit}[{i}]", name, i, unit, a[:, i]))
        else:
            unit = "mixed" if name in MIXED else _unit_of(name)
            out.extend(Column(f"{name}[{i}]", name, i, unit, a[:, i]) for i in range(a.shape[1]))
    return out


def write_csv(cols: list[Column], path: Path) -> None:
    """``cols`` as a CSV file at ``path``: a header row of the column names, then one row per
    tick (floats as ``repr``: exact float64 round trip; integers as integers; booleans 0, 1)."""
    # Python floats and ints (a boolean as 0 or 1): str() of a float is its repr, exact
    as_lists = [(c.values.astype(np.int8) if c.values.dtype == np.bool_ else c.values).tolist()
                for c in cols]  # fmt: skip
    with open(path, "w", encoding="utf-8", newline="") as fh:
        out = csv.writer(fh, lineterminator="\n")
        out.writerow([c.name for c in cols])
        out.writerows(zip(*as_lists, strict=True))


def write_parquet(cols: list[Column], path: Path, about: dict[str, str]) -> None:
    """``cols`` as a Parquet file at ``path``, each column of its own type with its ``unit``,
    ``array`` and ``index`` as field metadata, ``about`` (the run's name, the stamps' epoch)
    as the file's metadata."""
    # lazy: defers pyarrow, for Parquet only
    import pyarrow as pa
    import pyarrow.parquet as pq

    fields = []
    for c in cols:
        meta = {"unit": c.unit, "array": c.array, "index": "" if c.index is None else str(c.index)}
        fields.append(pa.field(c.name, pa.from_numpy_dtype(c.values.dtype), metadata=meta))
    table = pa.Table.from_arrays(
        [pa.array(np.ascontiguousarray(c.values)) for c in cols],
        schema=pa.schema(fields, metadata=about),
    )
    pq.write_table(table, path)
