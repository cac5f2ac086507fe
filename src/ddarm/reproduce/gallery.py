"""The reproduction gallery: one page with each claim beside its figures, the thesis' value,
ours, and pass or fail (``ddarm reproduce`` writes ``gallery.md`` and ``gallery.html``)."""

from __future__ import annotations

import html
import os
import re
from pathlib import Path

from ddarm.reproduce.claims import Claim


def _figure_keys(figure: str) -> list[str]:
    """ "6.1" → ["fig6_1"], "7.13-7.14" → ["fig7_13", "fig7_14"], "§6.7.1" → [],
    "contact.4" → ["contact_4"] (whose files may share a plot: contact_4_5_slide.png),
    "perception.1" → ["perception_1"]."""
    keys = []
    for part in re.split(r"[,\-]", figure):
        m = re.fullmatch(r"\s*(\d+)\.(\d+)\s*", part)
        if m:
            keys.append(f"fig{m.group(1)}_{m.group(2)}")
        g = re.fullmatch(r"\s*(contact|perception|assembly)\.(\d+)\s*", part)
        if g:
            keys.append(f"{g.group(1)}_{g.group(2)}")
    return keys


def _pattern(key: str) -> str:
    """The file-name pattern of a figure key: fig6_1 (not fig6_13), contact_5 (in
    contact_5_… or contact_4_5_…), perception_1 likewise."""
    group, _, number = key.rpartition("_")
    if group in ("contact", "perception", "assembly"):
        return rf"{group}(?:_\d+)*_{number}(?!\d)"
    return rf"{key}(?!\d)"


def images_for(claim: Claim, images: list[Path]) -> list[Path]:
    """The written figures whose names carry the claim's figure number(s)."""
    keys = _figure_keys(claim.figure)
    out = []
    for p in images:
        name = str(p).replace(os.sep, "/")
        if any(re.search(_pattern(k), name) for k in keys):
            out.append(p)
    return out


def write_gallery(claims: list[Claim], images: list[Path], out_dir: Path) -> tuple[Path, Path]:
    """``gallery.md`` and ``gallery.html`` in ``out_dir``, image paths relative to it."""
    out_dir.mkdir(parents=True, exist_ok=True)
    pngs = [p for p in images if p.suffix == ".png"]
    md = [
        "# ddarm reproductions",
        "",
        f"{sum(c.passed for c in claims)} of {len(claims)} pass.",
        "",
    ]
    rows = []
    for c in claims:
        mark = "pass" if c.passed else "FAIL"
        figs = [os.path.relpath(p, out_dir) for p in images_for(c, pngs)]
        md += [
            f"## Fig. {c.figure}: {c.claim} — {mark}",
            "",
            f"- thesis: {c.thesis}",
            f"- ddarm: {c.simulated}",
            "",
        ]
        md += [f"![Fig. {c.figure}]({f})" for f in figs] + [""]
        imgs = "".join(f'<img src="{html.escape(f)}" width="420">' for f in figs)
        colour = "#2a2" if c.passed else "#c22"
        rows.append(
            f"<tr><td>{html.escape(c.figure)}</td><td>{html.escape(c.claim)}</td>"
            f"<td>{html.escape(c.thesis)}</td><td>{html.escape(c.simulated)}</td>"
            f'<td style="color:{colour}"><b>{mark}</b></td><td>{imgs}</td></tr>'
        )
    md_path = out_dir / "gallery.md"
    md_path.write_text("\n".join(md) + "\n")
    page = (
        "<!doctype html><meta charset='utf-8'><title>ddarm reproductions</title>"
        "<style>body{font-family:sans-serif}td{vertical-align:top;padding:4px;"
        "border-bottom:1px solid #ddd}</style>"
        f"<h1>ddarm reproductions</h1><p>{sum(c.passed for c in claims)} of {len(claims)} "
        "pass.</p><table><tr><th>fig.</th><th>claim</th><th>thesis</th><th>ddarm</th>"
        f"<th></th><th>figures</th></tr>{''.join(rows)}</table>"
    )
    html_path = out_dir / "gallery.html"
    html_path.write_text(page + "\n")
    return md_path, html_path
