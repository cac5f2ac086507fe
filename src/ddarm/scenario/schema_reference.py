"""The scenario schema as a reference page: every key of :class:`ddarm.scenario.schema.Scenario`
with its type, unit, range, default and meaning, read off the pydantic models themselves.

Nothing here is written by hand: the type and the range come from each field's annotation and
constraints, the unit from the key's suffix (the project's naming convention, as
:func:`ddarm.core.units.unit_of` reads it), and the meaning from the comments the schema's source
puts on and above each field. The documentation site's "Scenario schema" page is this module's
:func:`schema_markdown`.
"""

from __future__ import annotations

import ast
import inspect
import io
import re
import textwrap
import tokenize
import types
import typing
from dataclasses import dataclass
from functools import cache
from typing import Any, Literal, Union, get_args, get_origin

import annotated_types
from pydantic import BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from ddarm.core.units import unit_of
from ddarm.scenario.schema import Scenario


@dataclass(frozen=True)
class Key:
    """One scenario key as the reference shows it."""

    path: str  # dotted, "[]" for each element of a list: "reference.force.segments[].start_s"
    type: str
    unit: str
    range: str
    default: str
    meaning: str


def _models(annotation: Any) -> list[type[BaseModel]]:
    """The pydantic models an annotation holds (``X``, ``X | None``, ``list[X]``)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for a in get_args(annotation) for m in _models(a)]


def type_name(annotation: Any) -> str:
    """``float``, ``float | None``, ``list[ForceSegment]``, ``"a" | "b"``: as a reader writes it."""
    origin = get_origin(annotation)
    if origin is typing.Annotated:
        return type_name(get_args(annotation)[0])
    if origin is Literal:
        return " | ".join(f'"{a}"' if isinstance(a, str) else repr(a) for a in get_args(annotation))
    if origin in (Union, types.UnionType):
        return " | ".join(type_name(a) for a in get_args(annotation))
    if origin is dict:
        return "table (name = value)"
    if origin in (list, tuple):
        args = get_args(annotation)
        if origin is tuple and args and all(a is args[0] for a in args):
            return f"array of {len(args)} {type_name(args[0])}"
        inner = ", ".join(type_name(a) for a in args if a is not Ellipsis)
        return f"array of {inner}"
    if annotation is type(None):
        return "none"
    if isinstance(annotation, type):
        if issubclass(annotation, BaseModel):
            return "table"
        return {"str": "string", "float": "number", "int": "integer", "bool": "boolean"}.get(
            annotation.__name__, annotation.__name__
        )
    return str(annotation)


def range_of(field: FieldInfo) -> str:
    """The field's bounds as an interval (``[0, 1e5]``, ``(0, 100]``, ``≥ 0``), or a length."""
    lo: Any = None
    hi: Any = None
    lo_open = hi_open = False
    length = []
    for m in field.metadata:
        if isinstance(m, annotated_types.Ge):
            lo = m.ge
        elif isinstance(m, annotated_types.Gt):
            lo, lo_open = m.gt, True
        elif isinstance(m, annotated_types.Le):
            hi = m.le
        elif isinstance(m, annotated_types.Lt):
            hi, hi_open = m.lt, True
        elif isinstance(m, annotated_types.MinLen):
            length.append(f"at least {m.min_length} entr{'y' if m.min_length == 1 else 'ies'}")
        elif isinstance(m, annotated_types.MaxLen) and field.annotation is str:
            length.append(f"at most {m.max_length} characters")
        elif isinstance(m, annotated_types.MaxLen):
            length.append(f"at most {m.max_length} entr{'y' if m.max_length == 1 else 'ies'}")
    if lo is not None and hi is not None:
        text = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    elif lo is not None:
        text = f"{'>' if lo_open else '≥'} {lo:g}"
    elif hi is not None:
        text = f"{'<' if hi_open else '≤'} {hi:g}"
    else:
        text = ""
    return "; ".join([t for t in [text] if t] + length)


