"""The documentation site: it builds with ``mkdocs build --strict``; its generated references hold
every command and every scenario key; the gallery page is what ``ddarm reproduce`` wrote; every
page's code examples run as written; and headless Chromium shows its pages with the math
rendered (screenshots kept in out/test-artifacts/docs-*.png).

The examples' conventions (the site's own pages say the same to whoever writes one):
``python`` blocks run in page order, in one namespace per page, in an empty folder; ``bash``
blocks run line by line there with ``ddarm`` on PATH; a block with ``title="FILE"`` is written to
FILE instead of run; ``text``, ``console``, ``json`` and untitled ``toml`` blocks are shown only;
``<!-- no-test: REASON -->`` on the line before a fence exempts it, with its reason.
"""

from __future__ import annotations

import functools
import http.server
import os
import re
import shutil
import subprocess
import sys
import threading
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
ARTIFACTS = ROOT / "out" / "test-artifacts"
BIN = Path(sys.executable).parent
PAGES = [*sorted(p for p in DOCS.rglob("*.md")), ROOT / "README.md"]
FENCE = re.compile(
    r"^(?P<skip><!-- no-test: (?P<why>[^>]+?) -->\n)?"
    r"(?P<indent>[ ]*)```(?P<lang>[\w-]*)(?P<attrs>[^\n]*)\n"
    r"(?P<body>.*?)^(?P=indent)```[ ]*$",
    re.M | re.S,
)
RUN = {"python", "bash", "sh"}
SHOWN = {"text", "console", "json", "toml", "ini", "xml", "yaml", "", "mermaid", "csv"}


@dataclass(frozen=True)
class Block:
    page: Path
    line: int
    lang: str
    title: str | None
    body: str
    skipped: str | None


def blocks(page: Path) -> list[Block]:
    text = page.read_text(encoding="utf-8")
    out = []
    for m in FENCE.finditer(text):
        title = re.search(r'title="([^"]+)"', m.group("attrs"))
        indent = len(m.group("indent"))
        body = "\n".join(line[indent:] for line in m.group("body").splitlines()) + "\n"
        out.append(
            Block(
                page=page,
                line=text[: m.start()].count("\n") + 1,
                lang=m.group("lang"),
                title=title.group(1) if title else None,
                body=body,
                skipped=m.group("why"),
            )
        )
    return out


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{BIN}{os.pathsep}{env.get('PATH', '')}"
    env["MPLBACKEND"] = "Agg"
    env.pop("DDARM_PATH", None)
    return env


def test_every_fence_is_of_a_known_kind():
    """A code block is run, written to a file or shown: a language the test does not know is a
    page that would silently never be checked."""
    unknown = [
        f"{b.page.relative_to(ROOT)}:{b.line} ```{b.lang}"
        for p in PAGES
        for b in blocks(p)
        if b.title is None and b.lang not in RUN | SHOWN
    ]
    assert not unknown, unknown


def _runnable(page: Path) -> bool:
    return any(b.skipped is None and b.title is None and b.lang in RUN for b in blocks(page))


EXAMPLES = [p for p in PAGES if _runnable(p)]


def test_the_site_has_examples_to_run():
    """The tutorials and guides are what a reader types: each has examples the test runs."""
    names = {str(p.relative_to(DOCS)) for p in EXAMPLES if p.is_relative_to(DOCS)}
    for page in ("getting-started.md", "tutorials/own-controller.md",
                 "tutorials/own-environment.md", "tutorials/own-sensor.md",
                 "tutorials/cluster-sweep.md", "guide/python-api.md"):  # fmt: skip
        assert page in names, page


@pytest.mark.parametrize("page", EXAMPLES, ids=[str(p.relative_to(ROOT)) for p in EXAMPLES])
def test_the_pages_code_examples_run(page: Path, tmp_path: Path, monkeypatch):
    """Each page's examples run from an empty folder as a reader would type them."""
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    monkeypatch.delenv("DDARM_PATH", raising=False)
    namespace: dict[str, object] = {"__name__": "__main__"}
    ran = 0
    for b in blocks(page):
        where = f"{page.relative_to(ROOT)}:{b.line}"
        if b.skipped is not None:
            assert len(b.skipped.strip()) > 5, f"{where}: a no-test marker needs its reason"
            continue
        if b.title is not None:
            target = tmp_path / b.title
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(b.body, encoding="utf-8")
        elif b.lang == "python":
            exec(compile(b.body, where, "exec"), namespace)
            ran += 1
        elif b.lang in ("bash", "sh"):
            done = subprocess.run(
                ["bash", "-e", "-o", "pipefail", "-c", b.body],
                cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=300,
            )  # fmt: skip
            assert done.returncode == 0, (
                f"{where}: exit {done.returncode}\n{b.body}\n--- stderr:\n{done.stderr[-3000:]}"
            )
            ran += 1
    assert ran > 0


