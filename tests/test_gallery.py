"""The reproduction gallery pairs each claim with its figures."""

from __future__ import annotations

from pathlib import Path

from ddarm.reproduce import Claim
from ddarm.reproduce.gallery import images_for, write_gallery


def test_gallery_pairs_claims_with_their_figures(tmp_path: Path):
    names = ["ch6_fig6_1_proportional.png", "ch6_fig6_13_impact.png", "ch7/ch7_fig7_14_trap.png"]
    images = []
    for n in names:
        p = tmp_path / n
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(b"\x89PNG")
        images.append(p)
    c61 = Claim("6.1", "P control has a steady error", "Type 0", "18.6 of 20 N", True)
    c713 = Claim("7.13-7.14", "FIRAS traps", "local minimum", "stops uphill", False)
    c_sec = Claim("§6.7.1", "sensor", "400 Hz", "400 Hz", True)
    assert images_for(c61, images) == [images[0]]  # not fig6_13
    assert images_for(c713, images) == [images[2]]
    assert images_for(c_sec, images) == []
    md, page = write_gallery([c61, c713, c_sec], images, tmp_path)
    text = md.read_text()
    assert "2 of 3 pass" in text and "FAIL" in text and "(ch6_fig6_1_proportional.png)" in text
    assert 'src="ch7/ch7_fig7_14_trap.png"' in page.read_text()
