"""Load and validate scenarios and controller presets; apply ``--set KEY=VALUE`` overrides.

Names resolve on the search path (:mod:`ddarm.paths`); a controller's law resolves by its spec
(:mod:`ddarm.control.registry`). This layer also resolves a supervisor's phase presets into
the laws it injects (:func:`resolve_phases`): the control layer never reads files.
"""

from __future__ import annotations

import copy
import os
import re
import tomllib
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields, is_dataclass, replace
from pathlib import Path
from typing import Any

from pydantic import BaseModel, TypeAdapter, ValidationError

from ddarm import paths
from ddarm.control import (
    Controller,
    LawRef,
    Phase,
    Supervisor,
    SupervisorGains,
    make_controller,
    ref_of,
    resolve_law,
)
from ddarm.dynamics import ArmModel
from ddarm.errors import InputError, ScenarioError, UnknownNameError
from ddarm.jsonsafe import canonical_hash
from ddarm.scenario.planar import PlanarScenario, validate_planar
from ddarm.scenario.schema import Scenario
from ddarm.scenario.variants import with_variant


@dataclass(frozen=True)
class ControllerPreset:
    """A controller file: one law (a spec, see :mod:`ddarm.control.registry`), its gains and a
    one-line description."""

    name: str
    law: LawRef
    description: str
    gains: dict[str, Any]
    path: Path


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
        d["controller"] = {
            "preset": self.preset,
            **self.law.provenance(),
            "gains": gains_dict(self.gains),
        }
        return d

    def hash(self) -> str:
        """SHA-256 of the canonical JSON (:func:`~ddarm.jsonsafe.canonical_hash`)."""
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


def available_scenarios() -> dict[str, Path]:
    """Every scenario on the search path by name (:func:`ddarm.paths.available`)."""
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


def _read_toml(path: Path) -> dict[str, Any]:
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
    if text.endswith(".toml") or "/" in text:
        raise UnknownNameError(f"{kind} file", text, known)
    raise UnknownNameError(kind, text, known, paths.search_hint())


def load_controller_preset(name_or_path: str | os.PathLike[str]) -> ControllerPreset:
    """Read a controller file (``law``, ``description``, ``[gains]``); its law spec resolves
    against the file's folder."""
    path = resolve_path(name_or_path, "controller")
    raw = _read_toml(path)
    extra = set(raw) - {"law", "description", "gains"}
    if extra:
        raise ScenarioError(
            str(path),
            [(k, "unknown key; expected one of: law, description, gains") for k in sorted(extra)],
        )
    law = raw.get("law")
    if not isinstance(law, str):
        raise ScenarioError(
            str(path),
            [("law", f"expected a law name or spec (package.module:Class), got {law!r}")],
        )
    try:
        ref = resolve_law(law, path.parent)
    except InputError as exc:
        raise ScenarioError(str(path), [("law", str(exc))]) from None
    return ControllerPreset(
        path.stem, ref, str(raw.get("description", "")), raw.get("gains", {}), path
    )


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


def _problems(
    exc: ValidationError, model: type[BaseModel] | None, prefix: str = ""
) -> list[tuple[str, str]]:
    out = []
    for err in exc.errors():
        loc = tuple(err["loc"])
        joined = ".".join(str(p) for p in loc)
        key = prefix + joined if joined else prefix.rstrip(".")
        if err["type"] in ("extra_forbidden", "unexpected_keyword_argument"):
            valid = _valid_keys(model, loc[:-1]) if model else []
            msg = "unknown key" + (f"; expected one of: {', '.join(valid)}" if valid else "")
        else:
            msg = str(err["msg"]).removeprefix("Value error, ")
            if "input" in err and err["type"] != "missing" and "got" not in msg:
                msg += f" (got {err['input']!r})"
        out.append((key or "(top level)", msg))
    return out


def validate_scenario(
    raw: dict[str, Any], source: str, base_dir: Path | None = None
) -> ResolvedScenario:
    """Validate a scenario dict and resolve its controller; relative law files resolve against
    ``base_dir`` (the scenario file's folder). A ``plant.variant``'s keys apply where ``raw``
    does not set them (:mod:`ddarm.scenario.variants`)."""
    raw = _files_from(with_variant(raw, _deep_merge), base_dir, source)
    try:
        scenario = Scenario.model_validate(raw)
    except ValidationError as exc:
        raise ScenarioError(source, _problems(exc, Scenario)) from None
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
            base = _preset(c.preset, source, "controller.preset", base_dir).gains
            preset_name = c.preset
    else:
        preset = _preset(c.preset, source, "controller.preset", base_dir)
        ref, base, preset_name = preset.law, preset.gains, preset.name
    try:
        gains = _validated_gains(ref, _deep_merge(base, c.gains), source, "controller.gains")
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
    if problems:
        raise ScenarioError(source, problems)
    return ResolvedScenario(scenario, source, ref, gains, preset_name)


