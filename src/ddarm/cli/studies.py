"""`ddarm analyze` and `ddarm identify`: a law's margins and poles, and a tap test's identification
(:mod:`ddarm.studies`)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from rich.markup import escape
from rich.table import Table

from ddarm.batch.sweep import parse_grid
from ddarm.cli.common import ForceOption, ddarm_warnings, err, fail, say
from ddarm.core.jsonsafe import dumps
from ddarm.errors import DdarmError, InputError
from ddarm.results import outputs
from ddarm.results.runlog import RunLog
from ddarm.run import loop
from ddarm.run.models import sampled_loop
from ddarm.scenario import load_scenario
from ddarm.studies.analyze import analyze as run_analysis
from ddarm.studies.analyze import law_and_gain
from ddarm.studies.identify import IDENTIFY_NOTES, THESIS_TAP, identify_tap

app = typer.Typer(rich_markup_mode="markdown")


LawOption = Annotated[
    str | None,
    typer.Option(
        help="the law: proportional, integral, proportional_integral, pd, pd_filtered or "
        "low_pass (default: the scenario's own)"
    ),
]
PlantOption = Annotated[
    str | None, typer.Option(help="the plant: an alias of SCENARIO, kept for one release")
]
GainOption = Annotated[
    float | None,
    typer.Option(help="the law's gain for the margins (default: the scenario's gain)"),
]
AnalysisSets = Annotated[
    list[str] | None,
    typer.Option(
        "--set", help="plant (mA, k3, …), law (k_fi, k_fd, filter_a_rad_s) or scenario keys"
    ),
]
DiscreteOption = Annotated[
    bool,
    typer.Option(
        help="also the sampled-data loop model of the scenario (P, I): its stability limit "
        "and poles in z and s"
    ),
]


@app.command()
def analyze(
    scenario: Annotated[
        str | None,
        typer.Argument(
            help="a scenario (its law and gain are analysed) or a plant model: thesis4, "
            "thesis4_first, thesis2 (default thesis4)"
        ),
    ] = None,
    law: LawOption = None,
    plant: PlantOption = None,
    gain: GainOption = None,
    gains: Annotated[str | None, typer.Option(help="START:STOP:COUNT for the root locus")] = None,
    set_: AnalysisSets = None,
    linearize: Annotated[bool, typer.Option(help="also linearize the MuJoCo plant")] = False,
    simulate: Annotated[bool, typer.Option(help="also sweep the scenario over --gains")] = False,
    discrete: DiscreteOption = False,
    out: Annotated[Path | None, typer.Option(help="write root locus and Bode figures here")] = None,
    json_: Annotated[bool, typer.Option("--json", help="print the result as JSON")] = False,
    force: ForceOption = False,
) -> None:
    """Margins, crossover frequencies, stability-limit gain and poles of a chapter-3 law on a
    scenario's plant (its own law and gain unless --law and --gain say otherwise)."""
    try:
        if plant is not None and scenario is not None and plant != scenario:
            raise InputError(f"--plant {plant} and {scenario}: give the scenario once")
        if plant is not None:
            say(f"note: --plant is the SCENARIO argument now: ddarm analyze {plant}")
        target = scenario or plant or "thesis4"
        law, gain = law_and_gain(target, law, gain, set_)
        grid = np.array(parse_grid(f"gain={gains}", "--gains")[1], dtype=float) if gains else None
        result = run_analysis(
            target, law, gain, grid, set_ or [], linearize, simulate, out, discrete, force
        )
    except DdarmError as exc:
        raise fail(exc) from None
    if json_:
        sys.stdout.write(dumps(result) + "\n")
        return
    err.print(_analysis_table(result, law, target))
    if "caveat" in result:
        err.print(f"[yellow]note:[/yellow] {escape(result['caveat'])}")
    if out is not None:
        say(f"figures in {out}/")


