"""Chapters 2, 3 and 5: identification, margins and impact analysis against the thesis
(each claim's docstring states its tolerance)."""

from __future__ import annotations

import pytest

from ddarm.reproduce import CLAIMS
from ddarm.reproduce import ch2_3_5 as _chapters  # noqa: F401 - registers the claims

NAMES = [n for n, (fig, _) in CLAIMS.items() if fig[0] in "235"]


@pytest.mark.parametrize("name", NAMES)
def test_analysis_claim(name):
    """The model or the simulated tap test gives the thesis' number within the stated tolerance."""
    c = CLAIMS[name][1]()
    assert c.passed, f"{c.figure} {c.claim}: thesis {c.thesis}; ddarm {c.simulated}"


def test_all_analysis_claims_registered():
    """Identification, three margin claims and two impact claims are registered."""
    assert set(NAMES) == {
        "tap_identification",
        "p_margins",
        "i_margins",
        "low_pass_margins",
        "impact_double_root",
        "impact_closest_approach",
    }