def _arm_problems(scenario: Scenario) -> list[tuple[str, str]]:
    """The keys that do not fit the scenario's arm: one velocity window per joint; a wrist
    angle for an arm whose laws hold a wrist (the DD Arm II), a posture and ``[posture]``
    for one whose force drives every joint (the Panda)."""
    from ddarm.plant.compose import arm_structure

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


def _looks_like_a_path(value: str, suffix: str) -> bool:
    return value.endswith(suffix) or "/" in value or "\\" in value


def _beside(value: str, base_dir: Path, suffix: str, source: str, key: str) -> str:
    """A file named in a scenario as a path: absolute, or relative to the scenario's folder
    (never to the current one); a missing file is the scenario's error at ``key``."""
    p = Path(value) if Path(value).is_absolute() else base_dir / value
    if not p.is_file():
        where = (
            "" if Path(value).is_absolute() else f" (relative to the scenario's folder {base_dir})"
        )
        raise ScenarioError(source, [(key, f"no such {suffix} file {value!r}{where}")])
    return str(p.resolve())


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
        if isinstance(value, str) and _looks_like_a_path(value, ".xml"):
            out = out or {**raw, "plant": dict(plant)}
            out["plant"][key] = _beside(value, base_dir, ".xml", source, f"plant.{key}")
    return out or raw


def _fill_timestep(scenario: Scenario, source: str) -> Scenario:
    """The environment's recommended physics step where the scenario sets none; a warning
    where it forces a coarser one."""
    from ddarm.plant.environments import (
        CoarseTimestepWarning,
        EnvironmentMismatchWarning,
        environment,
    )

    try:
        env = environment(scenario.plant.environment)
    except InputError as exc:
        raise ScenarioError(source, [("plant.environment", str(exc))]) from None
    step = scenario.plant.timestep_s
    if step is None:
        plant = scenario.plant.model_copy(update={"timestep_s": env.timestep_s})
        scenario = scenario.model_copy(update={"plant": plant})
        try:  # the substep check, now that the step is known
            scenario.check_substeps()
        except ValueError as exc:
            raise ScenarioError(source, [("(top level)", str(exc))]) from None
    force = scenario.reference.force
    if env.path is not None and force is not None and force.direction != env.pressing_direction:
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


def resolve_controller(
    spec: str, base_dir: Path | None = None, overrides: Mapping[str, Any] | None = None
) -> tuple[LawRef, Any, str | None]:
    """A controller named by one string, as ``--controller`` and ``simulate(controller=...)``
    take it: a preset name or ``.toml`` file (its law and gains), else a law spec (its default
    gains). ``overrides`` are merged into the gains. Returns (law, validated gains, preset)."""
    source = f"controller {spec!r}"
    if spec.endswith(".toml") or paths.locate("controller", spec) is not None:
        preset = _preset(spec, source, "controller")
        ref, base, name = preset.law, preset.gains, preset.name
    else:
        try:
            ref = resolve_law(spec, base_dir)
        except InputError as exc:
            raise ScenarioError(source, [("controller", str(exc))]) from None
        base, name = {}, None
    gains = _validated_gains(ref, _deep_merge(base, dict(overrides or {})), source, "gains")
    return ref, resolve_phases(gains, source, "gains"), name


def resolve_law_class(law: type[Controller]) -> tuple[LawRef, Any]:
    """A law class with its default gains, validated and (for a supervisor) its phases
    resolved, as ``simulate(controller=LawClass)`` takes it."""
    ref = ref_of(law)
    source = f"controller {law.__qualname__}"
    gains = _validated_gains(ref, {}, source, "gains")
    return ref, resolve_phases(gains, source, "gains")


