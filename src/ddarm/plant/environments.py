"""Environments: MJCF files that describe themselves, found by name on the search path.

An environment file (``models/environments/<name>.xml`` in the package, the current folder or
a ``DDARM_PATH`` folder) is one of two kinds.

**Mounted** (the thesis' surfaces, ``soft``, ``steel_z``, ``steel_x``): a body on a spring.

- a body named ``surface``, the moving part the tool presses on, at the top of its worldbody;
- on it a slide joint named ``normal`` (its spring-damper mount: ``stiffness`` and ``damping``
  are k_e and c_e), and a geom with ``conaffinity="1"`` for the tool tip to touch.

**Contact-rendered** (``contact_plane``, ``contact_cylinder``, ``contact_step``,
``contact_bumpy``): fixed geometry whose compliance is MuJoCo's own soft contact, calibrated
to N/m and N·s/m (:mod:`ddarm.plant.contact`).

- a body named ``surface`` with no joints, at the top of its worldbody, its origin on the
  surface where the tool starts (``tilt_deg`` turns the body about the world y axis there);
- on it one or more geoms with ``conaffinity="1"``, the faces the tool tip touches (ddarm
  makes an explicit contact pair of each with the tip, so that friction and the calibrated
  stiffness are the pair's, not a mix of two geoms');
- in its ``<custom>`` block, the surface's defaults, which the scenario's
  ``plant.environment_params`` override::

      <numeric name="ddarm_stiffness_N_per_m" data="13000"/>
      <numeric name="ddarm_damping_Ns_per_m" data="26.3"/>
      <numeric name="ddarm_friction" data="0.3"/>

Both kinds carry a ``<custom>`` block describing them to ddarm::

      <custom>
        <text name="ddarm_description" data="one line for `ddarm list`"/>
        <text name="ddarm_pressing_direction" data="-z"/>
        <numeric name="ddarm_timestep_s" data="8.333333333333333e-05"/>
      </custom>

``ddarm_pressing_direction`` is the world direction the tool pushes it (``+x`` … ``-z``; for a
contact-rendered surface, its normal before any tilt), and ``ddarm_timestep_s`` the physics
step its contact needs: a run that leaves ``plant.timestep_s`` unset uses it; a coarser one
gets a :class:`CoarseTimestepWarning`.

The composition attaches the body under the prefix ``env_`` (``env_surface``, ``env_normal``).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

import numpy as np

from ddarm.core import paths
from ddarm.errors import ModelFileError, UnknownNameError
from ddarm.plant import fixtures

#: The free-space "environment": nothing is attached.
NONE = "none"
#: The arm's physics step without an environment [s] (the thesis' soft surface's too).
FREE_SPACE_TIMESTEP_S = 1.0 / 3000.0
DIRECTIONS = ("+x", "-x", "+y", "-y", "+z", "-z")
#: The coarsest physics step an environment file may recommend [s].
MAX_TIMESTEP_S = 0.002
#: The two kinds of environment: a body on a slide joint's spring, or MuJoCo's own contact.
MOUNTED, CONTACT = "mounted", "contact"
#: A contact-rendered file's defaults of the surface (custom numerics), by the scenario key
#: (``plant.environment_params``) that overrides each.
CONTACT_DEFAULTS = {
    "stiffness_N_per_m": "ddarm_stiffness_N_per_m",
    "damping_Ns_per_m": "ddarm_damping_Ns_per_m",
    "friction": "ddarm_friction",
}


class DdarmWarning(UserWarning):
    """Root of ddarm's warnings (the command line prints these as ``warning:``)."""


class CoarseTimestepWarning(DdarmWarning):
    """A physics step coarser than the environment's file recommends."""


class DepthDependentStiffnessWarning(DdarmWarning):
    """An environment file's contact whose ``solimp`` makes its stiffness depend on depth
    (d_min ≠ d_max over a width): the force a controller meets is then no spring of one k."""


