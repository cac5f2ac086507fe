"""A scenario's controller: presets (``controllers/*.toml``) read and found, a law and its gains
resolved (gains validated by pydantic against the law's ``Gains``), and a supervisor's phase
presets resolved into the laws it is handed: the control layer never reads files."""

from __future__ import annotations

import os
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, fields, is_dataclass, replace
from pathlib import Path
from typing import Any

from pydantic import TypeAdapter, ValidationError

from ddarm.control import (
    Controller,
    LawRef,
    Phase,
    Supervisor,
    SupervisorGains,
    ref_of,
    resolve_law,
)
from ddarm.core import paths
from ddarm.errors import InputError, ScenarioError, UnknownNameError
from ddarm.scenario.files import beside, looks_like_a_path, read_toml, resolve_path
from ddarm.scenario.overrides import deep_merge
from ddarm.scenario.problems import gain_problems, unknown_key


@dataclass(frozen=True)
class ControllerPreset:
    """A controller file: one law (a spec, see :mod:`ddarm.control.registry`), its gains and a
    one-line description."""

    name: str
    law: LawRef
    description: str
    gains: dict[str, Any]
    path: Path


def load_controller_preset(name_or_path: str | os.PathLike[str]) -> ControllerPreset:
    """Read a controller file (``law``, ``description``, ``[gains]``); its law spec resolves
    against the file's folder."""
    path = resolve_path(name_or_path, "controller")
    raw = read_toml(path)
    extra = set(raw) - {"law", "description", "gains"}
    if extra:
        raise ScenarioError(
            str(path),
            [(k, unknown_key(k, ["description", "gains", "law"])) for k in sorted(extra)],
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


def resolve_controller(
    spec: str, base_dir: Path | None = None, overrides: Mapping[str, Any] | None = None
) -> tuple[LawRef, Any, str | None]:
    """A controller named by one string, as ``--controller`` and ``simulate(controller=...)``
    take it: a preset name or ``.toml`` file (its law and gains), else a law spec (its default
    gains). ``overrides`` are merged into the gains. Returns (law, validated gains, preset)."""
    source = f"controller {spec!r}"
    if spec.endswith(".toml") or paths.locate("controller", spec) is not None:
        preset = find_preset(spec, source, "controller")
        ref, base, name = preset.law, preset.gains, preset.name
    else:
        try:
            ref = resolve_law(spec, base_dir)
        except InputError as exc:
            raise ScenarioError(source, [("controller", str(exc))]) from None
        base, name = {}, None
    gains = validated_gains(ref, deep_merge(base, dict(overrides or {})), source, "gains")
    return ref, resolve_phases(gains, source, "gains"), name


def resolve_law_class(law: type[Controller]) -> tuple[LawRef, Any]:
    """A law class with its default gains, validated and (for a supervisor) its phases
    resolved, as ``simulate(controller=LawClass)`` takes it."""
    ref = ref_of(law)
    source = f"controller {law.__qualname__}"
    gains = validated_gains(ref, {}, source, "gains")
    return ref, resolve_phases(gains, source, "gains")


def find_preset(name: str, source: str, key: str, base_dir: Path | None = None) -> ControllerPreset:
    """The controller preset a scenario names at ``key``: a ``.toml`` path relative to the
    scenario's folder, or a name on the search path. Every error is the scenario's, at
    ``key``, a bad preset file's own problems included."""
    if base_dir is not None and looks_like_a_path(name, ".toml"):
        name = beside(name, base_dir, ".toml", source, key)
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
        sub = find_preset(preset_name, source, f"{prefix}.{name}", base_dir)
        if issubclass(sub.law.cls, Supervisor):
            raise ScenarioError(
                source,
                [(f"{prefix}.{name}", f"a supervisor cannot nest another ({preset_name!r})")],
            )
        over = getattr(gains, f"{name}_gains")
        sub_gains = validated_gains(
            sub.law, deep_merge(sub.gains, over), source, f"{prefix}.{name}_gains"
        )
        phases.append(Phase(sub.law.cls, sub_gains, sub.law.spec, sub.name, sub.law))
    return replace(gains, phases=tuple(phases))


def validated_gains(law: LawRef, gains_raw: dict[str, Any], source: str, prefix: str) -> Any:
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
        raise ScenarioError(source, gain_problems(exc, cls, prefix + ".")) from None
    except (TypeError, ValueError) as exc:  # a Gains that pydantic cannot build or check
        raise ScenarioError(source, [(prefix, f"{type(exc).__name__}: {exc}")]) from None


def _unknown_gain_keys(cls: type, raw: Any, prefix: str) -> list[tuple[str, str]]:
    """Keys of ``raw`` that are not fields of the gains dataclass ``cls`` (and of its nested
    gains dataclasses), as (key path, message)."""
    if not (is_dataclass(cls) and isinstance(raw, dict)):
        return []

    names = [f.name for f in fields(cls)]
    try:
        hints = typing.get_type_hints(cls)
    except Exception:  # unresolvable annotations: check the top level only
        hints = {}
    out: list[tuple[str, str]] = []
    for key, value in raw.items():
        if key not in names:
            out.append((f"{prefix}.{key}", unknown_key(key, names)))
        elif isinstance(hints.get(key), type):
            out += _unknown_gain_keys(hints[key], value, f"{prefix}.{key}")
    return out


def _type_problem(hint: Any, value: Any) -> str | None:
    """What is wrong with ``value`` for a field typed ``hint``, where TOML's own types say
    so: a string or a boolean for a number, a non-boolean for a boolean (None: nothing, or a
    type this check leaves to pydantic)."""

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
