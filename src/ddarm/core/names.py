"""Names as people read them: in natural order (fig6_2 before fig6_10) and, for a name that is
not there, the nearest ones (the standard library's difflib)."""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable
from typing import Any


def natural_key(name: str) -> list[Any]:
    """Sort key that orders the numbers in a name by value: fig6_2 before fig6_10."""
    return [
        (0, int(p), "") if p.isdigit() else (1, 0, p.lower()) for p in re.split(r"(\d+)", name) if p
    ]


def natural_sorted(names: Iterable[str]) -> list[str]:
    return sorted(names, key=natural_key)


def nearest(name: str, names: Iterable[str], n: int = 3) -> list[str]:
    """Up to ``n`` of ``names`` close to ``name`` (a typo's likely meaning), best first."""
    return difflib.get_close_matches(name, list(names), n=n, cutoff=0.6)
