"""The matplotlib backend of ddarm's figures: Agg (files, no display needed, safe in worker
processes), except inside an IPython kernel, where a notebook shows figures inline and ddarm
must not take that away from it."""

from __future__ import annotations

import sys

import matplotlib


def headless() -> None:
    """Select Agg, unless a notebook's kernel is running (its inline backend stays)."""
    if "ipykernel" not in sys.modules:
        matplotlib.use("Agg")


headless()  # on import: the viz modules import this before pyplot