def test_the_conventions_themselves(tmp_path: Path):
    """The parser finds a skipped, a titled, an indented and a shown block for what they are."""
    page = tmp_path / "p.md"
    page.write_text(
        "<!-- no-test: needs a cluster -->\n```bash\nray start --head\n```\n\n"
        '```python title="law.py"\nX = 1\n```\n\n'
        "!!! note\n\n    ```python\n    y = 2\n    ```\n\n```text\nout\n```\n",
        encoding="utf-8",
    )
    got = blocks(page)
    assert [(b.lang, b.title, b.skipped) for b in got] == [
        ("bash", None, "needs a cluster"),
        ("python", "law.py", None),
        ("python", None, None),
        ("text", None, None),
    ]
    assert got[2].body == "y = 2\n"


# ---- the site -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The site built with --strict into a temporary folder, its gallery from a real (one-figure)
    reproduction run."""
    tmp = tmp_path_factory.mktemp("docs")
    gallery = tmp / "reproduce"
    subprocess.run(
        [str(BIN / "ddarm"), "reproduce", "fig6.13", "--out", str(gallery)],
        env=_env(), capture_output=True, text=True, timeout=300, check=True,
    )  # fmt: skip
    out = tmp / "site"
    env = _env() | {"DDARM_GALLERY": str(gallery), "NO_MKDOCS_2_WARNING": "1"}
    done = subprocess.run(
        [str(BIN / "mkdocs"), "build", "--strict", "--site-dir", str(out)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, f"mkdocs build --strict failed:\n{done.stderr[-5000:]}"
    return out


def test_the_cli_reference_names_every_command_and_option(site: Path):
    """Generated from the typer app: each command's section, each of its options."""
    import typer.main

    from ddarm.cli.app import app

    page = (site / "reference" / "cli" / "index.html").read_text(encoding="utf-8")
    command = typer.main.get_command(app)
    for name, sub in command.commands.items():  # type: ignore[attr-defined]
        assert f"ddarm {name}" in page, name
        for param in sub.params:
            for opt in param.opts:
                if opt.startswith("--"):
                    assert opt in page, f"ddarm {name} {opt}"


def test_the_schema_reference_has_every_key_with_its_range_and_default(site: Path):
    """Generated from the pydantic models: every key path, and a bounded key's range and
    default as the model holds them."""
    from ddarm.scenario.schema_reference import keys

    page = (site / "reference" / "schema" / "index.html").read_text(encoding="utf-8")
    sections = keys()
    n = 0
    for _, _, rows in sections:
        for k in rows:
            assert f"<code>{k.path.rsplit('.', 1)[-1]}</code>" in page, k.path
            n += 1
    assert n >= 70  # the schema has 78 keys today: the walk reached the nested tables
    rows = {k.path: k for _, _, rs in sections for k in rs}
    assert rows["sensors.force_rate_hz"].range == "[1, 10000]"
    assert rows["sensors.force_rate_hz"].default == "400"
    assert rows["sensors.force_rate_hz"].unit == "Hz"
    assert rows["reference.force.segments[].force_N"].range == "[-500, 500]"
    assert rows["duration_s"].default == "required"
    assert rows["duration_s"].range == "(0, 1e+06]"


def test_the_gallery_page_is_what_reproduce_wrote(site: Path):
    """The reproduction run's claim and its figure, copied into the site."""
    page = (site / "gallery" / "index.html").read_text(encoding="utf-8")
    assert re.search(r"Fig\. 6\.13: [^<]* — pass", page), "the claim's heading with its result"
    figure = site / "gallery" / "ch6_fig6_13_impact_transition.png"
    assert figure.stat().st_size > 10_000


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format: str, *args: object) -> None:
        pass


def _serve(folder: Path) -> tuple[http.server.ThreadingHTTPServer, str]:
    handler = functools.partial(_QuietHandler, directory=str(folder))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, f"http://127.0.0.1:{server.server_address[1]}"


def test_the_site_in_a_browser(site: Path):
    """Headless Chromium shows the home page, a theory page with its equations typeset by
    KaTeX, and the schema reference; screenshots in out/test-artifacts/docs-*.png."""
    from playwright.sync_api import sync_playwright
    from test_viewer_browser import CHROMIUM_ARGS

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    assert chromium, "Debian's chromium is needed (make test installs it: .ci/test-prerequisites)"
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    server, url = _serve(site)
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, headless=True, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            shots = {
                "docs-home.png": "/",
                "docs-theory-plant.png": "/theory/plant/",
                "docs-schema.png": "/reference/schema/",
                "docs-gallery.png": "/gallery/",
            }
            typeset = 0
            for name, path in shots.items():
                page.goto(url + path, wait_until="networkidle")
                assert "ddarm" in page.title(), f"{path}: {page.title()!r}"
                if path.startswith("/theory"):
                    page.wait_for_selector(".katex", timeout=15_000)
                    typeset = page.locator(".katex").count()
                page.screenshot(path=str(ARTIFACTS / name))
            browser.close()
    finally:
        server.shutdown()
        server.server_close()
    assert typeset > 10, f"the plant page's math was not typeset ({typeset} KaTeX spans)"
