"""Overrides of a scenario's keys: ``--set KEY=VALUE`` texts (VALUE read as TOML) or a dict of
dotted keys, applied to the file's tables; and the deep merge of tables (a preset's gains
under a scenario's)."""

from __future__ import annotations

import copy
import json
import math
import re
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ddarm.core import paths
from ddarm.errors import InputError, ScenarioError
from ddarm.scenario.files import MAX_DEPTH, check_depth, check_nesting

#: Overrides: a dict of dotted keys to values, or a list of "KEY=VALUE" strings.
Overrides = Mapping[str, Any] | Sequence[str] | None


def parse_override(text: str) -> tuple[list[str], Any]:
    """``KEY=VALUE`` → (key path, value); VALUE is read as a TOML value, else as a string."""
    if "=" not in text:
        raise ScenarioError("--set", [(text, "expected KEY=VALUE, e.g. plant.environment=steel_z")])
    key, value = text.split("=", 1)
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise ScenarioError(
            "--set", [(text, "expected a dotted key such as duration_s or loop.rate_hz")]
        )
    if len(key.split(".")) > MAX_DEPTH:
        raise ScenarioError("--set", [(text[:60], f"a key of at most {MAX_DEPTH} parts")])
    check_nesting(value, "--set", key)
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    check_depth(parsed, "--set", key)
    return key.split("."), parsed


def apply_overrides(raw: dict[str, Any], overrides: Overrides) -> dict[str, Any]:
    """A copy of ``raw`` with each override set: ``KEY=VALUE`` texts (VALUE read as TOML) or a
    dict of dotted keys to values."""
    out = copy.deepcopy(raw)
    for path, value, text in override_pairs(overrides):
        check_depth(value, "--set", ".".join(path))  # a dict of overrides is no file to scan
        node = out
        for i, part in enumerate(path[:-1]):
            nxt = node.setdefault(part, {})
            if not isinstance(nxt, dict):
                raise ScenarioError(
                    "--set",
                    [(".".join(path[: i + 1]), f"is a value, not a table; cannot set {text}")],
                )
            node = nxt
        node[path[-1]] = value
    return out


def deep_merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = v
    return out


def override_pairs(overrides: Overrides) -> list[tuple[list[str], Any, str]]:
    """Overrides as (key path, value, how to name it in a message)."""
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [(str(k).split("."), v, f"{k}={v!r}") for k, v in overrides.items()]
    if isinstance(overrides, str):
        raise TypeError("overrides: expected a dict or a list of 'KEY=VALUE' strings, got a str")
    return [(*parse_override(text), text) for text in overrides]


def toml_value(value: Any) -> str:
    """``value`` (a table, an array, a string, a number, a boolean) as a TOML inline value:
    what :func:`parse_override` reads back to it, so a ``KEY=VALUE`` text can carry a whole
    table or list (a scenario's obstacles, rewritten)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f"no TOML value for {value!r} here")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a TOML basic string (JSON's escapes are TOML's)
    if isinstance(value, Mapping):
        items = [f"{_toml_key(str(k))} = {toml_value(v)}" for k, v in value.items()]
        return "{ " + ", ".join(items) + " }"
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML value for a {type(value).__name__}")


def _toml_key(key: str) -> str:
    """A bare TOML key, or a quoted one where it needs quotes."""
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def controller_override(spec: str) -> list[str]:
    """``--controller SPEC`` as an override of the scenario's whole `[controller]` table: a
    preset name or `.toml` file, else a law spec (a relative `file.py:Class` resolves
    against the current folder). The scenario's gain overrides are dropped, as they belong to
    the law it named; `--set controller.gains.KEY=V` sets new ones."""
    if spec.endswith(".py"):
        raise InputError(f"--controller {spec}: a law file needs its class too, e.g. {spec}:MyLaw")
    path = paths.locate("controller", spec)
    if path is not None or spec.endswith(".toml"):
        value = str(Path(path).resolve()) if path is not None else spec
        return [f"controller={{preset = {json.dumps(value)}}}"]
    where, sep, name = spec.rpartition(":")
    if sep and where.endswith(".py") and not Path(where).is_absolute():
        spec = f"{Path(where).resolve()}:{name}"
    return [f"controller={{law = {json.dumps(spec)}}}"]
