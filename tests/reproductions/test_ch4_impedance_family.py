"""§4.7 on the simulated arm: each test asserts one claim of ``ddarm.reproduce.ch4``
(accommodation control gives no stiffness and carries a PI law; stiffness control holds a
stiffness, not a force), on the soft and the steel surface."""

from __future__ import annotations

import pytest

from ddarm.reproduce import ch4

NAMES = list(ch4.CLAIMS)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_chapter4_claim(name):
    """The law shows the behaviour §4.7 derives for it (see the claim's docstring)."""
    _, fn = ch4.CLAIMS[name]
    c = fn()
    assert c.passed, f"{c.figure} {c.claim}: thesis {c.thesis}; simulated {c.simulated}"


def test_chapter4_selects_by_chapter():
    from ddarm.reproduce import count_claims

    assert count_claims("ch4") == len(NAMES) == 4