def _preset(name: str, source: str, key: str, base_dir: Path | None = None) -> ControllerPreset:
    """The controller preset a scenario names at ``key``: a ``.toml`` path relative to the
    scenario's folder, or a name on the search path. Every error is the scenario's, at
    ``key``, a bad preset file's own problems included."""
    if base_dir is not None and _looks_like_a_path(name, ".toml"):
        name = _beside(name, base_dir, ".toml", source, key)
    try:
        return load_controller_preset(name)
    except UnknownNameError as exc:
        raise ScenarioError(source, [(key, str(exc))]) from None
    except ScenarioError as exc:
        raise ScenarioError(
            source, [(key, f"controller file {exc.file}: {k}: {m}") for k, m in exc.problems]
        ) from None


def resolve_phases(
    gains: Any, source: str, prefix: str = "gains", base_dir: Path | None = None
) -> Any:
    """A supervisor's gains with its phase presets resolved into :class:`Phase` objects (the
    scenario layer does this, so the supervisor never reads files); other gains unchanged."""
    if not isinstance(gains, SupervisorGains):
        return gains
    phases: list[Phase | None] = []
    for name in ("approach", "impact", "contact"):
        preset_name = getattr(gains, name)
        if not preset_name:
            if name != "impact":
                raise ScenarioError(source, [(f"{prefix}.{name}", "a controller preset is needed")])
            phases.append(None)
            continue
        sub = _preset(preset_name, source, f"{prefix}.{name}", base_dir)
        if issubclass(sub.law.cls, Supervisor):
            raise ScenarioError(
                source,
                [(f"{prefix}.{name}", f"a supervisor cannot nest another ({preset_name!r})")],
            )
        over = getattr(gains, f"{name}_gains")
        sub_gains = _validated_gains(
            sub.law, _deep_merge(sub.gains, over), source, f"{prefix}.{name}_gains"
        )
        phases.append(Phase(sub.law.cls, sub_gains, sub.law.spec, sub.name))
    return replace(gains, phases=tuple(phases))


def _validated_gains(law: LawRef, gains_raw: dict[str, Any], source: str, prefix: str) -> Any:
    if "phases" in gains_raw and issubclass(law.cls, Supervisor):
        raise ScenarioError(
            source, [(f"{prefix}.phases", "set by ddarm from approach, impact and contact")]
        )
    cls = law.cls.Gains
    unknown = _unknown_gain_keys(cls, gains_raw, prefix)
    if unknown:  # every law's gains refuse unknown keys, whether or not its Gains says so
        raise ScenarioError(source, unknown)
    wrong = _wrong_gain_types(cls, gains_raw, prefix)
    if wrong:  # TOML has types: "3" for a number is refused, not coerced (as the schema's)
        raise ScenarioError(source, wrong)
    try:
        return TypeAdapter(cls).validate_python(gains_raw)
    except ValidationError as exc:
        raise ScenarioError(source, _gain_problems(exc, cls, prefix + ".")) from None
    except (TypeError, ValueError) as exc:  # a Gains that pydantic cannot build or check
        raise ScenarioError(source, [(prefix, f"{type(exc).__name__}: {exc}")]) from None


def _unknown_gain_keys(cls: type, raw: Any, prefix: str) -> list[tuple[str, str]]:
    """Keys of ``raw`` that are not fields of the gains dataclass ``cls`` (and of its nested
    gains dataclasses), as (key path, message)."""
    if not (is_dataclass(cls) and isinstance(raw, dict)):
        return []
    import typing

    names = [f.name for f in fields(cls)]
    try:
        hints = typing.get_type_hints(cls)
    except Exception:  # unresolvable annotations: check the top level only
        hints = {}
    out: list[tuple[str, str]] = []
    for key, value in raw.items():
        if key not in names:
            out.append((f"{prefix}.{key}", f"unknown key; expected one of: {', '.join(names)}"))
        elif isinstance(hints.get(key), type):
            out += _unknown_gain_keys(hints[key], value, f"{prefix}.{key}")
    return out


def _type_problem(hint: Any, value: Any) -> str | None:
    """What is wrong with ``value`` for a field typed ``hint``, where TOML's own types say
    so: a string or a boolean for a number, a non-boolean for a boolean (None: nothing, or a
    type this check leaves to pydantic)."""
    import types
    import typing

    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in typing.get_args(hint) if a is not type(None)]
        if value is None or len(options) != 1:
            return None
        return _type_problem(options[0], value)
    if hint is bool:
        return None if isinstance(value, bool) else f"expected true or false, got {value!r}"
    if hint in (int, float):
        if isinstance(value, bool) or not isinstance(value, int | float):
            return f"expected a number, got {value!r}"
        if hint is int and not isinstance(value, int):
            return f"expected an integer, got {value!r}"
        return None
    if origin is tuple and isinstance(value, list | tuple):
        args = [a for a in typing.get_args(hint) if a is not Ellipsis]
        for i, item in enumerate(value):
            problem = _type_problem(args[min(i, len(args) - 1)], item) if args else None
            if problem:
                return f"item {i}: {problem}"
    return None


