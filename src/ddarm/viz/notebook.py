"""A run's rerun recording inline in a Jupyter notebook.

:func:`show_recording` loads a ``.rrd`` file (``ddarm run --rrd``) into a recording stream and
shows it with rerun's notebook viewer. Where the ``rerun-notebook`` widget of the same version
as the installed rerun-sdk is there (``pip install "rerun-sdk[notebook]"``), that widget; else
rerun's self-contained HTML viewer (``rerun.legacy_notebook_show``): the recording inlined in the
page, and the viewer itself loaded from ``app_url`` (rerun's hosted viewer of this version by
default, or a local one: ``rerun.serve_web_viewer``).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Any

from ddarm.errors import InputError
from ddarm.plant import DdarmWarning
from ddarm.viz.rrdfile import check_recording


def _widget_available() -> bool:
    try:
        import rerun_notebook  # noqa: F401  # lazy: defers rerun_notebook
    except ImportError:
        return False
    return True


def recording_stream(path: str | os.PathLike[str]) -> Any:
    """A rerun ``RecordingStream`` holding the recording in ``path`` (a ``.rrd`` file), read
    through first (:func:`ddarm.viz.rrdfile.check_recording`): one that is not a recording is
    bad input, one cut short (a killed run's) is loaded with a warning."""

    import rerun as rr  # lazy: defers rerun

    p = Path(path)
    if p.suffix != ".rrd" or not p.is_file():
        raise InputError(f"{p}: not a rerun recording (a .rrd file written by ddarm run --rrd)")
    said = check_recording(p).warning()
    if said:
        warnings.warn(said, DdarmWarning, stacklevel=2)
    rec = rr.RecordingStream("ddarm", recording_id=p.stem)
    rec.log_file_from_path(p)
    rec.flush()
    return rec


def show_recording(
    path: str | os.PathLike[str],
    *,
    width: int = 950,
    height: int = 640,
    app_url: str | None = None,
) -> Any:
    """Show the recording in ``path`` inline: returns the object a notebook cell displays
    (rerun's widget, or an ``IPython.display.HTML`` with the viewer)."""
    import rerun as rr  # lazy: defers rerun

    rec = recording_stream(path)
    if _widget_available() and app_url is None:
        return rec.notebook_show(width=width, height=height)
    return rr.legacy_notebook_show(width=width, height=height, app_url=app_url, recording=rec)


__all__ = ["recording_stream", "show_recording"]