def _analysis_table(result: dict[str, Any], law: str, plant: str) -> Table:
    t = Table(title=escape(f"{law} on {plant} ({result['model']}-order model)"), show_header=False)
    for k in ("gain", "gain_margin", "gain_margin_freq_rad_s", "phase_margin_deg",
              "phase_margin_freq_rad_s", "stability_limit_gain"):  # fmt: skip
        v = result[k]
        t.add_row(k, f"{v:.5g}" if isinstance(v, float) else str(v))
    for row in result["poles"]:
        poles = ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in row["poles"])
        t.add_row(f"poles at {row['gain']:g}", poles)
    if "discrete" in result:
        d = result["discrete"]
        lim = d["stability_limit_gain"]
        t.add_row("sampled-data limit", "none" if lim is None else f"{lim:.5g}")
        for row in d["poles"]:
            slow = sorted(row["s"], key=lambda p: -p[0])[:4]
            shown = ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in slow)
            t.add_row(f"sampled-data s at {row['gain']:g}", shown)
    if "linearization" in result:
        lin = result["linearization"]
        axis = ", ".join(f"{a:.4g}{b:+.4g}j" for a, b in lin["mujoco_axis_poles"])
        t.add_row("MuJoCo force-axis poles", axis)
        t.add_row("eq. 2.32 poles", ", ".join(f"{a:.4g}{b:+.4g}j" for a, b in lin["model_poles"]))
    if "simulated" in result:
        t.add_row("simulated first unstable gain", str(result["simulated"]["first_unstable_gain"]))
    return t


@app.command()
def identify(
    run: Annotated[
        str, typer.Argument(help="a run folder or run.npz with its summary.json, or a scenario")
    ],
    out: Annotated[Path | None, typer.Option(help="write the hysteresis figures here")] = None,
    json_: Annotated[bool, typer.Option("--json", help="print the result as JSON")] = False,
    force: ForceOption = False,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="override KEY=VALUE of a scenario (not of a saved run)"),
    ] = None,
) -> None:
    """Identify a tap test (§2.7.4): ω, σ, K', C', m_A + m_B and c3 beside the thesis'. ω and
    σ come from a damped sinusoid fitted to the ring after the tap; c1 is the law's K_v. No
    ring to stand by exits 1 with the reason."""
    from ddarm.viz.analysis_plots import hysteresis_figures  # lazy: defers matplotlib

    try:
        if out is not None:
            outputs.claim(out, force)  # before any work
        with ddarm_warnings():
            log = _load_run_or_scenario(run, set_)
        model = None
        if not _is_saved_run(run):  # a scenario: its sampled-data loop corrects the mass
            try:
                with ddarm_warnings():
                    model = sampled_loop(run, set_ or [])
            except (DdarmError, KeyError, ValueError):  # no model of it: no correction
                model = None
        ident = identify_tap(log, loop_model=model)
    except DdarmError as exc:
        raise fail(exc) from None
    if out is not None:
        dx, dxd, df = ident.window
        K, C = ident.K_prime_N_per_m, ident.C_prime_Ns_per_m
        try:
            with outputs.output_folder(out, force, merge=True) as staged:
                hysteresis_figures(dx, dxd, df, K, C, staged)
        except DdarmError as exc:
            raise fail(exc) from None
        say(f"figures in {out}/ (hysteresis_position.png, hysteresis_velocity.png)")
    d = ident.as_dict()
    if json_:
        sys.stdout.write(dumps(d) + "\n")
        return
    t = Table(title=escape(f"tap-test identification of {log.scenario_name}"))
    for col in ("quantity", "ddarm", "thesis", "note"):
        t.add_column(col)
    for k, v in THESIS_TAP.items():
        t.add_row(k, f"{d[k]:.4g}", f"{v:.4g}", IDENTIFY_NOTES.get(k, ""))
    if d["mass_total_corrected_kg"] is not None:
        t.add_row(
            "mass_total_corrected_kg",
            f"{d['mass_total_corrected_kg']:.4g} (×{d['mass_correction']:.4g})",
            "",
        )
    err.print(t)


def _is_saved_run(run: str) -> bool:
    p = Path(run)
    folder = p if p.is_dir() else p.parent
    return (folder / "run.npz").is_file() and (folder / "summary.json").is_file()


def _load_run_or_scenario(run: str, sets: list[str] | None = None) -> RunLog:
    """A RunLog from a saved run (its folder, or run.npz beside summary.json), or by running
    a scenario (with `sets`, its overrides)."""

    p = Path(run)
    folder = p if p.is_dir() else p.parent
    if _is_saved_run(run):
        if sets:
            raise InputError(f"--set: {run} is a saved run; overrides apply to a scenario")
        return RunLog.load(folder)
    return loop.run(loop.build(load_scenario(run, sets or [])))
