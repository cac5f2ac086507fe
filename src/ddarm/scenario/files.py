"""Scenario and controller files: found on the search path (:mod:`ddarm.core.paths`), and read
as bounded TOML (size and nesting checked before parsing)."""

from __future__ import annotations

import os
import re
import tomllib
from pathlib import Path
from typing import Any

from ddarm.core import paths
from ddarm.errors import InputError, ScenarioError, UnknownNameError


def available_scenarios() -> dict[str, Path]:
    """Every scenario on the search path by name (:func:`ddarm.core.paths.available`)."""
    return {k: v.path for k, v in paths.available("scenario").items()}


def available_controllers() -> dict[str, Path]:
    """Every controller preset on the search path by name."""
    return {k: v.path for k, v in paths.available("controller").items()}


#: The largest scenario or controller file [bytes]: 1 MiB holds the schema's longest lists
#: (:data:`~ddarm.scenario.schema.MAX_WAYPOINTS` waypoints take about 250 kB, as many force
#: segments as allowed 62 kB), 700 times the largest shipped file (1.4 kB); a larger one is
#: refused before it is read whole.
MAX_FILE_BYTES = 1 << 20


#: The deepest nesting of tables and arrays a scenario may hold: the deepest key of the
#: schema (``controller.gains.approach_gains.obstacles.1.dimensions.width``) is 7 levels;
#: 32 keeps every reader of the tables (tomllib, pydantic, the merges) far from Python's
#: recursion limit.
MAX_DEPTH = 32


# what TOML's brackets can hide in: strings (multi-line first) and comments
_NOT_BRACKETS = re.compile(
    r'"""(?:\\.|[^\\])*?"""|\'\'\'.*?\'\'\'|"(?:\\.|[^"\\\n])*"|\'[^\'\n]*\'|#[^\n]*',
    re.DOTALL,
)


def check_nesting(text: str, source: str, key: str = "(file)") -> None:
    """Refuse TOML ``text`` whose arrays and inline tables nest deeper than
    :data:`MAX_DEPTH`, before a parser recurses into them."""
    depth = deepest = 0
    for m in re.finditer(r"[\[\]{}]", _NOT_BRACKETS.sub("", text)):
        depth += 1 if m.group() in "[{" else -1
        deepest = max(deepest, depth)
        if deepest > MAX_DEPTH:
            why = f"arrays and inline tables nested deeper than {MAX_DEPTH} levels, the limit"
            raise ScenarioError(source, [(key, why)])


def check_depth(data: Any, source: str, key: str = "(file)") -> None:
    """Refuse parsed ``data`` nested deeper than :data:`MAX_DEPTH` (dotted keys and table
    headers nest without brackets), without recursing."""
    todo: list[tuple[Any, int]] = [(data, 0)]
    while todo:
        node, depth = todo.pop()
        if depth > MAX_DEPTH:
            why = f"tables and arrays nested deeper than {MAX_DEPTH} levels, the limit"
            raise ScenarioError(source, [(key, why)])
        children = node.values() if isinstance(node, dict) else node
        if not isinstance(children, list | type({}.values())):
            continue
        todo += [(c, depth + 1) for c in children if isinstance(c, dict | list)]


def read_toml(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ScenarioError(str(path), [("(file)", f"cannot be read: {exc.strerror}")]) from None
    if len(data) > MAX_FILE_BYTES:
        why = f"larger than {MAX_FILE_BYTES} bytes (1 MiB), the limit on a scenario file"
        raise ScenarioError(str(path), [("(file)", why)])
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        what = "a binary file" if b"\0" in data[:1024] else "not UTF-8 text"
        raise ScenarioError(
            str(path), [("(file)", f"{what} (byte {exc.start}): a scenario is a TOML text file")]
        ) from None
    check_nesting(text, str(path))
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(str(path), [("(file)", f"not valid TOML: {exc}")]) from None
    check_depth(raw, str(path))
    return raw


def resolve_path(name_or_path: str | os.PathLike[str], kind: str) -> Path:
    """A file path, or the name of a file of ``kind`` on the search path."""
    p = paths.locate(kind, name_or_path)
    if p is not None:
        return p
    known = paths.available(kind)
    text = str(name_or_path)
    if text.endswith(".toml") or "/" in text or os.sep in text:
        raise InputError(f"no such file {text} (a {kind} file, or a {kind}'s name)")
    raise UnknownNameError(kind, text, known, paths.search_hint())


def looks_like_a_path(value: str, suffix: str) -> bool:
    return value.endswith(suffix) or "/" in value or "\\" in value


def beside(value: str, base_dir: Path, suffix: str, source: str, key: str) -> str:
    """A file named in a scenario as a path: absolute, or relative to the scenario's folder
    (never to the current one); a missing file is the scenario's error at ``key``."""
    p = Path(value) if Path(value).is_absolute() else base_dir / value
    if not p.is_file():
        where = (
            "" if Path(value).is_absolute() else f" (relative to the scenario's folder {base_dir})"
        )
        raise ScenarioError(source, [(key, f"no such {suffix} file {value!r}{where}")])
    return str(p.resolve())
