"""The web viewer in a real browser: `ddarm view --web` serves a short recording, headless
Chromium (Debian's, driven by Playwright) opens it, and the force panel is drawn: plot-coloured
pixels in its region of the screenshot, not a blank or loading page. The screenshot is kept
as a test artifact in out/test-artifacts/viewer.png."""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from ddarm.run import loop
from ddarm.scenario import load_scenario
from ddarm.viz.recording import write_recording

ARTIFACT = Path(__file__).resolve().parents[1] / "out" / "test-artifacts" / "viewer.png"
WIDTH, HEIGHT = 1400, 900
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--use-angle=swiftshader",  # the software rasterizer: no GPU here
    "--enable-unsafe-swiftshader",
    "--ignore-gpu-blocklist",
]
# the series colours of ddarm.viz.recording: measured (blue) and true (red) force
PLOT_COLOURS = np.array([(31, 119, 180), (214, 39, 40)])


def _free_port_pair() -> int:
    for _ in range(50):
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        with socket.socket() as s2:
            try:
                s2.bind(("127.0.0.1", port + 1))
            except OSError:
                continue
        return int(port)
    raise RuntimeError("no free pair of ports")


def _wait_for(port: int, timeout_s: float) -> None:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        try:
            socket.create_connection(("127.0.0.1", port), 0.5).close()
            return
        except OSError:
            time.sleep(0.3)
    raise TimeoutError(f"the web viewer did not listen on {port} within {timeout_s} s")


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def force_panel_pixels(png: bytes) -> int:
    """Pixels of the force panel (right column, top quarter, below the viewer's top bar)
    within 60 of a force series' colour."""
    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    h, w, _ = img.shape
    region = img[int(0.07 * h) : int(0.25 * h), int(0.52 * w) : int(0.98 * w)]
    dist = np.linalg.norm(region[:, :, None, :] - PLOT_COLOURS[None, None], axis=-1)
    return int(np.sum(dist.min(axis=-1) < 60))


def test_web_viewer_draws_the_force_panel(tmp_path: Path):
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    assert chromium, "Debian's chromium is needed (make test installs it: .ci/test-prerequisites)"
    sim = loop.build(load_scenario("press_soft", ["duration_s=2.0"]))
    rrd = write_recording(loop.run(sim), sim, tmp_path / "press.rrd")
    port = _free_port_pair()
    server = subprocess.Popen(
        [sys.executable, "-m", "ddarm", "view", str(rrd), "--web", "--port", str(port)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # its own process group: the viewer it starts goes with it
    )
    try:
        _wait_for(port, 60.0)
        url = f"http://127.0.0.1:{port}/?url=rerun%2Bhttp://127.0.0.1:{port + 1}/proxy"
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, headless=True, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": WIDTH, "height": HEIGHT})
            page.goto(url)
            shot, drawn, t0 = b"", 0, time.monotonic()
            while time.monotonic() - t0 < 90.0:  # the wasm viewer loads, then the data
                time.sleep(2.0)
                shot = page.screenshot()
                drawn = force_panel_pixels(shot)
                if drawn > 300:
                    time.sleep(2.0)
                    shot = page.screenshot()
                    drawn = force_panel_pixels(shot)
                    break
            browser.close()
    finally:
        server.terminate()  # ddarm view stops its rerun viewer on SIGTERM
        server.wait(timeout=20)
        time.sleep(1.0)
        orphans = _group_alive(server.pid)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(server.pid, signal.SIGKILL)  # nothing of the group outlives the test
    assert not orphans, "the rerun viewer outlived `ddarm view`"
    ARTIFACT.parent.mkdir(parents=True, exist_ok=True)
    ARTIFACT.write_bytes(shot)
    assert drawn > 300, f"force panel not drawn ({drawn} plot pixels); see {ARTIFACT}"
