"""Load and validate scenarios and controller presets; apply ``--set KEY=VALUE`` overrides.

Names resolve on the search path (:mod:`ddarm.core.paths`); a controller's law resolves by its spec
(:mod:`ddarm.control.registry`). This layer also resolves a supervisor's phase presets into
the laws it injects (:func:`resolve_phases`): the control layer never reads files.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, fields, is_dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from ddarm.control import (
    Controller,
    LawRef,
    Phase,
    PotentialFieldController,
    PotentialFieldGains,
    Supervisor,
    SupervisorGains,
    make_controller,
    ref_of,
    resolve_law,
)
from ddarm.core.jsonsafe import canonical_hash
from ddarm.core.moved import moved_names
from ddarm.dynamics import ArmModel
from ddarm.errors import InputError, ScenarioError
from ddarm.plant.compose import arm_structure
from ddarm.plant.environments import (
    CoarseTimestepWarning,
    EnvironmentInfo,
    EnvironmentMismatchWarning,
    PathOffSurfaceWarning,
    environment,
    surface_footprint,
)
from ddarm.plant.fixtures import CHAMFERED_HOLE, HOLE_DEFAULTS
from ddarm.scenario.controllers import (
    find_preset,
    resolve_phases,
    validated_gains,
)
from ddarm.scenario.files import (
    beside,
    looks_like_a_path,
    read_toml,
    resolve_path,
)
from ddarm.scenario.overrides import (
    Overrides,
    apply_overrides,
    deep_merge,
    override_pairs,
)
from ddarm.scenario.problems import validation_problems
from ddarm.scenario.schema import Scenario
from ddarm.scenario.variants import with_variant


@dataclass(frozen=True)
class ResolvedScenario:
    """A validated scenario with its controller's law and gains resolved.

    ``law`` is the law that runs (its spec, class and source hash), ``gains`` its validated
    gains dataclass, ``preset`` the controller file they came from (``None`` when the scenario
    or the caller named the law itself).
    """

    scenario: Scenario
    source: str
    law: LawRef
    gains: Any  # the law's frozen gains dataclass
    preset: str | None = None

    @property
    def timestep_s(self) -> float:
        """The physics step [s]: the scenario's, or its environment's recommended one."""
        step = self.scenario.plant.timestep_s
        assert step is not None  # validate_scenario fills it in
        return step

    def make_controller(self, arm: ArmModel | None = None) -> Controller:
        """The scenario's controller at its loop rate, using ``arm`` as its model."""
        try:
            return make_controller(self.law.cls, self.gains, 1.0 / self.scenario.loop.rate_hz, arm)
        except (TypeError, ValueError, AttributeError) as exc:  # the law breaks its contract
            raise ScenarioError(
                self.source, [("controller.law", f"{self.law.spec}: {type(exc).__name__}: {exc}")]
            ) from None

    def with_controller(
        self, law: LawRef, gains: Any, preset: str | None = None
    ) -> ResolvedScenario:
        """This scenario run by another law (the scenario hash then names that law)."""
        return replace(self, law=law, gains=gains, preset=preset)

    def as_dict(self) -> dict[str, Any]:
        """The resolved scenario as plain data (JSON-serialisable); its ``controller`` names
        the law that runs: preset, law, spec, class, source SHA-256 and the gains."""
        d = self.scenario.model_dump(mode="json")
        if d.get("perception") is None:  # no camera: the same dict, and hash, as before one
            d.pop("perception", None)
        d["controller"] = {
            "preset": self.preset,
            **self.law.provenance(),
            "gains": gains_dict(self.gains),
        }
        return d

    def hash(self) -> str:
        """SHA-256 of the canonical JSON (:func:`~ddarm.core.jsonsafe.canonical_hash`)."""
        return canonical_hash(self.as_dict())


