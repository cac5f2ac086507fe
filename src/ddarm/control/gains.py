"""Validation helpers shared by the gains dataclasses."""

from __future__ import annotations

import math


def check_range(name: str, value: float, lo: float, hi: float) -> None:
    """Raise ValueError unless ``lo <= value <= hi`` and finite."""
    if not math.isfinite(value) or not lo <= value <= hi:
        raise ValueError(f"{name} must be in [{lo}, {hi}], got {value}")


def check_positive(name: str, value: float, hi: float = math.inf) -> None:
    """Raise ValueError unless ``0 < value <= hi`` and finite."""
    if not math.isfinite(value) or not 0.0 < value <= hi:
        raise ValueError(f"{name} must be > 0 and <= {hi}, got {value}")
