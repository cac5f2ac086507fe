"""The figures of the reproduced experiments (scenarios with a ``[figure]`` table)."""

from __future__ import annotations

from pathlib import Path

from ddarm.reproduce.claims import run_cached
from ddarm.scenario import available_scenarios, load_scenario
from ddarm.viz.figures import panel_figure


def figure_scenarios(target: str = "all") -> list[str]:
    """Scenario names whose figure belongs to ``target`` ("all", "ch6", "fig6.13")."""
    out = []
    for name in available_scenarios():
        fig = load_scenario(name).scenario.figure
        if fig is None:
            continue
        t = target.lower()
        if t in ("all", f"ch{fig.id.split('.')[0]}") or t == f"fig{fig.id}":
            out.append(name)
    return out


def write_figure(name: str, out_dir: Path) -> Path:
    """Run every panel of scenario ``name``'s figure and write ``out_dir/<name>.png``."""
    fig = load_scenario(name).scenario.figure
    assert fig is not None
    logs = []
    if fig.key is None:
        logs.append(("", run_cached(name)))
    else:
        labels = fig.labels or [""] * len(fig.values)
        short = fig.key.rsplit(".", 1)[-1]
        for label, v in zip(labels, fig.values, strict=False):
            logs.append((f"({label}) {short} = {v}", run_cached(name, f"{fig.key}={v}")))
    return panel_figure(logs, f"Fig. {fig.id}: {fig.caption}", out_dir / f"{name}.png")
