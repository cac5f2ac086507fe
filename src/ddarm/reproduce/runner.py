"""A reproduction as ``ddarm reproduce`` runs it: the claims of a target, their figures and the
gallery, written into a folder of ddarm's (staged beside it, joined to it at the end)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from ddarm.errors import InputError
from ddarm.reproduce import count_claims, run_claims
from ddarm.reproduce.claims import Claim, overlay
from ddarm.reproduce.figures import analysis_figures, figure_scenarios, write_figure
from ddarm.reproduce.gallery import write_gallery
from ddarm.results import outputs
from ddarm.scenario import load_scenario


@dataclass(frozen=True)
class Reproduction:
    """The claims, the figures written and the gallery's pages (Markdown, HTML)."""

    claims: list[Claim]
    figures: list[Path]
    gallery: tuple[Path, Path] | None

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.claims)


def steps(target: str, figures: bool) -> int:
    """How many steps :func:`reproduce` reports: a claim, a figure, the analysis figures."""
    drawn = figure_scenarios(target) if figures else []
    return count_claims(target) + len(drawn) + (1 if figures else 0)


def reproduce(
    target: str,
    out: Path,
    *,
    figures: bool = True,
    force: bool = False,
    sets: Sequence[str] = (),
    progress: Callable[[], None] | None = None,
) -> Reproduction:
    """Evaluate the claims of ``target`` ("all", a chapter, a figure) with ``sets`` over every
    arm run and model they make; with ``figures``, write their figures and the gallery into
    ``out`` (a folder ddarm writes only its own files into). ``progress()`` is called after
    each step (:func:`steps`)."""
    if sets:  # a bad value: refused before any claim
        load_scenario("press_soft", list(sets))
    step = progress or (lambda: None)
    staged = outputs.stage(out, force) if figures else None  # ddarm's before the claims run
    written: list[Path] = []
    try:
        with overlay(*sets):
            claims = run_claims(target, lambda _name: step())
            if not claims:
                raise InputError(
                    f"no claims for {target!r}; expected all, ch2, ch3, ch4, ch5, ch6, ch7, "
                    "ch8, contact, perception, assembly or e.g. fig6.13"
                )
            if staged is not None:
                for name in figure_scenarios(target):
                    written.append(write_figure(name, staged))
                    step()
                written += analysis_figures(target, staged)
                step()
    except BaseException:
        if staged is not None:
            outputs.discard(staged)
        raise
    if staged is None:
        return Reproduction(claims, written, None)
    with outputs.filling(staged, out, force, merge=True):
        gallery = write_gallery(claims, written, staged)
    md, page = (out / p.relative_to(staged) for p in gallery)
    return Reproduction(claims, [out / p.relative_to(staged) for p in written], (md, page))
