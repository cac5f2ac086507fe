"""Peg-in-hole on the DD Arm II (``ddarm reproduce assembly``): each test asserts one claim of
``ddarm.reproduce.assembly`` (the insertion law within and beyond the chamfer, Whitney's jamming
from the measured force and moment, the chamfer's crossing, the physics step) and says what it
found."""

from __future__ import annotations

import pytest

from ddarm.reproduce import assembly

CLAIMS = [
    "assembly_within_chamfer",
    "assembly_spiral_search",
    "assembly_whitney_jam",
    "assembly_chamfer_crossing",
    "assembly_physics_step",
]


def test_every_assembly_claim_is_listed_here():
    """This file asserts every claim of the assembly group, and no other."""
    assert list(assembly.CLAIMS) == CLAIMS


@pytest.mark.parametrize("name", CLAIMS)
def test_assembly_claim(name):
    """The claim's own bounds (see its docstring in ddarm.reproduce.assembly)."""
    _figure, fn = assembly.CLAIMS[name]
    c = fn()
    assert c.passed, f"{c.figure} {c.claim}: simulated {c.simulated}"
