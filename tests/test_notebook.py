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
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    steady = re.search(r"steady force ([\d.]+) N \(reference 20 N\)", text)
    assert steady, text
    assert (
        17.0 < float(steady.group(1)) < 21.0
    )  # integral control holds 20 N (the sensor's 18.6 N deficit is not in a closed loop)
    pngs = [o for o in outputs if "image/png" in o.get("data", {})]
    assert pngs and len(base64.b64decode(pngs[0]["data"]["image/png"])) > 10_000
    last = nb.cells[-1].outputs
    html = "".join(o.get("data", {}).get("text/html", "") for o in last)
    widget = any("application/vnd.jupyter.widget-view+json" in o.get("data", {}) for o in last)
    assert widget or ("<iframe" in html and "data-rrd=" in html), "no rerun viewer in the output"
    if not widget:
        inlined = re.search(r'data-rrd="([^"]+)"', html)
        assert inlined and len(base64.b64decode(inlined.group(1))) > 100_000  # the recording
    assert (tmp_path / "out" / "notebook_press" / "recording.rrd").stat().st_size > 100_000
