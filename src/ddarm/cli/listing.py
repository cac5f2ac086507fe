"""`ddarm list` and `ddarm schema`: what ships and where each thing comes from; the scenario
schema, or one key of it."""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.markup import escape
from rich.table import Table

from ddarm.cli.common import err, fail, say
from ddarm.control.catalog import listed_laws
from ddarm.core import paths
from ddarm.core.jsonsafe import dumps
from ddarm.core.names import natural_key
from ddarm.errors import InputError, ScenarioError, UnknownNameError
from ddarm.plant.environments import listed_environments
from ddarm.results import checkpoint, outputs
from ddarm.scenario.files import read_toml
from ddarm.scenario.schema_reference import keys, markdown_of_rest, schema_markdown

app = typer.Typer(rich_markup_mode="markdown")


@app.command("list")
def list_(
    json_: Annotated[bool, typer.Option("--json", help="print as JSON on stdout")] = False,
    stale: Annotated[
        Path | None,
        typer.Option(
            help="instead: list what killed ddarm processes left under this folder (staging "
            "folders, temporary files, checkpoints of runs that did not finish), e.g. out"
        ),
    ] = None,
    clean: Annotated[
        bool, typer.Option(help="with --stale: remove the staging folders and temporary files")
    ] = False,
) -> None:
    """List scenarios, controller presets, laws, models and environments, with where each
    comes from (the current folder, DDARM_PATH, an installed package, or packaged with ddarm)."""
    if stale is not None:
        return _list_stale(stale, clean, json_)
    if clean:
        raise fail(InputError("--clean goes with --stale FOLDER"))
    items = {kind: dict(sorted(entries.items(), key=lambda kv: natural_key(kv[0])))
             for kind, entries in _catalog().items()}  # fmt: skip
    if json_:
        sys.stdout.write(dumps(items) + "\n")
        return
    for kind, entries in items.items():
        table = Table(title=kind, show_header=False, title_justify="left")
        table.add_column(no_wrap=True)
        table.add_column(overflow="fold")  # wrapped whole, never cut
        table.add_column(no_wrap=True)
        for name, e in entries.items():
            origin = escape(str(e["origin"]))
            table.add_row(f"[bold]{escape(name)}", escape(str(e["description"])), f"[dim]{origin}")
        err.print(table)


Entry = dict[str, str | bool]


def _entry(description: str, origin: str, path: Path | None) -> Entry:
    valid = not description.startswith("(invalid")
    return {"description": description, "origin": origin, "path": str(path or ""), "valid": valid}


def _catalog() -> dict[str, dict[str, Entry]]:
    """Every scenario, controller preset, law, model and environment ddarm can find."""

    items: dict[str, dict[str, Entry]] = {
        "scenarios": {}, "controllers": {}, "laws": {}, "models": {}, "environments": {},
        "tools": {},
    }  # fmt: skip
    for name, hit in paths.available("scenario").items():
        try:  # read as a run reads it: within the size and nesting bounds
            desc = str(read_toml(hit.path).get("description", ""))
        except ScenarioError as exc:
            desc = f"(invalid: {_why(exc)})"
        items["scenarios"][name] = _entry(desc, hit.origin, hit.path)
    laws = listed_laws()
    for name, hit in paths.available("controller").items():
        desc = _preset_description(hit.path, laws)
        items["controllers"][name] = _entry(desc, hit.origin, hit.path)
    for name, (origin, desc) in laws.items():
        items["laws"][name] = _entry(desc, origin, None)
    for name, hit in paths.available("model").items():
        items["models"][name] = _entry(_model_description(hit.path), hit.origin, hit.path)
    for name, info in listed_environments().items():
        if info is None:
            hit = paths.available("environment")[name]
            why = "(invalid: no description, pressing direction or timestep in its <custom>)"
            items["environments"][name] = _entry(why, hit.origin, hit.path)
        else:
            items["environments"][name] = _entry(info.description, info.origin, info.path)
    sensor = paths.find("sensor", "force_sensor")
    items["tools"]["sphere_tip"] = _entry(
        "the force sensor's own tool: a 20 mm sphere at the end of a shaft (the default)",
        "packaged", sensor,
    )  # fmt: skip
    for name, hit in paths.available("tool").items():
        items["tools"][name] = _entry(_tool_description(hit.path), hit.origin, hit.path)
    return items


def _tool_description(path: Path) -> str:
    """A tool file's ``ddarm_description`` text, else its comment's first sentence."""
    found = re.search(
        r'<text\s+name="ddarm_description"\s+data="([^"]*)"', path.read_text(errors="replace")
    )
    return found.group(1) if found else _model_description(path)


