"""Strict JSON for every ``--json`` output and ``summary.json``: NaN and ±inf become null
(JSON has no such numbers), numpy scalars and arrays become plain numbers and lists."""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

import numpy as np


def jsonable(value: Any) -> Any:
    """``value`` with non-finite floats as None and numpy types as Python ones."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value: Any, **kwargs: Any) -> str:
    """``json.dumps`` of :func:`jsonable` ``value``, refusing NaN."""
    return json.dumps(jsonable(value), allow_nan=False, **kwargs)


def canonical_hash(scenario: dict[str, Any]) -> str:
    """SHA-256 of a resolved scenario's canonical JSON. The law's ``spec`` is left out (it may
    hold this machine's path to the law file; the source's SHA-256 identifies the code)."""

    def strip(node: Any) -> Any:
        if isinstance(node, dict):
            return {k: strip(v) for k, v in node.items() if k != "spec"}
        if isinstance(node, list):
            return [strip(v) for v in node]
        return node

    d = dict(scenario)
    d["controller"] = strip(d.get("controller", {}))
    text = json.dumps(d, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()