class PathOffSurfaceWarning(DdarmWarning):
    """A scenario's path (or start) that leaves its contact-rendered surface's footprint."""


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
    #: MOUNTED (a body on a slide joint's spring) or CONTACT (MuJoCo's contact, calibrated)
    rendering: str = MOUNTED
    #: a contact-rendered file's defaults (CONTACT_DEFAULTS' keys); empty for a mounted one
    defaults: tuple[tuple[str, float], ...] = ()
    #: the type of the contact-rendered surface's geom named ``surface`` ("box", "cylinder",
    #: "hfield", ...; what ``radius_m`` may set), "" for a mounted one
    surface_geom: str = ""
    #: the fixture the composition builds on the surface (:mod:`ddarm.plant.fixtures`:
    #: "chamfered_hole"), "" for none; its defaults are in ``defaults`` too
    fixture: str = ""

    @property
    def contact(self) -> bool:
        """Whether MuJoCo's contact renders the surface's compliance."""
        return self.rendering == CONTACT

    def default(self, key: str) -> float:
        """A contact-rendered file's default of ``key`` (CONTACT_DEFAULTS)."""
        return dict(self.defaults)[key]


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
    surface = spec.body("surface")
    if surface is None:
        problems.append("a body named 'surface'")
    joint = spec.joint("normal")
    on_surface = surface is not None and any(j.name == "normal" for j in surface.joints)
    fixed = surface is not None and not list(surface.joints)
    rendering = CONTACT if fixed else MOUNTED
    if (
        surface is not None
        and not fixed
        and (joint is None or joint.type != mujoco.mjtJoint.mjJNT_SLIDE or not on_surface)
    ):
        problems.append(
            "a slide joint named 'normal' on the surface body (a mounted surface), or no joint "
            "on it at all (a surface MuJoCo's contact renders)"
        )
    touched = [g for g in surface.geoms if g.conaffinity] if surface is not None else []
    if surface is not None and not touched:
        problems.append('a geom on the surface body with conaffinity="1" (what the tool touches)')
    defaults: list[tuple[str, float]] = []
    if rendering == CONTACT:
        for key, name in CONTACT_DEFAULTS.items():
            value = numerics.get(name, [])
            if (
                len(value) != 1
                or not np.isfinite(value[0])
                or value[0] < (1.0 if "stiff" in key else 0.0)
            ):
                problems.append(
                    f'<numeric name="{name}"> one value (the surface\'s default '
                    f"{key}{', at least 1' if 'stiff' in key else ', at least 0'})"
                )
            else:
                defaults.append((key, float(value[0])))
    fixture = texts.get(fixtures.FIXTURE_TEXT, "")
    if fixture and rendering != CONTACT:
        problems.append(f'no <text name="{fixtures.FIXTURE_TEXT}"> on a mounted surface (a '
                        "fixture is fixed geometry MuJoCo's contact renders)")  # fmt: skip
    elif fixture and fixture not in fixtures.FIXTURES:
        problems.append(f'<text name="{fixtures.FIXTURE_TEXT}"> one of '
                        f"{', '.join(fixtures.FIXTURES)} (got {fixture!r})")  # fmt: skip
    elif fixture:
        for key, name in fixtures.HOLE_DEFAULTS.items():
            value = numerics.get(name, [])
            if len(value) != 1 or not np.isfinite(value[0]) or value[0] < 0:
                problems.append(f'<numeric name="{name}"> one value (the hole\'s default {key}, '
                                "at least 0)")  # fmt: skip
            else:
                defaults.append((key, float(value[0])))
    shape = ""
    if rendering == CONTACT and surface is not None:
        named = [g for g in surface.geoms if g.name == "surface"]
        geom = named[0] if named else touched[0] if touched else None
        if geom is not None:
            shape = str(geom.type).rsplit("_", 1)[-1].lower()  # mjtGeom.mjGEOM_BOX: "box"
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
        path.stem, texts["ddarm_description"], direction, float(step[0]), path, origin,
        rendering, tuple(defaults), shape, fixture,
    )  # fmt: skip


def surface_footprint(info: EnvironmentInfo, tilt_deg: float = 0.0) -> tuple[np.ndarray, ...]:
    """A contact-rendered surface's footprint: its body's origin (3,) and rotation (3, 3) in the
    world (turned by ``tilt_deg`` about world y there, as the composition turns it), and the
    lowest and highest (2,) x, y in the body's frame its touched geoms cover (their bounding
    boxes, MuJoCo's)."""
    import mujoco  # lazy: defers mujoco (a scenario's validation reads the file's footprint)

    assert info.path is not None and info.contact
    model = mujoco.MjSpec.from_file(str(info.path)).compile()
    body = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "surface"))
    lo, hi = np.full(2, np.inf), np.full(2, -np.inf)
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
    for g in range(model.ngeom):
        if model.geom_bodyid[g] != body or not model.geom_conaffinity[g]:
            continue
        corners = model.geom_aabb[g, :3] + signs * model.geom_aabb[g, 3:]
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, model.geom_quat[g])
        local = model.geom_pos[g] + corners @ R.reshape(3, 3).T
        lo, hi = np.minimum(lo, local[:, :2].min(0)), np.maximum(hi, local[:, :2].max(0))
    R_body = np.zeros(9)
    mujoco.mju_quat2Mat(R_body, model.body_quat[body])
    c, s_ = np.cos(np.radians(tilt_deg)), np.sin(np.radians(tilt_deg))
    R_tilt = np.array([[c, 0.0, s_], [0.0, 1.0, 0.0], [-s_, 0.0, c]])
    return model.body_pos[body].copy(), R_tilt @ R_body.reshape(3, 3), lo, hi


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
        surface = next((b for b in root.iter("body") if b.get("name") == "surface"), None)
        rendering, shape = MOUNTED, ""
        defaults: tuple[tuple[str, float], ...] = ()
        fixture = str(texts.get(fixtures.FIXTURE_TEXT, ""))
        if surface is not None and surface.find("joint") is None:
            rendering = CONTACT
            keys = {**CONTACT_DEFAULTS, **(fixtures.HOLE_DEFAULTS if fixture else {})}
            try:
                defaults = tuple((key, float(numerics[name])) for key, name in keys.items())
            except (KeyError, ValueError):
                described = False
            geoms = surface.findall("geom")
            named = [g for g in geoms if g.get("name") == "surface"] or geoms
            shape = named[0].get("type", "sphere") if named else ""
        out[name] = (
            EnvironmentInfo(name, str(texts["ddarm_description"]), direction, step, hit.path,
                            hit.origin, rendering, defaults, shape, fixture) if described else None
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
