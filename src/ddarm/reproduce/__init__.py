"""Reproductions of the thesis' claims on the simulated arm: one module per chapter.

Each claim runs the scenarios it needs (runs are cached per process), compares the simulated
value with the thesis' statement, and returns a :class:`Claim`. The tests in
``tests/reproductions/`` assert each claim; ``ddarm reproduce`` prints them as a table and
writes the figures.
"""

from collections.abc import Callable

from ddarm.reproduce import assembly, ch2_3_5, ch4, ch6, ch7, ch8, contact, perception
from ddarm.reproduce import claims as _claims
from ddarm.reproduce.claims import Claim, ClaimFn, run_cached

#: Every claim by name, in chapter order: the chapter modules, listed here.
CLAIMS: dict[str, tuple[str, ClaimFn]] = {
    **ch2_3_5.CLAIMS, **ch4.CLAIMS, **ch6.CLAIMS, **ch7.CLAIMS, **ch8.CLAIMS,
    **contact.CLAIMS, **perception.CLAIMS, **assembly.CLAIMS,
}  # fmt: skip


def run_claims(target: str = "all", progress: Callable[[str], None] | None = None) -> list[Claim]:
    """Evaluate the claims of ``target``: "all", a chapter ("ch6"), a group ("contact",
    "perception", "assembly") or a figure ("fig6.13"); ``progress(name)`` is called as each one
    is done."""
    return _claims.run_claims(CLAIMS, target, progress)


def count_claims(target: str = "all") -> int:
    """How many claims ``target`` selects."""
    return len(_claims.selected(CLAIMS, target))


__all__ = [
    "CLAIMS",
    "Claim",
    "assembly",
    "ch2_3_5",
    "ch4",
    "ch6",
    "ch7",
    "ch8",
    "contact",
    "count_claims",
    "perception",
    "run_cached",
    "run_claims",
]
