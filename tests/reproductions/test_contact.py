"""Motion along surfaces MuJoCo's contact renders (``ddarm reproduce contact``): each test
asserts one claim of ``ddarm.reproduce.contact`` and says what it found."""

from __future__ import annotations

import pytest

from ddarm.reproduce import contact

CLAIMS = [
    "contact_calibration",
    "contact_sampled_limit",
    "contact_tilted_limit",
    "contact_friction",
    "contact_slide",
    "contact_slide_compensated",
    "contact_incline",
    "contact_contour_cylinder",
    "contact_step",
    "contact_fast_approach",
]


def test_every_contact_claim_is_listed_here():
    """This file asserts every claim of the contact group, and no other."""
    assert list(contact.CLAIMS) == CLAIMS


@pytest.mark.parametrize("name", CLAIMS)
def test_contact_claim(name):
    """The claim's own bounds (see its docstring in ddarm.reproduce.contact)."""
    _figure, fn = contact.CLAIMS[name]
    c = fn()
    assert c.passed, f"{c.figure} {c.claim}: simulated {c.simulated}"
