"""Environments: MJCF files that describe themselves, found by name on the search path.

An environment file (``models/environments/<name>.xml`` in the package, the current folder or
a ``DDARM_PATH`` folder) meets this contract:

- a body named ``surface``, the moving part the tool presses on, at the top of its worldbody;
- on it a slide joint named ``normal`` (its spring-damper mount: ``stiffness`` and ``damping``
  are k_e and c_e), and a geom with ``conaffinity="1"`` for the tool tip to touch;
- a ``<custom>`` block describing it to ddarm::

      <custom>
        <text name="ddarm_description" data="one line for `ddarm list`"/>
        <text name="ddarm_pressing_direction" data="-z"/>
        <numeric name="ddarm_timestep_s" data="8.333333333333333e-05"/>
      </custom>

  ``ddarm_pressing_direction`` is the world direction the tool pushes it (``+x`` … ``-z``), and
  ``ddarm_timestep_s`` the physics step its contact needs: a run that leaves
  ``plant.timestep_s`` unset uses it; a coarser one gets a :class:`CoarseTimestepWarning`.

The composition attaches the body under the prefix ``env_`` (``env_surface``, ``env_normal``).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

from ddarm.core import paths
from ddarm.errors import ModelFileError, UnknownNameError

#: The free-space "environment": nothing is attached.
NONE = "none"
#: The arm's physics step without an environment [s] (the thesis' soft surface's too).
FREE_SPACE_TIMESTEP_S = 1.0 / 3000.0
DIRECTIONS = ("+x", "-x", "+y", "-y", "+z", "-z")
#: The coarsest physics step an environment file may recommend [s].
MAX_TIMESTEP_S = 0.002


class DdarmWarning(UserWarning):
    """Root of ddarm's warnings (the command line prints these as ``warning:``)."""


class CoarseTimestepWarning(DdarmWarning):
    """A physics step coarser than the environment's file recommends."""


class EnvironmentMismatchWarning(DdarmWarning):
    """A scenario presses along another direction than its environment is pressed."""


@dataclass(frozen=True)
class EnvironmentInfo:
    """What an environment file says of itself, and where it was found."""

    name: str
    description: str
    pressing_direction: str  # world direction the tool pushes the surface, e.g. "-z"
    timestep_s: float  # recommended physics step [s]
    path: Path | None  # None for "none"
    origin: str  # "packaged", "current folder", "DDARM_PATH" or "explicit"


def describe(path: Path, origin: str = "explicit") -> EnvironmentInfo:
    """Read and check an environment file's self-description (see the module docstring)."""
    import mujoco  # lazy: MuJoCo reads the file; the schema and a listing of names need not

    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except Exception as exc:
        raise ModelFileError(str(path), str(exc)) from exc
    texts = {t.name: t.data for t in spec.texts}
    numerics = {n.name: list(n.data) for n in spec.numerics}
    problems = []
    if spec.body("surface") is None:
        problems.append("a body named 'surface'")
    surface = spec.body("surface")
    joint = spec.joint("normal")
    on_surface = surface is not None and any(j.name == "normal" for j in surface.joints)
    if joint is None or joint.type != mujoco.mjtJoint.mjJNT_SLIDE or not on_surface:
        problems.append("a slide joint named 'normal' on the surface body")
    if surface is not None and not any(g.conaffinity for g in surface.geoms):
        problems.append('a geom on the surface body with conaffinity="1" (what the tool touches)')
    if not texts.get("ddarm_description"):
        problems.append('<custom><text name="ddarm_description" data="…"/></custom>')
    direction = texts.get("ddarm_pressing_direction", "")
    if direction not in DIRECTIONS:
        problems.append(
            f'<text name="ddarm_pressing_direction"> one of {", ".join(DIRECTIONS)}'
            + (f" (got {direction!r})" if direction else "")
        )
    step = numerics.get("ddarm_timestep_s", [])
    if len(step) != 1 or not 0 < step[0] <= MAX_TIMESTEP_S:
        problems.append(f'<numeric name="ddarm_timestep_s"> one value in (0, {MAX_TIMESTEP_S:g}] s')
    if problems:
        raise ModelFileError(str(path), "an environment file needs " + "; ".join(problems))
    return EnvironmentInfo(
        path.stem, texts["ddarm_description"], direction, float(step[0]), path, origin
    )


def available_environments() -> dict[str, EnvironmentInfo | None]:
    """Every environment by name, ``none`` first; a file that breaks the contract maps to
    ``None`` here (``ddarm list`` shows it as invalid, :func:`environment` raises)."""
    out: dict[str, EnvironmentInfo | None] = {NONE: free_space()}
    for name, hit in paths.available("environment").items():
        try:
            out[name] = describe(hit.path, hit.origin)
        except ModelFileError:
            out[name] = None
    return out


def listed_environments() -> dict[str, EnvironmentInfo | None]:
    """Every environment by name as ``ddarm list`` shows it: what each file says of itself in
    its ``<custom>`` block, read as XML (MuJoCo is not imported: the whole contract is checked
    when a run composes the file, :func:`describe`); None for a file that says nothing."""
    out: dict[str, EnvironmentInfo | None] = {NONE: free_space()}
    for name, hit in paths.available("environment").items():
        try:
            root = ElementTree.parse(hit.path).getroot()
        except (OSError, ElementTree.ParseError):
            out[name] = None
            continue
        items = [item for custom in root.iter("custom") for item in custom]
        texts = {t.get("name"): t.get("data", "") for t in items if t.tag == "text"}
        numerics = {n.get("name"): n.get("data", "") for n in items if n.tag == "numeric"}
        try:
            step = float(numerics.get("ddarm_timestep_s", "nan"))
        except ValueError:
            step = float("nan")
        direction = texts.get("ddarm_pressing_direction", "")
        described = (
            texts.get("ddarm_description")
            and direction in DIRECTIONS
            and 0 < step <= MAX_TIMESTEP_S
        )  # what describe() asks of them (nan fails)
        out[name] = (
            EnvironmentInfo(name, str(texts["ddarm_description"]), direction, step, hit.path,
                            hit.origin) if described else None
        )  # fmt: skip
    return out


def free_space() -> EnvironmentInfo:
    return EnvironmentInfo(
        NONE, "free space: no environment", "-z", FREE_SPACE_TIMESTEP_S, None, ""
    )


def environment(name_or_path: str) -> EnvironmentInfo:
    """The environment a scenario names: ``none``, a name on the search path, or a file."""
    if name_or_path == NONE:
        return free_space()
    p = Path(name_or_path)
    if p.suffix == ".xml" and p.is_file():
        return describe(p)
    hit = paths.available("environment").get(name_or_path)
    if hit is None:
        raise UnknownNameError("environment", name_or_path, [NONE, *paths.available("environment")])
    return describe(hit.path, hit.origin)


def environment_provenance(name_or_path: str) -> dict[str, str | None]:
    """What a run's summary says of its environment: name, origin, file and the file's
    SHA-256 (``none``: no file)."""

    info = environment(name_or_path)
    sha = hashlib.sha256(info.path.read_bytes()).hexdigest() if info.path is not None else None
    return {
        "name": info.name,
        "origin": info.origin or None,
        "path": str(info.path) if info.path is not None else None,
        "sha256": sha,
    }
