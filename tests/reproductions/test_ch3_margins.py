"""Chapter 3: margins of chapter 3's laws on the fourth-order model.

Each claim's docstring states its tolerance.
"""

from __future__ import annotations

import pytest

from ddarm.reproduce import ch2_3_5

NAMES = [n for n, (fig, _) in ch2_3_5.CLAIMS.items() if fig.startswith("3")]


def test_chapter_claims_registered():
    """The chapter's claims are all registered."""
    assert set(NAMES) == set(
        [
            "p_margins",
            "i_margins",
            "low_pass_margins",
            "p_map",
            "i_map",
            "p_sampled_limit",
            "i_sampled_limit",
            "p_delay_budget",
            "tap_ring_prediction",
            "as_measured_variant",
        ]
    )


@pytest.mark.parametrize("name", NAMES)
def test_claim(name):
    """The thesis' number is reproduced within the stated tolerance."""
    c = ch2_3_5.CLAIMS[name][1]()
    assert c.passed, f"{c.figure} {c.claim}: thesis {c.thesis}; ddarm {c.simulated}"
