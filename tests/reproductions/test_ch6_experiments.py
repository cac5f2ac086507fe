"""Chapter 6 on the simulated arm: each test asserts one claim of ``ddarm.reproduce.ch6``.

The claim functions hold the numbers, tolerances and the thesis' statements; where the
simulation departs from the thesis their docstrings say so (velocity window, PD, low-pass).
"""

from __future__ import annotations

import pytest

from ddarm.reproduce import CLAIMS, run_claims
from ddarm.reproduce import ch6 as _ch6  # noqa: F401 - registers the claims

NAMES = [n for n, (fig, _) in CLAIMS.items()]


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_chapter6_claim(name):
    """The simulated arm shows the behaviour chapter 6 reports (see the claim's docstring)."""
    _, fn = CLAIMS[name]
    c = fn()
    assert c.passed, f"{c.figure} {c.claim}: thesis {c.thesis}; simulated {c.simulated}"


def test_claims_select_by_figure():
    """`reproduce fig6.13` selects only that figure's claims."""
    assert [c.figure for c in run_claims("fig6.13")] == ["6.13"]