def gains_dict(gains: Any) -> Any:
    """A gains dataclass as plain data; a supervisor's resolved phases become their preset,
    law, spec, source hash and gains."""
    if isinstance(gains, Phase):
        ref = ref_of(gains.law, gains.spec)
        return {"preset": gains.preset, **ref.provenance(), "gains": gains_dict(gains.gains)}
    if is_dataclass(gains) and not isinstance(gains, type):
        return {f.name: gains_dict(getattr(gains, f.name)) for f in fields(gains)}
    if isinstance(gains, tuple | list):
        return [gains_dict(g) for g in gains]
    if isinstance(gains, dict):
        return {k: gains_dict(v) for k, v in gains.items()}
    return gains


def validate_scenario(
    raw: dict[str, Any], source: str, base_dir: Path | None = None
) -> ResolvedScenario:
    """Validate a scenario dict and resolve its controller; relative law files resolve against
    ``base_dir`` (the scenario file's folder). A ``plant.variant``'s keys apply where ``raw``
    does not set them (:mod:`ddarm.scenario.variants`)."""
    raw = _files_from(with_variant(raw, deep_merge), base_dir, source)
    try:
        scenario = Scenario.model_validate(raw)
    except ValidationError as exc:
        raise ScenarioError(source, validation_problems(exc, Scenario)) from None
    scenario = _fill_timestep(scenario, source)
    if problems := _arm_problems(scenario):
        raise ScenarioError(source, problems)
    c = scenario.controller
    if c.law is not None:
        try:
            ref = resolve_law(c.law, base_dir)
        except InputError as exc:
            raise ScenarioError(source, [("controller.law", str(exc))]) from None
        base: dict[str, Any] = {}
        preset_name = None
        if "preset" in c.model_fields_set:  # a preset's gains as the base for the given law
            base = find_preset(c.preset, source, "controller.preset", base_dir).gains
            preset_name = c.preset
    else:
        preset = find_preset(c.preset, source, "controller.preset", base_dir)
        ref, base, preset_name = preset.law, preset.gains, preset.name
    try:
        gains = validated_gains(ref, deep_merge(base, c.gains), source, "controller.gains")
    except ScenarioError as exc:  # a bad value the scenario did not set came from the preset
        keys = [
            k.removeprefix("controller.gains").lstrip(".").split(".")[0] for k, _ in exc.problems
        ]
        if base and any(k and k not in c.gains for k in keys):
            where = f"{source} (the base gains from controller preset {preset_name!r})"
            raise ScenarioError(where, exc.problems) from None
        raise
    gains = resolve_phases(gains, source, "controller.gains", base_dir)
    problems = ref.cls.check_scenario(gains, scenario)  # what the law needs of the scenario
    problems += _perception_problems(ref.cls, gains, scenario)
    if problems:
        raise ScenarioError(source, problems)
    return ResolvedScenario(scenario, source, ref, gains, preset_name)


def perceived_obstacles(law: type[Controller], gains: Any) -> int:
    """How many moving obstacles a camera (``[perception]``) would watch for a law with
    ``gains``: those with a ``motion`` of a ``potential_field`` law, run itself or as a
    supervisor's approach (its first resolved phase)."""
    if issubclass(law, Supervisor) and isinstance(gains, SupervisorGains) and gains.phases:
        approach = gains.phases[0]
        if approach is None:
            return 0
        law, gains = approach.law, approach.gains
    if not (issubclass(law, PotentialFieldController) and isinstance(gains, PotentialFieldGains)):
        return 0
    return sum(o.motion is not None for o in gains.obstacles)


def _perception_problems(
    law: type[Controller], gains: Any, scenario: Scenario
) -> list[tuple[str, str]]:
    """``[perception]`` needs obstacles that move, seen by a potential-field law."""
    if scenario.perception is None or perceived_obstacles(law, gains):
        return []
    return [(
        "perception",
        "a camera watches moving obstacles: it needs a potential_field law (or a supervisor "
        "whose approach is one) with an obstacle that has a motion = { waypoints = … } or "
        f"{{ velocity = … }}; {law.__name__} has none here (remove [perception], or give an "
        "obstacle a motion)",
    )]  # fmt: skip


