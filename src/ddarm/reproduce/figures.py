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


def analysis_figures(target: str, out_dir: Path) -> list[Path]:
    """The figures of chapters 2, 3 and 5 for ``target`` ("all", "ch2", "ch3", "ch5")."""
    import numpy as np

    from ddarm.analysis.analyze import analyze
    from ddarm.analysis.identify import identify_tap
    from ddarm.viz import write_run_plots
    from ddarm.viz.analysis_plots import hysteresis_figures

    t = target.lower()
    paths: list[Path] = []
    if t in ("all", "ch2"):
        log = run_cached("ch2_tap_test")
        paths += write_run_plots(log, out_dir / "fig2_22_tap_test")
        r = identify_tap(log)
        dx, dxd, df = r.window
        paths += hysteresis_figures(
            dx, dxd, df, r.K_prime_N_per_m, r.C_prime_Ns_per_m, out_dir / "fig2_24_25_hysteresis"
        )
    if t in ("all", "ch3"):
        for law, folder, sets in (
            ("p", "fig3_2_4_proportional", []),
            ("i", "fig3_7_9_integral", []),
            ("low_pass", "fig3_16_18_low_pass", ["filter_a_rad_s=20"]),
        ):
            res = analyze(
                "thesis4", law, gains=np.linspace(0.0, 2.0, 3), sets=sets, out=out_dir / folder
            )
            paths += [Path(p) for p in res["figures"]]
    if t in ("all", "ch5"):
        for plant, folder in (
            ("thesis2", "fig5_1_3_second_order"),
            ("thesis4", "fig5_5_7_fourth_order"),
        ):
            res = analyze(
                plant, "p", gain=-0.75, gains=np.linspace(-0.999, 0.0, 5), out=out_dir / folder
            )
            paths += [Path(p) for p in res["figures"]]
    return paths
