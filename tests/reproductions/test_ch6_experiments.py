"""Chapter 6 on the simulated arm: each test asserts one claim of ``ddarm.reproduce.ch6``.

The claim functions hold the numbers, tolerances and the thesis' statements; where the
simulation departs from the thesis their docstrings say so (velocity window, PD, low-pass).
"""

from __future__ import annotations

import pytest

from ddarm.reproduce import ch6, run_claims

NAMES = [n for n, (fig, _) in ch6.CLAIMS.items()]


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_chapter6_claim(name):
    """The simulated arm shows the behaviour chapter 6 reports (see the claim's docstring)."""
    _, fn = ch6.CLAIMS[name]
    c = fn()
    assert c.passed, f"{c.figure} {c.claim}: thesis {c.thesis}; simulated {c.simulated}"


def test_claims_select_by_figure():
    """`reproduce fig6.13` selects only that figure's claims."""
    assert [c.figure for c in run_claims("fig6.13")] == ["6.13"]


def test_the_claim_registry_lists_every_chapter_once():
    """ddarm.reproduce.CLAIMS is the chapter modules' claims and the contact, perception and
    assembly groups', listed explicitly: none lost, none twice, whatever was imported before."""
    from ddarm.reproduce import CLAIMS, assembly, ch2_3_5, ch4, ch6, ch7, ch8, contact, perception

    chapters = [ch2_3_5.CLAIMS, ch4.CLAIMS, ch6.CLAIMS, ch7.CLAIMS, ch8.CLAIMS, contact.CLAIMS,
                perception.CLAIMS, assembly.CLAIMS]  # fmt: skip
    assert len(CLAIMS) == sum(len(c) for c in chapters)
    assert list(CLAIMS) == [n for c in chapters for n in c]