def _list_stale(folder: Path, clean: bool, json_: bool) -> None:
    """`ddarm list --stale FOLDER`: the leftovers of killed processes under ``folder`` (three
    levels down), and checkpoints no live run holds (they are recovered, not removed, here)."""
    if not folder.is_dir():
        raise fail(InputError(f"--stale {folder}: no such folder"))
    found: list[dict[str, Any]] = []
    folders = [folder, *(p for p in folder.glob("*/") if p.is_dir())]
    folders += [p for d in folders[1:] for p in d.glob("*/") if p.is_dir()]
    for d in folders:
        for x in outputs.stale(d):
            found.append({"kind": "staging", "path": str(x.path), "bytes": x.size_bytes,
                          "process": x.pid})  # fmt: skip
        left = d.name.endswith(checkpoint.SUFFIX) and (d / "meta.json").is_file()
        if left and not checkpoint.live(d):
            size = sum(f.stat().st_size for f in d.rglob("*") if f.is_file())
            try:
                checkpoint.read_meta(d)
                damaged = None
            except InputError as exc:
                damaged = str(exc)
            found.append({"kind": "checkpoint", "path": str(d), "bytes": size,
                          "damaged": damaged})  # fmt: skip
    if clean:
        for d in folders:
            outputs.sweep_stale(d)
    if json_:
        sys.stdout.write(dumps(found) + "\n")
        return
    for f in found:
        what = "removed" if clean and f["kind"] == "staging" else f["kind"]
        hint = ""
        if f["kind"] == "checkpoint":
            hint = (f"  (damaged, cannot be recovered: remove it with rm -r {f['path']})"
                    if f.get("damaged") else f"  (ddarm recover {f['path']})")  # fmt: skip
        say(f"{what:10s} {f['bytes'] / 1e6:8.2f} MB  {f['path']}{hint}")
    n = sum(f["kind"] == "staging" for f in found)
    say(f"{len(found)} left by killed runs under {folder}/"
         + (f"; {n} removed" if clean else (f"; remove the {n} staging leftovers with --clean"
                                            if n else "")))  # fmt: skip


def _why(exc: ScenarioError) -> str:
    """A file's problem as one line: what read_toml found, without the file's path."""
    return "; ".join(why for _, why in exc.problems)


def _preset_description(path: Path, laws: dict[str, tuple[str, str]]) -> str:
    """A controller preset's description as its file gives it, or why it is invalid: not TOML,
    or a law that is neither a known name nor a spec (a spec's module is not imported here)."""
    try:
        raw = read_toml(path)
    except ScenarioError as exc:
        return f"(invalid: {_why(exc)})"
    law = raw.get("law")
    if not isinstance(law, str) or (law not in laws and ":" not in law):
        return f"(invalid: unknown law {law!r})"
    return str(raw.get("description", ""))


def _model_description(path: Path) -> str:
    text = path.read_text(errors="replace")
    if "<!--" in text:  # the comment's first sentence, whole (it may run over lines)
        comment = " ".join(text.split("<!--", 1)[1].split("-->", 1)[0].split())
        first = comment.split(". ", 1)[0].rstrip(".") + "."
        return re.sub(r"^ddarm(?: [\w.-]+)?: ", "", first).strip()
    return ""


@app.command("schema")
def schema(
    key: Annotated[
        str | None,
        typer.Argument(help="a dotted key (loop.rate_hz, reference.force.segments[].start_s)"),
    ] = None,
    json_: Annotated[bool, typer.Option("--json", help="print as JSON on stdout")] = False,
) -> None:
    """Print the scenario schema: every key with its type, unit, range, default and meaning
    (the site's schema reference), or one key's. A table's keys are listed under it."""

    every = {k.path: k for _, _, rows in keys() for k in rows}
    if key is None:
        if json_:
            sys.stdout.write(dumps([vars(k) for k in every.values()]) + "\n")
        else:
            sys.stdout.write(schema_markdown() + "\n")
        return
    wanted = key.strip().replace("[0]", "[]")
    found = [k for p, k in every.items() if p == wanted or p.startswith(wanted + ".")]
    if not found:
        raise fail(UnknownNameError("scenario key", key, list(every), "ddarm schema lists them"))
    if json_:
        sys.stdout.write(dumps([vars(k) for k in found]) + "\n")
        return
    table = Table(show_header=True, title=f"scenario key {escape(key)}", title_justify="left")
    for col in ("key", "type", "unit", "range", "default", "meaning"):
        table.add_column(col, overflow="fold")
    for k in found:
        cells = (k.path, k.type, k.unit, k.range, k.default, markdown_of_rest(k.meaning))
        table.add_row(*(escape(c) for c in cells))
    err.print(table)