def _wrong_gain_types(cls: type, raw: Any, prefix: str) -> list[tuple[str, str]]:
    """Gain values of the wrong TOML type for the gains dataclass ``cls`` (and its nested
    gains dataclasses), as (key path, message)."""
    import typing

    if not (is_dataclass(cls) and isinstance(raw, dict)):
        return []
    try:
        hints = typing.get_type_hints(cls)
    except Exception:
        return []
    out: list[tuple[str, str]] = []
    for key, value in raw.items():
        hint = hints.get(key)
        if isinstance(hint, type) and is_dataclass(hint):
            out += _wrong_gain_types(hint, value, f"{prefix}.{key}")
        elif hint is not None and (problem := _type_problem(hint, value)):
            out.append((f"{prefix}.{key}", problem))
    return out


def _dataclass_at(cls: type, path: list[str]) -> type | None:
    """The gains dataclass that the key path (its parent's keys, list indices as digits) of
    an unknown key lands in, from ``cls`` down through nested dataclasses, tuples and
    optionals (``obstacles.1.motion`` → ObstacleMotion); None where it cannot be followed."""
    import typing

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


def _gain_problems(
    exc: ValidationError, gains_cls: type, prefix: str = "controller.gains."
) -> list[tuple[str, str]]:
    import re

    out = []
    for key, msg in _problems(exc, None, prefix):
        if msg == "unknown key":
            parts = key.removeprefix(prefix).split(".")[:-1]
            where = _dataclass_at(gains_cls, parts) or gains_cls
            msg += f"; expected one of: {', '.join(sorted(f.name for f in fields(where)))}"
        else:  # "kv_Ns_per_m must be in …" from a gains check: the field into the key path
            parts = key.removeprefix(prefix).split(".") if key != prefix.rstrip(".") else []
            where = _dataclass_at(gains_cls, [p for p in parts if p]) or gains_cls
            named = re.match(r"([A-Za-z_]\w*)((?:\.\w+)*) (must|needs|is|has) ", msg)
            if named and named.group(1) in {f.name for f in fields(where)}:
                key = f"{key}.{named.group(1)}{named.group(2)}"
                msg = msg[len(named.group(1) + named.group(2)) + 1 :]
        out.append((key, msg))
    return out


def _deep_merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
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


def _read_scenario(
    name_or_path: str | os.PathLike[str], overrides: Overrides
) -> tuple[Path, dict[str, Any], str]:
    path = resolve_path(name_or_path, "scenario")
    raw = apply_overrides(_read_toml(path), overrides)
    source = str(path) + (" (with overrides: --set, or a sweep's --grid)" if overrides else "")
    return path, raw, source


def load_scenario(
    name_or_path: str | os.PathLike[str], overrides: Overrides = None
) -> ResolvedScenario:
    """Read, override and validate a scenario of the DD Arm II: a file, or a name on the search
    path (:mod:`ddarm.paths`).

    ``overrides`` is a dict of dotted keys to values (``{"duration_s": 2,
    "controller.gains.k_fi": 20.0}``) or a list of ``"KEY=VALUE"`` strings as ``--set`` takes
    them (VALUE read as TOML). A planar-arm file (``kind = "planar"``) is refused here, see
    :func:`load_planar_scenario`.
    """
    path, raw, source = _read_scenario(name_or_path, overrides)
    if raw.get("kind") == "planar":
        raise ScenarioError(
            source,
            [
                (
                    "kind",
                    "a planar-arm scenario (chapter 7): run it with `ddarm run`, or load it "
                    "with ddarm.scenario.load_planar_scenario and ddarm.planar.run_scenario",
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
    return str(_read_toml(path).get("kind", "arm"))


def load_planar_scenario(
    name_or_path: str | os.PathLike[str], overrides: Overrides = None
) -> PlanarScenario:
    """Read, override and validate a planar-arm scenario file (``kind = "planar"``)."""
    _, raw, source = _read_scenario(name_or_path, overrides)
    return validate_planar(raw, source)
