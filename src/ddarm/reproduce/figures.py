"""The figures of the reproduced experiments (scenarios with a ``[figure]`` table)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ddarm import planar
from ddarm import potentials as pot
from ddarm.batch.stability_map import plot as plot_map
from ddarm.batch.stability_map import sampled_boundary
from ddarm.potentials.spec import build_field
from ddarm.reproduce.assembly import assembly_figures
from ddarm.reproduce.ch2_3_5 import MAP_HOLD, soft_map
from ddarm.reproduce.ch7 import planar_run
from ddarm.reproduce.ch8 import chapter8_figures
from ddarm.reproduce.claims import run_cached
from ddarm.reproduce.contact import contact_figures
from ddarm.reproduce.perception import perception_figures
from ddarm.scenario import available_scenarios, load_scenario, scenario_kind
from ddarm.studies.analyze import analyze
from ddarm.studies.identify import identify_tap
from ddarm.viz import write_run_plots
from ddarm.viz.analysis_plots import hysteresis_figures
from ddarm.viz.figures import panel_figure
from ddarm.viz.planar_plots import contour_figure, plot_planar_run, surface_figure, tool_path_figure


def figure_scenarios(target: str = "all") -> list[str]:
    """Scenario names whose figure belongs to ``target`` ("all", "ch6", "fig6.13")."""
    out = []
    for name in available_scenarios():
        if scenario_kind(name) != "arm":
            continue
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
    """The figures of chapters 2, 3, 5, 7 and 8 and of the contact and perception groups for
    ``target`` ("all", "ch2", …)."""

    t = target.lower()
    paths: list[Path] = []
    if t in ("all", "contact"):
        paths += contact_figures(out_dir)
    if t in ("all", "perception"):
        paths += perception_figures(out_dir)
    if t in ("all", "assembly"):
        paths += assembly_figures(out_dir)
    if t in ("all", "ch2"):
        log = run_cached("ch2_tap_test")
        paths += write_run_plots(log, out_dir / "fig2_22_tap_test")
        r = identify_tap(log)
        dx, dxd, df = r.window
        paths += hysteresis_figures(
            dx, dxd, df, r.K_prime_N_per_m, r.C_prime_Ns_per_m, out_dir / "fig2_24_25_hysteresis"
        )
    if t in ("all", "ch3"):
        for law in ("proportional", "integral"):
            m, boundary = soft_map(law)
            gain = m.x_key.rsplit(".", 1)[-1]
            path = out_dir / f"map_{law}_{gain}_k3.png"
            out_dir.mkdir(parents=True, exist_ok=True)
            sampled = sampled_boundary(m.scenario, m.x_key, m.y_key, m.y_values, MAP_HOLD)
            paths.append(plot_map(m, "growth_rate", path, boundary, sampled))
        for law, folder, sets in (
            ("proportional", "fig3_2_4_proportional", []),
            ("integral", "fig3_7_9_integral", []),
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
                plant,
                "proportional",
                gain=-0.75,
                gains=np.linspace(-0.999, 0.0, 5),
                out=out_dir / folder,
            )
            paths += [Path(p) for p in res["figures"]]
    if t in ("all", "ch7"):
        paths += chapter7_figures(out_dir / "ch7")
    if t in ("all", "ch8"):
        paths += chapter8_figures(out_dir / "ch8")
    return paths


def chapter7_figures(out_dir: Path) -> list[Path]:
    """Isopotential contours (Figs. 7.3, 7.5-7.7), potential surfaces (7.8-7.11), the planar
    arms' paths with intermediate poses (7.13-7.21) and the DD Arm II's paths (7.22-7.23)."""
    rect = pot.Rectangle(centre=(0.0, 0.0), width=2.0, height=1.0)
    trap = pot.Trapezoid(centre=(0.0, 0.0), width=2.0, height_left=1.5, height_right=0.5)
    tri = pot.Triangle(centre=(0.0, 0.0), width=2.0, height_left=1.5)
    box = ((-4.0, -4.0), (4.0, 4.0))
    paths = [
        contour_figure(
            pot.Field((pot.Obstacle(rect, pot.Firas(2.0, 6.0), metric="euclidean"),)),
            *box,
            "Fig. 7.3: FIRAS isopotentials (A = 2, r0 = 6): flat-sided",
            out_dir / "fig7_3_firas_contours.png",
        )
    ]
    for shape, fig_id, label in ((rect, "7_5", "rectangle"), (trap, "7_6", "trapezoid")):
        paths.append(
            contour_figure(
                pot.Field((pot.Obstacle(shape, pot.Avoidance(1.0), alpha=1.5),)),
                *box,
                f"Fig. {fig_id.replace('_', '.')}: superquadric isopotentials, {label}",
                out_dir / f"fig{fig_id}_{label}_contours.png",
            )
        )
    paths.append(
        contour_figure(
            pot.Field((pot.Obstacle(tri, pot.Avoidance(1.0), alpha=1.5),)),
            *box,
            "Fig. 7.7: superquadric isopotentials, triangle (α = 1.5)",
            out_dir / "fig7_7_triangle_contours.png",
        )
    )
    for fig_id, shape, energy, label in (
        ("7_8", rect, pot.Avoidance(1.0), "avoidance_rectangle"),
        ("7_9", tri, pot.Avoidance(1.0), "avoidance_triangle"),
        ("7_10", rect, pot.Approach(1.0), "approach_rectangle"),
        ("7_11", tri, pot.Approach(1.0), "approach_triangle"),
    ):
        paths.append(
            surface_figure(
                pot.Field((pot.Obstacle(shape, energy, alpha=1.0),)),
                (-3.0, -3.0),
                (3.0, 3.0),
                f"Fig. {fig_id.replace('_', '.')}: {label.replace('_', ' ')} potential (α = 1)",
                out_dir / f"fig{fig_id}_{label}_surface.png",
            )
        )
    for name in (
        "ch7_fig7_13_firas_success",
        "ch7_fig7_14_firas_trap",
        "ch7_fig7_15_superquadric",
        "ch7_fig7_16_min_alpha_two_link",
        "ch7_fig7_17_min_alpha_three_link",
        "ch7_fig7_18_four_obstacles",
        "ch7_fig7_19_four_obstacles_swapped",
        "ch7_fig7_20_approach_rectangle",
        "ch7_fig7_21_approach_triangle",
    ):
        sc, run = planar_run(name)

        paths.append(plot_planar_run(sc, planar.scenario_field(sc), run, out_dir / f"{name}.png"))
    for name in (
        "ch7_fig7_22_one_obstacle_a",
        "ch7_fig7_22_one_obstacle_b",
        "ch7_fig7_23_two_obstacles",
        "ch7_teleoperation",
    ):
        rs = load_scenario(name)
        g = rs.gains
        field = build_field(g.obstacles)
        xy = run_cached(name).arrays["x_tool_world_m"][:, :2]
        goal = None if g.goal_world_m is None else np.array(g.goal_world_m[:2])
        paths.append(
            tool_path_figure(xy, field, goal, rs.scenario.description, out_dir / f"{name}.png")
        )
    return paths
