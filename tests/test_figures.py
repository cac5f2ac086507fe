"""Figures a control engineer expects (issue 15, part 3): the root locus runs from the open-loop
poles over the whole gain range with the closed-loop poles at the chosen gain and the crossing
marked, its enlarged view shows the branches that decide stability; the Bode figure's margins are
python-control's; force figures share one scale (an unstable panel is clipped, and says so) and
say in a legend what each shaded mode is; the run's force plot draws no reference through a
free-space approach."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ddarm.analysis import MODIFIED_2_7_5 as M
from ddarm.analysis.laws import closed_loop_poles, loop, stability_limit_gain
from ddarm.control import Mode
from ddarm.studies.analyze import locus_gains
from ddarm.viz.analysis_plots import enlarged_radius, margin_marks
from ddarm.viz.figures import shared_force_limits
from ddarm.viz.plots import shade_modes

G = M.tf_fourth_order()


def test_the_locus_runs_from_the_open_loop_poles_to_past_the_crossing():
    """Over 0.3-0.8 (the issue's 'stubs'), the branches are drawn from 1e-5 of three times the
    limit up to it: they start at the open-loop poles and pass the crossing."""
    limit = stability_limit_gain("proportional", G)
    gains = locus_gains(np.linspace(0.3, 0.8, 11), 0.5, limit)
    assert gains.min() < 1e-4 and gains.max() >= 3 * limit and np.all(gains > 0)
    start = closed_loop_poles("proportional", float(gains.min()), G)
    open_poles = np.roots(loop("proportional", 1.0, G).den[0][0])
    assert np.allclose(np.sort_complex(start), np.sort_complex(open_poles), rtol=1e-3, atol=0.5)
    # negative gains (chapter 5's impact gains): the negative side only, down to the grid
    neg = locus_gains(np.linspace(-0.999, 0.0, 5), -0.75, limit)
    assert neg.min() == -0.999 and neg.max() < 0


def test_the_enlarged_view_leaves_out_the_far_pole_and_keeps_the_crossing():
    """The fourth-order model's −28 600 1/s sensor pole is left out of the enlarged view; the
    crossing (ω ≈ 118 rad/s) and every slower pole and zero stay in it."""
    limit = stability_limit_gain("proportional", G)
    L1 = loop("proportional", 1.0, G)
    poles, zeros = np.roots(L1.den[0][0]), np.roots(L1.num[0][0])
    crossing = closed_loop_poles("proportional", limit, G)
    r = enlarged_radius(poles, zeros, [crossing])
    assert np.min(poles.real) < -20_000 < -r
    slow = [p for p in np.r_[poles, zeros, crossing] if abs(p) < 1000]
    assert all(abs(p.real) < r and abs(p.imag) < r for p in slow)
    on_axis = crossing[np.abs(crossing.real) < 1e-6]
    assert len(on_axis) == 2 and abs(abs(on_axis[0].imag) - 117.8) < 0.5


def test_the_bode_marks_are_python_controls_margins():
    """The margins the figure marks are python-control's, and for P the gain margin is the
    limit over the gain (eq. 2.32's limit 1.206 at K_fp = 0.5: × 2.41)."""
    import control as ct

    L = loop("proportional", 0.5, G)
    gm, pm, w_pc, w_gc = ct.margin(L)
    assert margin_marks(L) == (gm, pm, w_pc, w_gc)
    # gain margin = limit / gain for P: the mark at the phase crossover says the same
    assert abs(gm - stability_limit_gain("proportional", G) / 0.5) < 1e-3 * gm


def _trace(ref: float, peak: float, n: int = 300) -> dict[str, np.ndarray]:
    t = np.linspace(0, 3, n)
    f = ref * (1 - np.exp(-5 * t)) + (peak - ref) * (np.sin(40 * t) > 0.99)
    return {"t_s": t, "force_ref_N": np.full(n, ref), "force_meas_N": f,
            "mode": np.full(n, int(Mode.FORCE), dtype=np.int8)}  # fmt: skip


class _Log:
    def __init__(self, arrays: dict[str, np.ndarray]) -> None:
        self.arrays = arrays


def test_panels_share_a_scale_that_an_unstable_panel_does_not_set():
    """A 30 N reference with a 190 N unstable panel: the scale is the reference's with 60 %
    room (to 48 N), not 190 N."""
    logs = [_Log(_trace(30.0, 33.0)), _Log(_trace(30.0, 190.0))]
    lo, hi = shared_force_limits(logs)
    assert hi == 30.0 + 0.6 * 30.0 and lo < 0.0
    calm = shared_force_limits([_Log(_trace(20.0, 22.0))])
    assert calm[1] < 20.0 + 0.6 * 20.0  # fits the measured force where it stays within


def test_mode_shading_has_a_legend_for_each_mode_that_occurs():
    """Impact, blend and force shaded and named in the legend, position said to be unshaded."""
    fig: Figure
    fig, ax = plt.subplots()
    t = np.linspace(0, 1, 100)
    mode = np.r_[np.zeros(40), np.ones(10), 2 * np.ones(10), 3 * np.ones(40)].astype(np.int8)
    labels = [p.get_label() for p in shade_modes(ax, t, mode)]
    plt.close(fig)
    assert labels == ["impact control", "blend (impact → force)", "force control",
                      "unshaded: position control"]  # fmt: skip


def test_the_run_force_plot_draws_no_reference_in_position_control(tmp_path):
    """The flagship's 20 N reference is not drawn through its free-space approach: the dashed
    line is NaN wherever the mode is position control, and the shading's legend is there."""
    from ddarm.run import loop as sim_loop
    from ddarm.scenario import load_scenario
    from ddarm.viz import plots

    drawn: list[tuple[np.ndarray, str]] = []
    real_plot = plt.Axes.plot

    def spy(self, *args, **kwargs):  # the first force axes' reference line
        if len(args) >= 3 and args[2] == "k--" and not drawn:
            drawn.append((np.asarray(args[1]), kwargs.get("label", "")))
        return real_plot(self, *args, **kwargs)

    log = sim_loop.run(sim_loop.build(load_scenario("full_task", ["duration_s=6.0"])))
    plt.Axes.plot = spy  # type: ignore[method-assign]
    try:
        plots.write_run_plots(log, tmp_path)
    finally:
        plt.Axes.plot = real_plot  # type: ignore[method-assign]
    ref, label = drawn[0]
    position = log.arrays["mode"] == Mode.POSITION
    assert position.any() and (~position).any()
    assert np.all(np.isnan(ref[position])) and not np.any(np.isnan(ref[~position]))
    assert "position control" in label


def test_the_scale_keeps_the_reference_when_the_force_stays_below_it():
    """A press that never reaches its 20 N reference (9 N measured): the dashed 20 N line is
    inside the shared scale, not clipped by a scale fitted to the measured force."""
    logs = [_Log(_trace(20.0, 9.0)), _Log(_trace(20.0, 9.0))]
    for log in logs:
        log.arrays["force_meas_N"] = np.minimum(log.arrays["force_meas_N"], 9.0)
    lo, hi = shared_force_limits(logs)
    assert lo < 0.0 and 20.0 < hi <= 20.0 + 0.6 * 20.0


def test_the_bode_figure_draws_the_margins_it_names(tmp_path, monkeypatch):
    """The figure's legend gives python-control's margins, and its arrows stand at the
    crossover frequencies."""
    import control as ct

    from ddarm.viz import analysis_plots

    saved: list[Figure] = []
    real_save = analysis_plots.save_figure

    def keep(fig, path, **kw):
        saved.append(fig)
        return real_save(fig, path, **kw)

    monkeypatch.setattr(analysis_plots, "save_figure", keep)
    L = loop("proportional", 0.5, G)
    gm, pm, w_pc, w_gc = ct.margin(L)
    analysis_plots.bode_figure(L, "P, gain 0.5", tmp_path / "bode.png")
    mag_ax, phase_ax = saved[0].axes
    mag_labels = [t.get_text() for t in mag_ax.get_legend().get_texts()]
    phase_labels = [t.get_text() for t in phase_ax.get_legend().get_texts()]
    assert mag_labels == [f"gain margin {20 * np.log10(gm):.3g} dB (×{gm:.3g}) at {w_pc:.4g} rad/s"]
    assert phase_labels == [f"phase margin {pm:.3g}° at {w_gc:.4g} rad/s"]
    arrows = [a.xy[0] for a in mag_ax.texts + phase_ax.texts]
    assert np.allclose(sorted(arrows), sorted([w_pc, w_gc]))
    assert (tmp_path / "bode.png").stat().st_size > 10_000


def test_a_laws_telemetry_gets_a_plot_of_its_own(tmp_path):
    """A run whose law records signals writes plots/law.png, one panel per signal; a run
    without writes the three plots alone."""
    from ddarm.run import loop as sim_loop
    from ddarm.scenario import load_scenario
    from ddarm.viz import plots

    log = sim_loop.run(sim_loop.build(load_scenario("ch8_adaptive_stiffening", ["duration_s=1.0"])))
    paths = plots.write_run_plots(log, tmp_path / "adaptive")
    assert [p.name for p in paths] == ["force.png", "position.png", "velocity.png", "law.png"]
    plain = sim_loop.run(sim_loop.build(load_scenario("press_soft", ["duration_s=0.2"])))
    assert [p.name for p in plots.write_run_plots(plain, tmp_path / "plain")][-1] == "velocity.png"
