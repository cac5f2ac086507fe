"""Terminal tables of a run's summary: numbers to four significant figures with the unit their
key names, no Python reprs (``None`` is a dash, numpy scalars are numbers), and a list of
records (a run's force segments) as a table of its own."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from numbers import Integral, Real
from typing import Any

import numpy as np
from rich.markup import escape
from rich.table import Table

from ddarm.core.units import split_unit, unit_of


def number(v: float) -> str:
    """A number to four significant figures (an integral value as an integer)."""
    f = float(v)
    if not math.isfinite(f):
        return str(f)
    if f == int(f) and abs(f) < 1e6:
        return str(int(f))
    return f"{f:.4g}"


def text(key: str, v: Any) -> str:
    """``v`` as a cell: numbers with the key's unit, lists of numbers in brackets, ``None`` as
    a dash, booleans as yes / no."""
    if v is None:
        return "–"
    if isinstance(v, bool | np.bool_):
        return "yes" if v else "no"
    unit = unit_of(key)
    if isinstance(v, Integral):
        return f"{int(v)} {unit}".rstrip()
    if isinstance(v, Real):
        return f"{number(float(v))} {unit}".rstrip()
    if (
        isinstance(v, Sequence)
        and not isinstance(v, str)
        and all(isinstance(x, Real) and not isinstance(x, bool) for x in v)
    ):
        return f"[{', '.join(number(float(x)) for x in v)}] {unit}".rstrip()
    return str(v)


def records(title: str, rows: Sequence[Mapping[str, Any]], numbered: bool = True) -> Table:
    """A list of records (a run's segments) as a table: one row per key (its unit beside
    its name), one column per record, numbered, so that a few records fit a terminal's width;
    ``numbered=False``: one table of values (a run's sliding metrics), its column unheaded."""
    keys = list(dict.fromkeys(k for r in rows for k in r))
    t = Table(title=title, title_justify="left", show_header=numbered)
    t.add_column("", no_wrap=True)
    for n in range(1, len(rows) + 1):
        t.add_column(f"{n}", justify="right", no_wrap=True)
    for k in keys:
        name, unit = split_unit(k)
        t.add_row(escape(name + (f" ({unit})" if unit else "")),
                  *(escape(_bare(k, r.get(k))) for r in rows))  # fmt: skip
    return t


def _bare(key: str, v: Any) -> str:
    """A cell whose unit is in its column's header."""
    cell = text(key, v)
    unit = unit_of(key)
    return cell[: -len(unit)].rstrip() if unit and cell.endswith(unit) else cell


def is_records(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(r, Mapping) for r in v)
