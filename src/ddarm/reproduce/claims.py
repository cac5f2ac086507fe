"""The claim registry and the per-process run cache."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache

from ddarm.results.runlog import RunLog
from ddarm.run import loop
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


#: What every run of the claims takes before its own overrides (:func:`overlay`).
_OVERLAY: list[tuple[str, ...]] = [()]


@contextmanager
def overlay(*overrides: str) -> Iterator[None]:
    """Evaluate the claims inside on another plant: every run takes ``overrides`` first
    (``ddarm reproduce --set``), the claim's own after them (so a claim's own setting wins,
    and a ``plant.variant`` fills in only what neither sets)."""
    _OVERLAY.append(tuple(overrides))
    try:
        yield
    finally:
        _OVERLAY.pop()


def overlaid(*overrides: str) -> list[str]:
    """``overrides`` after the :func:`overlay`'s: what a claim's model of a scenario (the
    sampled-data loop, the fourth-order parameters) takes, as its runs do."""
    return [*_OVERLAY[-1], *overrides]


def run_cached(scenario: str, *overrides: str) -> RunLog:
    """Run ``scenario`` with ``overrides`` once per process (after the :func:`overlay`'s)."""
    return _run(scenario, tuple(overlaid(*overrides)))


def selected(
    claims: dict[str, tuple[str, ClaimFn]], target: str = "all"
) -> dict[str, tuple[str, ClaimFn]]:
    """The claims of ``target``: "all", a chapter ("ch6") or a figure ("fig6.13")."""
    return {n: c for n, c in claims.items() if _selected(target, n, c[0])}


def run_claims(
    claims: dict[str, tuple[str, ClaimFn]],
    target: str = "all",
    progress: Callable[[str], None] | None = None,
) -> list[Claim]:
    """Evaluate the claims of ``target``: "all", a chapter ("ch6") or a figure ("fig6.13");
    ``progress(name)`` is called as each one is done."""
    out = []
    for name, (figure, fn) in selected(claims, target).items():
        out.append(_evaluate(name, figure, fn))
        if progress is not None:
            progress(name)
    return out


def _evaluate(name: str, figure: str, fn: ClaimFn) -> Claim:
    """A claim's result; one that cannot be evaluated (a metric it needs is missing on this
    plant, say) fails with the reason, and the others go on."""
    try:
        return fn()
    except Exception as exc:
        return Claim(figure, name, "", f"could not be evaluated: {type(exc).__name__}: {exc}",
                     False)  # fmt: skip


def _selected(target: str, name: str, figure: str) -> bool:
    t = target.lower()
    chapter = figure.lstrip("§").split(".")[0]
    if t == "all" or t == name or t == f"ch{chapter}":
        return True
    if not chapter.isdigit():  # a group beyond the thesis' chapters: "contact" (contact.N)
        return t == chapter
    if t.startswith("fig"):
        return t[3:] in [f.strip().split("-")[0] for f in figure.split(",")]
    return False
