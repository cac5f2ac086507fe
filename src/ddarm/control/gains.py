"""A law's gains: the :func:`gains` decorator every ``Gains`` class takes, and the range checks
their ``__post_init__`` calls."""

from __future__ import annotations

import dataclasses
import math
from typing import TypeVar, dataclass_transform

from pydantic import ConfigDict

T = TypeVar("T")

#: What a scenario's or preset's ``[gains]`` table is validated with: an unknown key is an error.
GAINS_CONFIG = ConfigDict(extra="forbid")


@dataclass_transform(frozen_default=True)
def gains(cls: type[T]) -> type[T]:
    """Make ``cls`` a law's gains: a frozen dataclass, validated by pydantic against a
    scenario's ``[gains]`` table with unknown keys refused. Ranges are checked in its
    ``__post_init__`` (:func:`check_range`, :func:`check_positive`)::

        @gains
        class MyGains:
            k_fi: float = 15.0

            def __post_init__(self) -> None:
                check_range("k_fi", self.k_fi, 0.0, 1000.0)
    """
    cls.__pydantic_config__ = GAINS_CONFIG  # type: ignore[attr-defined]
    return dataclasses.dataclass(frozen=True)(cls)


def check_range(name: str, value: float, lo: float, hi: float) -> None:
    """Raise ValueError unless ``lo <= value <= hi`` and finite."""
    if not math.isfinite(value) or not lo <= value <= hi:
        raise ValueError(f"{name} must be in [{lo}, {hi}], got {value}")


def check_positive(name: str, value: float, hi: float = math.inf) -> None:
    """Raise ValueError unless ``0 < value <= hi`` and finite."""
    if not math.isfinite(value) or not 0.0 < value <= hi:
        raise ValueError(f"{name} must be > 0 and <= {hi}, got {value}")
