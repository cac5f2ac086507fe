"""Validation errors as the user reads them: each pydantic error as (dotted key, what is wrong),
with the keys that were expected where a key is unknown (the nearest first)."""

from __future__ import annotations

import re
import typing
from dataclasses import fields, is_dataclass
from typing import Any

from pydantic import BaseModel, ValidationError

from ddarm.core.names import nearest


def _valid_keys(model: type[BaseModel], loc: tuple[Any, ...]) -> list[str]:
    """Field names of the sub-model reached by ``loc`` (for 'unknown key' messages)."""
    current: Any = model
    for part in loc:
        if isinstance(part, int):
            continue
        field = getattr(current, "model_fields", {}).get(part)
        if field is None:
            break
        ann = field.annotation
        args = [a for a in getattr(ann, "__args__", ()) if isinstance(a, type)]
        candidates = [ann, *args]
        current = next(
            (c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)), None
        )
        if current is None:
            return []
    return sorted(getattr(current, "model_fields", {}))


def unknown_key(key: str, valid: list[str]) -> str:
    """The message of an unknown key: the nearest valid names first, then all of them."""
    name = key.rsplit(".", 1)[-1]
    close = nearest(name, valid)
    hint = f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""
    return "unknown key" + hint + (f"; expected one of: {', '.join(valid)}" if valid else "")


def validation_problems(
    exc: ValidationError, model: type[BaseModel] | None, prefix: str = ""
) -> list[tuple[str, str]]:
    out = []
    for err in exc.errors():
        loc = tuple(err["loc"])
        joined = ".".join(str(p) for p in loc)
        key = prefix + joined if joined else prefix.rstrip(".")
        if err["type"] in ("extra_forbidden", "unexpected_keyword_argument"):
            valid = _valid_keys(model, loc[:-1]) if model else []
            msg = unknown_key(joined, valid) if valid else "unknown key"
        else:
            msg = str(err["msg"]).removeprefix("Value error, ")
            if "input" in err and err["type"] != "missing" and "got" not in msg:
                msg += f" (got {err['input']!r})"
        out.append((key or "(top level)", msg))
    return out


def _dataclass_at(cls: type, path: list[str]) -> type | None:
    """The gains dataclass that the key path (its parent's keys, list indices as digits) of
    an unknown key lands in, from ``cls`` down through nested dataclasses, tuples and
    optionals (``obstacles.1.motion`` → ObstacleMotion); None where it cannot be followed."""

    current: Any = cls
    for part in path:
        if part.isdigit():
            continue
        try:
            hints = typing.get_type_hints(current)
        except Exception:
            return None
        ann = hints.get(part)
        todo, found = [ann], None
        while todo and found is None:  # unwrap X | None, tuple[X, ...], …
            a = todo.pop()
            if isinstance(a, type) and is_dataclass(a):
                found = a
            else:
                todo += list(getattr(a, "__args__", ()))
        if found is None:
            return None
        current = found
    return current if isinstance(current, type) and is_dataclass(current) else None


def gain_problems(
    exc: ValidationError, gains_cls: type, prefix: str = "controller.gains."
) -> list[tuple[str, str]]:
    out = []
    for key, msg in validation_problems(exc, None, prefix):
        if msg == "unknown key":
            parts = key.removeprefix(prefix).split(".")[:-1]
            where = _dataclass_at(gains_cls, parts) or gains_cls
            msg = unknown_key(key, sorted(f.name for f in fields(where)))
        else:  # "kv_Ns_per_m must be in …" from a gains check: the field into the key path
            parts = key.removeprefix(prefix).split(".") if key != prefix.rstrip(".") else []
            where = _dataclass_at(gains_cls, [p for p in parts if p]) or gains_cls
            named = re.match(r"([A-Za-z_]\w*)((?:\.\w+)*) (must|needs|is|has) ", msg)
            if named and named.group(1) in {f.name for f in fields(where)}:
                key = f"{key}.{named.group(1)}{named.group(2)}"
                msg = msg[len(named.group(1) + named.group(2)) + 1 :]
        out.append((key, msg))
    return out
