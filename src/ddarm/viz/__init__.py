"""Figures (matplotlib, in the thesis' style) and, later, rerun logging."""

from ddarm.viz.plots import write_run_plots

__all__ = ["write_run_plots"]