def _arm_problems(scenario: Scenario) -> list[tuple[str, str]]:
    """The keys that do not fit the scenario's arm: one velocity window per joint; a wrist
    angle for an arm whose laws hold a wrist (the DD Arm II), a posture and ``[posture]``
    for one whose force drives every joint (the Panda)."""

    model = scenario.plant.model
    try:
        arm = arm_structure(model)
    except InputError as exc:
        return [("plant.model", str(exc))]
    n, held, problems = arm.layout.n_arm, arm.layout.held_joints, []
    cycles = scenario.sensors.velocity_cycles
    if cycles is not None and len(cycles) != n:
        problems.append(("sensors.velocity_cycles", (
            f"needs {n} cycle counts, one per joint of {model!r}; got {len(cycles)}")))  # fmt: skip
    start = scenario.start
    if held:
        wrist = list(zip(start.wrist_rad, arm.ranges[n - held :], strict=False))
        outside = [
            f"j{n - held + j + 1} {v:g} rad outside [{lo:.4g}, {hi:.4g}]"
            for j, (v, (lo, hi)) in enumerate(wrist)
            if not lo <= v <= hi
        ]
        if outside:
            problems.append(("start.wrist_rad", (
                f"outside the joints' ranges of {model!r}: {'; '.join(outside)}")))  # fmt: skip
        if start.posture_rad is not None:
            problems.append(("start.posture_rad", (
                f"{model!r} holds its wrist in joint space (start.wrist_rad): a posture is for "
                "an arm whose every joint the force drives")))  # fmt: skip
        if "posture" in scenario.model_fields_set:
            problems.append(("posture", (
                f"{model!r} holds its wrist in joint space (the laws' wrist gains): the "
                "[posture] hold is for an arm whose every joint the force drives")))  # fmt: skip
    else:
        if any(start.wrist_rad):
            problems.append(("start.wrist_rad", (
                f"{model!r} holds no wrist in joint space: its force drives every joint; set "
                "its start with start.posture_rad")))  # fmt: skip
        if start.posture_rad is not None and len(start.posture_rad) != n:
            problems.append(("start.posture_rad", (
                f"needs {n} angles, one per joint of {model!r}; got "
                f"{len(start.posture_rad)}")))  # fmt: skip
        elif start.posture_rad is not None:
            outside = [
                f"j{j + 1} {v:g} rad outside [{lo:.4g}, {hi:.4g}]"
                for j, (v, (lo, hi)) in enumerate(zip(start.posture_rad, arm.ranges, strict=True))
                if not lo <= v <= hi
            ]
            if outside:
                problems.append(("start.posture_rad", (
                    f"outside the joints' ranges of {model!r}: {'; '.join(outside)}")))  # fmt: skip
        no_wrist = (
            f"{model!r} holds no wrist in joint space: wrist gains have no effect on it; its "
            "orientation and posture are held by [posture]"
        )
        problems += [
            (f"controller.gains.{key}", no_wrist) for key in _wrist_keys(scenario.controller.gains)
        ]
    return problems


def _wrist_keys(gains: dict[str, Any], prefix: str = "") -> list[str]:
    """The dotted keys of ``gains`` (nested tables included) that set wrist gains."""
    out = []
    for key, value in gains.items():
        if isinstance(value, dict):
            out += _wrist_keys(value, f"{prefix}{key}.")
        elif key.startswith("wrist_"):
            out.append(prefix + key)
    return out


def _files_from(raw: dict[str, Any], base_dir: Path | None, source: str) -> dict[str, Any]:
    """``plant.model`` and ``plant.environment`` given as ``.xml`` paths resolve against the
    scenario's folder (made absolute), as a law file does; names resolve on the search
    path."""
    plant = raw.get("plant")
    if base_dir is None or not isinstance(plant, dict):
        return raw
    out = None
    for key in ("model", "environment"):
        value = plant.get(key)
        if isinstance(value, str) and looks_like_a_path(value, ".xml"):
            out = out or {**raw, "plant": dict(plant)}
            out["plant"][key] = beside(value, base_dir, ".xml", source, f"plant.{key}")
    return out or raw


