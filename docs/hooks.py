"""mkdocs hooks of the ddarm site: the generated pages and the math renderer.

- ``<!-- generated: cli -->`` becomes the command-line reference (:mod:`ddarm.cli.docs_reference`,
  typer's generator over the app itself);
- ``<!-- generated: schema -->`` becomes the scenario schema
  (:mod:`ddarm.scenario.schema_reference`, read off the pydantic models);
- ``<!-- generated: gallery -->`` becomes the reproduction gallery that ``ddarm reproduce all``
  wrote (``DDARM_GALLERY``, default ``out/reproduce``), its figures copied into the site;
- the docstrings' reST roles become plain code spans in the API reference;
- KaTeX, which renders the pages' ``$...$`` math, is served from the site itself (installed once
  with npm into ``build/katex``), so that the site reads offline; without npm the pages load it
  from a CDN instead.
"""

from __future__ import annotations

import logging
import os
import re
import shutil
import subprocess
from pathlib import Path

from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[1]
KATEX_VERSION = "0.16"
KATEX_DIR = ROOT / "build" / "katex"
KATEX_DIST = KATEX_DIR / "node_modules" / "katex" / "dist"
KATEX_CDN = f"https://cdn.jsdelivr.net/npm/katex@{KATEX_VERSION}/dist"
KATEX_INIT = """document$.subscribe(() => {
  renderMathInElement(document.body, {
    delimiters: [
      { left: "$$", right: "$$", display: true },
      { left: "$", right: "$", display: false },
      { left: "\\\\(", right: "\\\\)", display: false },
      { left: "\\\\[", right: "\\\\]", display: true },
    ],
  });
});
"""

log = logging.getLogger("mkdocs.hooks.ddarm")


def _gallery_dir() -> Path:
    return Path(os.environ.get("DDARM_GALLERY", ROOT / "out" / "reproduce"))


def _katex() -> bool:
    """KaTeX's dist folder is there (installed now with npm if need be)."""
    if (KATEX_DIST / "katex.min.js").exists():
        return True
    npm = shutil.which("npm")
    if npm is None:
        return False
    KATEX_DIR.mkdir(parents=True, exist_ok=True)
    log.info("installing KaTeX %s with npm into %s", KATEX_VERSION, KATEX_DIR)
    done = subprocess.run(
        [npm, "install", "--no-save", "--no-audit", "--no-fund", "--prefix", str(KATEX_DIR),
         f"katex@{KATEX_VERSION}"],
        capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    return done.returncode == 0 and (KATEX_DIST / "katex.min.js").exists()


def on_config(config):
    if not _katex():
        log.info("npm is not here: the pages load KaTeX from %s", KATEX_CDN)
        local = "javascripts/katex/"
        config.extra_javascript = [
            str(s).replace(local, f"{KATEX_CDN}/") for s in config.extra_javascript
        ]
        config.extra_css = [s.replace(local, f"{KATEX_CDN}/") for s in config.extra_css]
    return config


def on_files(files: Files, config) -> Files:
    files.append(File.generated(config, "javascripts/katex-init.js", content=KATEX_INIT))
    if (KATEX_DIST / "katex.min.js").exists():
        for path in sorted(KATEX_DIST.rglob("*")):
            if path.is_file() and path.suffix in {".js", ".css", ".woff2", ".woff", ".ttf"}:
                uri = "javascripts/katex/" + path.relative_to(KATEX_DIST).as_posix()
                files.append(File.generated(config, uri, abs_src_path=str(path)))
    gallery = _gallery_dir()
    if (gallery / "gallery.md").exists():
        for path in sorted(gallery.rglob("*.png")):
            uri = "gallery/" + path.relative_to(gallery).as_posix()
            files.append(File.generated(config, uri, abs_src_path=str(path)))
    return files


def _gallery_markdown() -> str:
    gallery = _gallery_dir()
    page = gallery / "gallery.md"
    if not page.exists():
        return (
            '!!! note "No reproduction run here yet"\n\n'
            "    This page is filled from what `ddarm reproduce all` writes. Run\n"
            "    `ddarm reproduce all --out out/reproduce` and build the site again\n"
            "    (`make gallery` does both); `DDARM_GALLERY=FOLDER` takes another run's folder.\n"
        )
    text = page.read_text(encoding="utf-8")
    text = re.sub(r"\A# [^\n]*\n", "", text)  # the page has its own title
    # image paths are relative to the reproduction folder; in the site they are under gallery/
    return re.sub(
        r"!\[([^\]]*)\]\(([^)]+)\)", lambda m: f"![{m.group(1)}](gallery/{m.group(2)})", text
    )


_ROLE = re.compile(r":(?:class|func|meth|mod|data|attr|exc|obj):<code>~?([^<]*)</code>")


def on_page_content(html: str, page, config, files) -> str:
    """The docstrings' reST roles (``:class:`~ddarm.errors.RunFailedError```), which the API
    reference's renderer leaves as text before the code span, become the code span alone."""
    return _ROLE.sub(lambda m: f"<code>{m.group(1)}</code>", html)


def on_page_markdown(markdown: str, page, config, files) -> str:
    if "<!-- generated: cli -->" in markdown:
        from ddarm.cli.docs_reference import cli_markdown

        markdown = markdown.replace("<!-- generated: cli -->", cli_markdown())
    if "<!-- generated: schema -->" in markdown:
        from ddarm.scenario.schema_reference import schema_markdown

        markdown = markdown.replace("<!-- generated: schema -->", schema_markdown())
    if "<!-- generated: gallery -->" in markdown:
        markdown = markdown.replace("<!-- generated: gallery -->", _gallery_markdown())
    return markdown
