"""Where ddarm finds its files: scenarios, controller presets, arm models and environments.

A name resolves in this order (the first match wins):

1. an explicit path (``my/scenario.toml``, ``./arm.xml``);
2. the current folder's ``scenarios/``, ``controllers/`` and ``models/``
   (``models/environments/`` for environments);
3. the same folders under each folder that the ``DDARM_PATH`` environment variable lists
   (separated by ``os.pathsep``, ``:`` on Linux and macOS), in order;
4. the files shipped inside the package, read through :mod:`importlib.resources`.

In the wheel the shipped files live in ``ddarm/data/``; the build maps the repository's
top-level ``models/``, ``controllers/`` and ``scenarios/`` there (``pyproject.toml``). A source
checkout (an editable install) has no ``ddarm/data/`` and reads the top-level folders.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from ddarm.core.names import natural_key
from ddarm.errors import UnknownNameError

#: The kinds of file ddarm looks up by name: (folder under a search root, file suffix).
KINDS: dict[str, tuple[str, str]] = {
    "scenario": ("scenarios", ".toml"),
    "controller": ("controllers", ".toml"),
    "model": ("models", ".xml"),
    "environment": ("models/environments", ".xml"),
    "sensor": ("models/sensors", ".xml"),
    "tool": ("models/tools", ".xml"),
}

#: The environment variable listing extra search folders.
PATH_VARIABLE = "DDARM_PATH"


def packaged_root() -> Path:
    """The folder holding the shipped ``models/``, ``controllers/`` and ``scenarios/``.

    MuJoCo and Pinocchio read models by file name, so the package must be installed as files
    (a wheel unpacked by pip), not imported from a zip archive.
    """
    package = Path(str(resources.files("ddarm")))
    data = package / "data"
    if (data / "models").is_dir():
        return data  # an installed wheel
    return package.parents[1]  # a source checkout: src/ddarm -> the repository's top level


@dataclass(frozen=True)
class SearchRoot:
    """A folder searched for ``scenarios/``, ``controllers/`` and ``models/``.

    ``origin`` says where it came from: ``"current folder"``, ``"DDARM_PATH"`` or
    ``"packaged"``.
    """

    folder: Path
    origin: str


def search_roots() -> list[SearchRoot]:
    """The search folders in resolution order, without duplicates (in the repository's own
    checkout the current folder *is* the packaged root, and counts as packaged)."""
    packaged = packaged_root().resolve()
    roots = [SearchRoot(Path.cwd(), "current folder")]
    extra = os.environ.get(PATH_VARIABLE, "")
    roots += [SearchRoot(Path(p).expanduser(), PATH_VARIABLE) for p in extra.split(os.pathsep) if p]
    out: list[SearchRoot] = []
    seen = {packaged}
    for r in roots:
        key = r.folder.resolve()
        if key not in seen:
            seen.add(key)
            out.append(r)
    out.append(SearchRoot(packaged, "packaged"))
    return out


@dataclass(frozen=True)
class Located:
    """A file found by name, and the search root it came from."""

    path: Path
    origin: str


def available(kind: str) -> dict[str, Located]:
    """Every file of ``kind`` (a key of :data:`KINDS`) by name; an earlier search root's file
    hides a later one's of the same name. Sorted by name, in natural order (fig6_2 before
    fig6_10)."""
    folder, suffix = KINDS[kind]
    found: dict[str, Located] = {}
    for root in search_roots():
        d = root.folder / folder
        if not d.is_dir():
            continue
        for p in d.glob(f"*{suffix}"):
            if p.is_file():
                found.setdefault(p.stem, Located(p, root.origin))
    return {k: found[k] for k in sorted(found, key=natural_key)}


def search_hint() -> str:
    """A hint for an unknown name: DDARM_PATH folders that hold none of the searched folders
    (a common mistake is to list ``…/scenarios`` itself instead of the folder above it)."""
    bad = [
        r.folder
        for r in search_roots()
        if r.origin == PATH_VARIABLE
        and not any((r.folder / sub).is_dir() for sub, _ in KINDS.values())
    ]
    if not bad:
        return ""
    return (
        f"{PATH_VARIABLE} lists folders holding scenarios/, controllers/ or models/; "
        f"these hold none: {', '.join(str(b) for b in bad)}"
    )


def find(kind: str, name_or_path: str | os.PathLike[str]) -> Path:
    """:func:`locate`, raising :class:`~ddarm.errors.UnknownNameError` (with the valid names)
    where there is no such file."""

    p = locate(kind, name_or_path)
    if p is None:
        raise UnknownNameError(kind, str(name_or_path), available(kind), search_hint())
    return p


def locate(kind: str, name_or_path: str | os.PathLike[str]) -> Path | None:
    """The file a name of ``kind`` means: an existing path, else the first search root's file
    of that name; ``None`` when there is none (the caller raises with the valid names)."""
    p = Path(name_or_path)
    if p.is_file():
        return p
    hit = available(kind).get(str(name_or_path))
    return hit.path if hit is not None else None