#: The ``plant.environment_params`` keys of a hole fixture.
HOLE_KEYS = tuple(HOLE_DEFAULTS)


def _check_environment_keys(scenario: Scenario, env: EnvironmentInfo, source: str) -> None:
    """The ``plant.environment_params`` keys that apply to the environment's kind: friction,
    condim, tilt and radius to a contact-rendered surface (radius to its cylinder), mass to a
    mounted one."""
    ep = scenario.plant.environment_params
    given = ep.model_fields_set
    where = f"the {env.name!r} environment"
    problems = []
    if env.path is None:
        if given:
            key = sorted(given)[0]
            problems.append((f"plant.environment_params.{key}",
                             "free space ('none') has no surface to set it on"))  # fmt: skip
    elif env.contact:
        if "mass_kg" in given:
            problems.append(("plant.environment_params.mass_kg", (
                f"{where} is fixed geometry rendered by MuJoCo's contact: it has no moving "
                "mass (a mounted surface, soft or steel_z, has)")))  # fmt: skip
        for key in HOLE_KEYS:
            if key in given and env.fixture != CHAMFERED_HOLE:
                problems.append((f"plant.environment_params.{key}", (
                    f"sets a hole fixture's geometry (peg_hole); {where} has none")))  # fmt: skip
        if ep.radius_m is not None and env.surface_geom != "cylinder":
            problems.append(("plant.environment_params.radius_m", (
                f"sets the radius of a cylinder surface (contact_cylinder); {where}'s surface "
                f"is a {env.surface_geom or 'geom'}")))  # fmt: skip
    else:
        for key in ("friction", "condim", "tilt_deg", "radius_m", *HOLE_KEYS):
            if key in given:
                problems.append((f"plant.environment_params.{key}", (
                    f"{where} is mounted (a frictionless body on a slide joint's spring, the "
                    "thesis' reference); friction, condim, tilt and radius apply to a surface "
                    "MuJoCo's contact renders (contact_plane, contact_cylinder, ...)"
                )))  # fmt: skip
    if problems:
        raise ScenarioError(source, problems)
    if env.path is not None and env.contact:
        _warn_off_surface(scenario, env, source)


def _warn_off_surface(scenario: Scenario, env: EnvironmentInfo, source: str) -> None:
    """Warn of a start or path waypoint outside a contact-rendered surface's footprint (seen
    along its normal): the tool would leave the surface there."""
    origin, R, lo, hi = surface_footprint(env, scenario.plant.environment_params.tilt_deg)
    points = [("start.tool_world_m", scenario.start.tool_world_m)] + [
        (f"reference.path.waypoints_world_m[{i}]", w)
        for i, w in enumerate(scenario.reference.path.waypoints_world_m)
    ]
    for key, point in points:
        local = R.T @ (np.asarray(point, dtype=float) - origin)
        if np.any(local[:2] < lo - 1e-9) or np.any(local[:2] > hi + 1e-9):
            span = ", ".join(f"{axis} ∈ [{a:+.3g}, {b:+.3g}] m" for axis, a, b in
                             zip("xy", lo, hi, strict=True))  # fmt: skip
            warnings.warn(
                f"{source}: {key} = {list(point)} leaves the {env.name!r} surface ({env.path}): "
                f"it covers {span} about its origin {origin.tolist()}, and the point is at "
                f"{local[0]:+.3g}, {local[1]:+.3g} m",
                PathOffSurfaceWarning,
                stacklevel=4,
            )