def default_of(field: FieldInfo) -> str:
    """The default as TOML would write it; "required" where there is none."""
    if field.default is PydanticUndefined and field.default_factory is None:
        return "required"
    value = field.get_default(call_default_factory=True)
    if value is None:
        return "none (unset)"
    if isinstance(value, BaseModel):
        return "(table below)"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, tuple | list):
        return "[" + ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in value) + "]"
    return str(value)


@cache
def field_comments(model: type[BaseModel]) -> dict[str, str]:
    """Each field's comments in the model's source: the comment lines just above it and the
    comment at the end of its line, joined into one text."""
    try:
        source = textwrap.dedent(inspect.getsource(model))
    except (OSError, TypeError):  # no source shipped: the reference has no meanings
        return {}
    comments: dict[int, str] = {}
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            comments[tok.start[0]] = tok.string.lstrip("#").lstrip(":").strip()
    lines = source.splitlines()
    out: dict[str, str] = {}
    cls = ast.parse(source).body[0]
    assert isinstance(cls, ast.ClassDef)
    for node in cls.body:
        if not (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)):
            continue
        above: list[str] = []
        row = node.lineno - 1
        while row >= 1 and lines[row - 1].strip().startswith("#") and row in comments:
            above.insert(0, comments[row])
            row -= 1
        trailing = [
            comments[r] for r in range(node.lineno, (node.end_lineno or node.lineno) + 1)
            if r in comments
        ]  # fmt: skip
        text = " ".join(c for c in above + trailing if c and not c.startswith("fmt:"))
        if text:
            out[node.target.id] = text
    return out


def keys(model: type[BaseModel] = Scenario, prefix: str = "") -> list[tuple[str, str, list[Key]]]:
    """The schema as sections: (path of the table, its docstring, its keys), depth first."""
    rows: list[Key] = []
    below: list[tuple[str, str, list[Key]]] = []
    notes = field_comments(model)
    for name, field in model.model_fields.items():
        path = f"{prefix}{name}"
        nested = _models(field.annotation)
        is_list = get_origin(field.annotation) is list
        meaning = field.description or notes.get(name, "")
        if nested and not meaning:  # a table: its own section says what it holds
            meaning = f"the `[{'[' + path + ']' if is_list else path}]` table below"
        rows.append(
            Key(
                path=path,
                type=type_name(field.annotation),
                unit=unit_of(name),
                range=range_of(field),
                default=default_of(field),
                meaning=meaning,
            )
        )
        for sub in nested:
            below += keys(sub, f"{path}[]." if is_list else f"{path}.")
    doc = inspect.cleandoc(model.__doc__ or "") if model.__doc__ != BaseModel.__doc__ else ""
    return [(prefix.rstrip("."), doc, rows), *below]


def markdown_of_rest(text: str) -> str:
    """reST inline markup as Markdown: ````x```` and ``:mod:`x``` become ```x```."""
    text = re.sub(r":[a-z]+:`~?([^`]+)`", r"`\1`", text)
    return re.sub(r"``([^`]+)``", r"`\1`", text)


def _cell(text: str) -> str:
    cell = markdown_of_rest(text).replace("|", "\\|").replace("\n", " ")
    return cell.replace("<", "&lt;").replace(">", "&gt;")  # "out/<name>" is text, not a tag


def schema_markdown(heading_level: int = 2) -> str:
    """The reference page's body: one table a section of the scenario file."""
    out = []
    hashes = "#" * heading_level
    for path, doc, rows in keys():
        title = f"`[{path}]`" if path else "Top level"
        if path.endswith("[]"):
            title = f"`[[{path[:-2]}]]` (each entry)"
        out += [f"{hashes} {title}", ""]
        if doc:
            out += [markdown_of_rest(doc.split("\n\n")[0].replace("\n", " ")), ""]
        out += ["| key | type | unit | range | default | meaning |", "|---|---|---|---|---|---|"]
        for k in rows:
            name = k.path.rsplit(".", 1)[-1]
            cells = [f"`{name}`", k.type, k.unit, k.range, k.default, k.meaning]
            out.append("| " + " | ".join(_cell(c) for c in cells) + " |")
        out.append("")
    return "\n".join(out)
