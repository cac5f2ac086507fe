"""The claim registry and the per-process run cache."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

from ddarm import loop
from ddarm.runlog import RunLog
from ddarm.scenario import load_scenario


@dataclass(frozen=True)
class Claim:
    """One checked statement: what the thesis says, what the simulation gives, pass/fail."""

    figure: str  # e.g. "6.1" or "§6.7.1"
    claim: str
    thesis: str
    simulated: str
    passed: bool

    def __post_init__(self) -> None:
        object.__setattr__(self, "passed", bool(self.passed))  # numpy bools print as JSON too


ClaimFn = Callable[[], Claim]


class ClaimSet(dict[str, tuple[str, ClaimFn]]):
    """One chapter module's claims by name, in the order they are defined: each module owns
    one (``CLAIMS = ClaimSet()``) and fills it with ``@CLAIMS.claim(name, figure)``; the
    package lists the chapter modules explicitly (:data:`ddarm.reproduce.CLAIMS`)."""

    def claim(self, name: str, figure: str) -> Callable[[ClaimFn], ClaimFn]:
        """Register a claim function under ``name`` for ``figure``."""

        def register(fn: ClaimFn) -> ClaimFn:
            if name in self:
                raise ValueError(f"claim {name!r} is defined twice")
            self[name] = (figure, fn)
            return fn

        return register


@lru_cache(maxsize=512)
def _run(scenario: str, overrides: tuple[str, ...]) -> RunLog:
    return loop.run(loop.build(load_scenario(scenario, list(overrides))))


def run_cached(scenario: str, *overrides: str) -> RunLog:
    """Run ``scenario`` with ``overrides`` once per process."""
    return _run(scenario, tuple(overrides))


def run_claims(claims: dict[str, tuple[str, ClaimFn]], target: str = "all") -> list[Claim]:
    """Evaluate the claims of ``target``: "all", a chapter ("ch6") or a figure ("fig6.13")."""
    return [fn() for name, (figure, fn) in claims.items() if _selected(target, name, figure)]


def _selected(target: str, name: str, figure: str) -> bool:
    t = target.lower()
    chapter = figure.lstrip("§").split(".")[0]
    if t == "all" or t == name or t == f"ch{chapter}":
        return True
    if t.startswith("fig"):
        return t[3:] in [f.strip().split("-")[0] for f in figure.split(",")]
    return False