def _fill_timestep(scenario: Scenario, source: str) -> Scenario:
    """The environment's recommended physics step where the scenario sets none; a warning
    where it forces a coarser one."""

    try:
        env = environment(scenario.plant.environment)
    except InputError as exc:
        raise ScenarioError(source, [("plant.environment", str(exc))]) from None
    _check_environment_keys(scenario, env, source)
    step = scenario.plant.timestep_s
    if step is None:
        plant = scenario.plant.model_copy(update={"timestep_s": env.timestep_s})
        scenario = scenario.model_copy(update={"plant": plant})
        try:  # the substep check, now that the step is known
            scenario.check_substeps()
        except ValueError as exc:
            raise ScenarioError(source, [("(top level)", str(exc))]) from None
    force = scenario.reference.force
    if (
        env.path is not None
        and force is not None
        and isinstance(force.direction, str)
        and force.direction != env.pressing_direction
    ):
        warnings.warn(
            f"{source}: reference.force.direction = {force.direction!r}, but the {env.name!r} "
            f"environment is pressed along {env.pressing_direction!r} ({env.path})",
            EnvironmentMismatchWarning,
            stacklevel=3,
        )
    if step is None:
        pass
    elif step > env.timestep_s * (1 + 1e-9):
        warnings.warn(
            f"{source}: plant.timestep_s = {step:.6g} s is coarser than the {env.name!r} "
            f"environment's recommended {env.timestep_s:.6g} s ({env.path}); its contact may "
            "chatter or be lost",
            CoarseTimestepWarning,
            stacklevel=3,
        )
    return scenario


def read_scenario(
    name_or_path: str | os.PathLike[str], overrides: Overrides
) -> tuple[Path, dict[str, Any], str]:
    path = resolve_path(name_or_path, "scenario")
    raw = apply_overrides(read_toml(path), overrides)
    texts = [text for _, _, text in override_pairs(overrides)]
    shown = ", ".join(texts[:3]) + (f" and {len(texts) - 3} more" if len(texts) > 3 else "")
    source = str(path) + (f" (with overrides: {shown})" if texts else "")
    return path, raw, source


def load_scenario(
    name_or_path: str | os.PathLike[str], overrides: Overrides = None
) -> ResolvedScenario:
    """Read, override and validate a scenario of the DD Arm II: a file, or a name on the search
    path (:mod:`ddarm.core.paths`).

    ``overrides`` is a dict of dotted keys to values (``{"duration_s": 2,
    "controller.gains.k_fi": 20.0}``) or a list of ``"KEY=VALUE"`` strings as ``--set`` takes
    them (VALUE read as TOML). A planar-arm file (``kind = "planar"``) is refused here, see
    :func:`ddarm.planar.load_planar_scenario`.
    """
    path, raw, source = read_scenario(name_or_path, overrides)
    if raw.get("kind") == "planar":
        raise ScenarioError(
            source,
            [
                (
                    "kind",
                    "a planar-arm scenario (chapter 7): run it with `ddarm run`, or load it "
                    "with ddarm.planar.load_planar_scenario and ddarm.planar.run_scenario",
                )
            ],
        )
    # a law file named by an override has no file of its own: it resolves from the current
    # folder; one the scenario file names, from the scenario's folder
    named_here = any(
        ".".join(path) in ("controller", "controller.law")
        for path, _, _ in override_pairs(overrides)
    )
    return validate_scenario(raw, source, Path.cwd() if named_here else path.parent)


def scenario_kind(name_or_path: str | os.PathLike[str]) -> str:
    """``arm`` (the DD Arm II) or ``planar`` (the chapter-7 planar arms)."""
    path = resolve_path(name_or_path, "scenario")
    return str(read_toml(path).get("kind", "arm"))


# what this module held before it was split by job, for one release
__getattr__ = moved_names(
    "ddarm.scenario.load",
    {
        "ControllerPreset": "ddarm.scenario.controllers",
        "MAX_DEPTH": "ddarm.scenario.files",
        "MAX_FILE_BYTES": "ddarm.scenario.files",
        "available_controllers": "ddarm.scenario.files",
        "available_scenarios": "ddarm.scenario.files",
        "check_depth": "ddarm.scenario.files",
        "check_nesting": "ddarm.scenario.files",
        "controller_override": "ddarm.scenario.overrides",
        "gain_problems": "ddarm.scenario.problems",
        "load_controller_preset": "ddarm.scenario.controllers",
        "parse_override": "ddarm.scenario.overrides",
        "resolve_controller": "ddarm.scenario.controllers",
        "resolve_law_class": "ddarm.scenario.controllers",
        "unknown_key": "ddarm.scenario.problems",
    },
)
