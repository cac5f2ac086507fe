"""The example notebook, examples/reading_a_run.ipynb, executed from an empty folder as a reader
would run it (nbclient, the engine nbmake runs on): every cell runs without error, the plot is a
figure, and the last cell's output is rerun's viewer with the run's recording inlined."""

from __future__ import annotations

import base64
import re
from pathlib import Path

import nbformat
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "reading_a_run.ipynb"


def test_the_notebook_runs_and_shows_its_run(tmp_path: Path):
    """Every cell runs; the printed steady force is the open-loop press's; the plot is a PNG;
    the last output is rerun's viewer, the widget or the HTML viewer with the recording
    inlined (its base64 payload the size of the .rrd the run wrote)."""
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    steady = re.search(r"steady force ([\d.]+) N \(reference 20 N\)", text)
    assert steady, text
    # the open-loop press of §2.7.4: 20 N commanded gives the real arm's 18.6 N (torque scale
    # 0.97, the model's extra tool mass); ddarm's measured steady force is 18.69 N
    assert abs(float(steady.group(1)) - 18.6) < 0.3
    pngs = [o for o in outputs if "image/png" in o.get("data", {})]
    assert pngs and len(base64.b64decode(pngs[0]["data"]["image/png"])) > 10_000
    last = nb.cells[-1].outputs
    html = "".join(o.get("data", {}).get("text/html", "") for o in last)
    widget = any("application/vnd.jupyter.widget-view+json" in o.get("data", {}) for o in last)
    assert widget or ("<iframe" in html and "data-rrd=" in html), "no rerun viewer in the output"
    rrd = (tmp_path / "out" / "notebook_press" / "recording.rrd").stat().st_size
    assert rrd > 100_000
    if not widget:  # the whole recording travels in the page
        inlined = re.search(r'data-rrd="([^"]+)"', html)
        assert inlined and len(base64.b64decode(inlined.group(1))) >= rrd
