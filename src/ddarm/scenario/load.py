"""Load and validate scenarios and controller presets; apply ``--set KEY=VALUE`` overrides."""

from __future__ import annotations

import copy
import hashlib
import json
import tomllib
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, TypeAdapter, ValidationError

from ddarm.control import LAWS, Controller, make_controller
from ddarm.dynamics import ArmModel
from ddarm.errors import ScenarioError, UnknownNameError
from ddarm.paths import CONTROLLERS_DIR, SCENARIOS_DIR
from ddarm.scenario.planar import PlanarScenario, validate_planar
from ddarm.scenario.schema import Scenario


@dataclass(frozen=True)
class ControllerPreset:
    """A controller file: one law, its gains and a one-line description."""

    name: str
    law: str
    description: str
    gains: dict[str, Any]
    path: Path


@dataclass(frozen=True)
class ResolvedScenario:
    """A validated scenario with its controller's law and gains resolved."""

    scenario: Scenario
    source: str
    law: str
    gains: Any  # the law's frozen gains dataclass

    def make_controller(self, arm: ArmModel | None = None) -> Controller:
        """The scenario's controller at its loop rate, using ``arm`` as its model."""
        return make_controller(self.law, self.gains, 1.0 / self.scenario.loop.rate_hz, arm)

    def as_dict(self) -> dict[str, Any]:
        """The resolved scenario as plain data (JSON-serialisable)."""
        d = self.scenario.model_dump(mode="json")
        d["controller"] = {
            "preset": self.scenario.controller.preset,
            "law": self.law,
            "gains": asdict(self.gains),
        }
        return d

    def hash(self) -> str:
        """SHA-256 of the resolved scenario's canonical JSON."""
        text = json.dumps(self.as_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


def available_scenarios() -> dict[str, Path]:
    return {p.stem: p for p in sorted(SCENARIOS_DIR.glob("*.toml"))}


def available_controllers() -> dict[str, Path]:
    return {p.stem: p for p in sorted(CONTROLLERS_DIR.glob("*.toml"))}


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(str(path), [("(file)", f"not valid TOML: {exc}")]) from exc


def resolve_path(name_or_path: str | Path, kind: str, known: dict[str, Path]) -> Path:
    """A file path, or the name of a shipped file of ``kind``."""
    p = Path(name_or_path)
    if p.is_file():
        return p
    if str(name_or_path) in known:
        return known[str(name_or_path)]
    if p.suffix == ".toml" or "/" in str(name_or_path):
        raise UnknownNameError(f"{kind} file", str(name_or_path), known)
    raise UnknownNameError(kind, str(name_or_path), known)


def load_controller_preset(name_or_path: str | Path) -> ControllerPreset:
    """Read a controller file (``law``, ``description``, ``[gains]``)."""
    path = resolve_path(name_or_path, "controller", available_controllers())
    raw = _read_toml(path)
    extra = set(raw) - {"law", "description", "gains"}
    if extra:
        raise ScenarioError(
            str(path),
            [(k, "unknown key; expected one of: law, description, gains") for k in sorted(extra)],
        )
    law = raw.get("law")
    if law not in LAWS:
        raise ScenarioError(str(path), [("law", f"expected one of {', '.join(LAWS)}, got {law!r}")])
    return ControllerPreset(
        path.stem, law, str(raw.get("description", "")), raw.get("gains", {}), path
    )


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
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    return key.split("."), parsed


def apply_overrides(raw: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """A copy of ``raw`` with each ``KEY=VALUE`` override set."""
    out = copy.deepcopy(raw)
    for text in overrides:
        path, value = parse_override(text)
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
        key = prefix + ".".join(str(p) for p in loc)
        if err["type"] in ("extra_forbidden", "unexpected_keyword_argument"):
            valid = _valid_keys(model, loc[:-1]) if model else []
            msg = "unknown key" + (f"; expected one of: {', '.join(valid)}" if valid else "")
        else:
            msg = str(err["msg"]).removeprefix("Value error, ")
            if "input" in err and err["type"] != "missing" and "got" not in msg:
                msg += f" (got {err['input']!r})"
        out.append((key or "(top level)", msg))
    return out


def validate_scenario(raw: dict[str, Any], source: str) -> ResolvedScenario:
    """Validate a scenario dict and resolve its controller."""
    try:
        scenario = Scenario.model_validate(raw)
    except ValidationError as exc:
        raise ScenarioError(source, _problems(exc, Scenario)) from None
    try:
        preset = load_controller_preset(scenario.controller.preset)
    except UnknownNameError as exc:
        raise ScenarioError(source, [("controller.preset", str(exc))]) from None
    law, gains = _validated_gains(preset, scenario.controller.gains, source, "controller.gains.")
    if law == "supervisor":  # check the presets it names, and their overrides, now
        for phase in ("approach", "impact", "contact"):
            name = getattr(gains, phase)
            if not name:
                continue
            try:
                sub = load_controller_preset(name)
            except UnknownNameError as exc:
                raise ScenarioError(source, [(f"controller.gains.{phase}", str(exc))]) from None
            _validated_gains(
                sub, getattr(gains, f"{phase}_gains"), source, f"controller.gains.{phase}_gains."
            )
    return ResolvedScenario(scenario, source, law, gains)


def _validated_gains(
    preset: ControllerPreset, overrides: dict[str, Any], source: str, prefix: str
) -> tuple[str, Any]:
    gains_raw = _deep_merge(preset.gains, overrides)
    cls = LAWS[preset.law].Gains  # type: ignore[attr-defined]
    try:
        return preset.law, TypeAdapter(cls).validate_python(gains_raw)
    except ValidationError as exc:
        raise ScenarioError(source, _gain_problems(exc, cls, prefix)) from None


def resolve_preset(name: str, overrides: dict[str, Any] | None = None) -> tuple[str, Any]:
    """The law and validated gains of controller preset ``name`` with ``overrides``."""
    preset = load_controller_preset(name)
    return _validated_gains(preset, overrides or {}, str(preset.path), "gains.")


def _gain_problems(
    exc: ValidationError, gains_cls: type, prefix: str = "controller.gains."
) -> list[tuple[str, str]]:
    fields = sorted(getattr(gains_cls, "__dataclass_fields__", {}))
    out = []
    for key, msg in _problems(exc, None, prefix):
        if msg == "unknown key":
            msg += f"; expected one of: {', '.join(fields)}"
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


def load_scenario(name_or_path: str | Path, overrides: list[str] | None = None) -> ResolvedScenario:
    """Read, override and validate a scenario file (or a shipped scenario by name) of the
    DD Arm II; a planar-arm file (``kind = "planar"``) is refused here, see
    :func:`load_planar_scenario`."""
    path = resolve_path(name_or_path, "scenario", available_scenarios())
    raw = apply_overrides(_read_toml(path), overrides or [])
    source = str(path) + (" (with --set overrides)" if overrides else "")
    if raw.get("kind") == "planar":
        raise ScenarioError(source, [("kind", "a planar-arm scenario; load_planar_scenario")])
    return validate_scenario(raw, source)


def scenario_kind(name_or_path: str | Path) -> str:
    """``arm`` (the DD Arm II) or ``planar`` (the chapter-7 planar arms)."""
    path = resolve_path(name_or_path, "scenario", available_scenarios())
    return str(_read_toml(path).get("kind", "arm"))


def load_planar_scenario(
    name_or_path: str | Path, overrides: list[str] | None = None
) -> PlanarScenario:
    """Read, override and validate a planar-arm scenario file (``kind = "planar"``)."""
    path = resolve_path(name_or_path, "scenario", available_scenarios())
    raw = apply_overrides(_read_toml(path), overrides or [])
    source = str(path) + (" (with --set overrides)" if overrides else "")
    return validate_planar(raw, source)
