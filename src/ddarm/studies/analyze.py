"""What ``ddarm analyze`` computes: margins, stability limit, poles over a gain range, the
MuJoCo linearization and the simulated stability limit, for a plant and a law."""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ddarm.analysis.fourth_order import FourthOrderParams
from ddarm.analysis.laws import (
    LAW_GAINS,
    SCENARIO_GAIN_KEYS,
    LawParams,
    closed_loop_poles,
    loop,
    margins,
    stability_limit_gain,
)
from ddarm.analysis.laws import root_locus as locus
from ddarm.analysis.sampled import LAW_GAINS as SAMPLED_LAWS
from ddarm.batch.sweep import sweep
from ddarm.errors import InputError, ScenarioError, UnknownNameError
from ddarm.plant.compose import arm_structure
from ddarm.results import outputs
from ddarm.run import loop as run_loop
from ddarm.run.models import params_from_scenario, sampled_loop
from ddarm.run.plant_params import PRESETS, with_overrides
from ddarm.scenario import load_scenario
from ddarm.studies.linearize import linearize_in_contact

_LAW_PARAM_KEYS = {"k_fi", "k_fd", "filter_a_rad_s"}
#: What each ``--set`` parameter of the one-axis model and of the laws may be: (lowest, whether
#: the lowest itself is allowed). Masses and the sensor's stiffness k2 (without it the sensor
#: measures nothing) are positive, the other stiffness and the dampings non-negative, a
#: filter's pole positive; every value finite.
_PARAM_LOWEST = {
    "mA": (0.0, False), "mB": (0.0, False), "k2": (0.0, False), "k3": (0.0, True),
    "c1": (0.0, True), "c2": (0.0, True), "c3": (0.0, True),
    "k_fi": (0.0, True), "k_fd": (0.0, True), "filter_a_rad_s": (0.0, False),
}  # fmt: skip


def _physical(key: str, v: float) -> str | None:
    """What is wrong with parameter ``key`` = ``v`` (None: nothing)."""
    lowest, allowed = _PARAM_LOWEST[key]
    if not np.isfinite(v):
        return f"expected a finite number, got {v}"
    if v < lowest or (v == lowest and not allowed):
        return f"expected a number {'>=' if allowed else '>'} {lowest:g}, got {v:g}"
    return None


def parse_sets(sets: list[str]) -> tuple[dict[str, float], dict[str, float], list[str]]:
    """Split ``--set`` into plant parameters, law parameters and scenario overrides."""
    plant: dict[str, float] = {}
    law: dict[str, float] = {}
    scen: list[str] = []
    for s in sets:
        key, _, value = s.partition("=")
        if key in {"mA", "mB", "k2", "k3", "c1", "c2", "c3"} or key in _LAW_PARAM_KEYS:
            try:
                v = float(value)
            except ValueError:
                raise ScenarioError("--set", [(key, f"expected a number, got {value!r}")]) from None
            if problem := _physical(key, v):
                raise ScenarioError("--set", [(key, problem)])
            (plant if key not in _LAW_PARAM_KEYS else law)[key] = v
        else:
            scen.append(s)
    return plant, law, scen


def resolve_plant(
    plant: str, plant_sets: dict[str, float], scen_sets: list[str]
) -> tuple[FourthOrderParams, str]:
    if plant in PRESETS:
        params, model = PRESETS[plant]
        if scen_sets:
            raise ScenarioError(
                "--set", [(s, "scenario keys need --plant SCENARIO") for s in scen_sets]
            )
        return with_overrides(params, plant_sets), model
    try:
        return with_overrides(params_from_scenario(plant, scen_sets), plant_sets), "fourth"
    except UnknownNameError as exc:
        raise UnknownNameError(
            "plant (preset or scenario)", plant, [*PRESETS, *exc.valid]
        ) from None


def _holds_a_wrist(plant: str, scen_sets: list[str]) -> bool:
    """Whether scenario ``plant``'s arm holds a wrist (the DD Arm II), where the one-axis
    model describes the force axis."""

    model = load_scenario(plant, scen_sets).scenario.plant.model
    return arm_structure(model).layout.held_joints > 0


def law_and_gain(
    plant: str, law: str | None, gain: float | None, sets: list[str] | None = None
) -> tuple[str, float | None]:
    """The law and gain ``ddarm analyze`` studies: those given, else the scenario's own (its
    law, and the gain that law's model varies, read off its resolved gains); a plant preset
    (``thesis4`` …) has no law, so ``law`` must be given with it."""
    if law is not None and gain is not None:
        return law, gain
    if plant in PRESETS:
        if law is None:
            raise InputError(
                f"{plant} is a plant without a law: name the law (--law integral, or one of "
                f"{', '.join(LAW_GAINS)}), or analyze a scenario, which names its own"
            )
        return law, gain
    _, _, scen_sets = parse_sets(sets or [])
    resolved = load_scenario(plant, scen_sets)
    own = resolved.law.name
    if law is None:
        if own not in LAW_GAINS:
            raise InputError(
                f"{plant}'s law is {own!r}, which has no chapter-3 model: name one with --law "
                f"({', '.join(LAW_GAINS)})"
            )
        law = own
    if gain is None and law == own:
        value = getattr(resolved.gains, LAW_GAINS[law], None)
        gain = float(value) if isinstance(value, int | float) and value != 0 else None
    return law, gain


def analyze(
    plant: str,
    law: str,
    gain: float | None = None,
    gains: np.ndarray | None = None,
    sets: list[str] | None = None,
    linearize: bool = False,
    simulate: bool = False,
    out: Path | None = None,
    discrete: bool = False,
    force: bool = False,
) -> dict[str, Any]:
    """The analysis of ``law`` on ``plant`` as one JSON-ready dict (its keys:
    docs/guide/analysis.md); with ``out``, its figures join that folder (``force``: one that
    holds files ddarm did not write, :mod:`ddarm.results.outputs`)."""

    if law not in LAW_GAINS:
        raise UnknownNameError("law", law, LAW_GAINS)
    if out is not None:
        outputs.claim(Path(out), force)  # before any work
    # any sign: a negative gain is the impact law's (K_fp = -0.75, ch. 5); zero leaves no loop
    if gain is not None and not (np.isfinite(gain) and gain != 0):
        raise InputError(f"--gain {gain}: expected a finite, nonzero gain")
    if gains is not None and not np.all(np.isfinite(gains)):
        shown = ", ".join(f"{g:g}" for g in np.asarray(gains)[:5])
        raise InputError(f"--gains: expected finite gains, got {shown}, ...")
    plant_sets, law_sets, scen_sets = parse_sets(sets or [])
    params, model = resolve_plant(plant, plant_sets, scen_sets)
    G = params.tf_fourth_order() if model == "fourth" else params.tf_second_order()
    lp = LawParams(
        k_fi=law_sets.get("k_fi", 10.0),
        k_fd=law_sets.get("k_fd", 0.01),
        filter_a_rad_s=law_sets.get("filter_a_rad_s", 20.0),
    )
    k = 1.0 if gain is None else gain
    m = margins(loop(law, k, G, lp))
    limit = stability_limit_gain(law, G, lp)
    grid = np.asarray(gains) if gains is not None else np.array([k])
    loci = locus(law, G, grid, lp)
    result: dict[str, Any] = {
        "plant": plant,
        "model": model,
        "parameters": params.__dict__,
        "law": law,
        "gain_name": LAW_GAINS[law],
        "gain": k,
        "gain_margin": m.gain_margin,
        "gain_margin_freq_rad_s": m.gain_margin_freq_rad_s,
        "phase_margin_deg": m.phase_margin_deg,
        "phase_margin_freq_rad_s": m.phase_margin_freq_rad_s,
        "stability_limit_gain": limit,
        "open_loop_poles": [[p.real, p.imag] for p in np.roots(G.den[0][0])],
        "poles": [
            {"gain": float(g), "poles": [[float(p.real), float(p.imag)] for p in row]}
            for g, row in zip(grid, loci, strict=True)
        ],
    }
    if plant not in PRESETS and not _holds_a_wrist(plant, scen_sets):
        result["caveat"] = (
            "this arm's force drives every joint: the one-axis model reads its mass along the "
            "force, but its coupled axes and joint friction damp what the model does not see, "
            "and its limits are low (the Panda's: 2.3 times on the soft surface; ddarm "
            "reproduce ch8, panda_stability_map). --simulate measures the limit"
        )
    if linearize:
        result["linearization"] = _linearize(plant, scen_sets, params)
    if simulate:
        result["simulated"] = _simulate(plant, law, grid, scen_sets)
    if discrete:
        if plant_sets:
            raise ScenarioError(
                "--discrete",
                [(k, "the sampled-data model takes scenario keys") for k in plant_sets],
            )
        result["discrete"] = _discrete(plant, law, grid, scen_sets, lp)
    if out is not None:
        with outputs.output_folder(Path(out), force, merge=True) as staged:
            written = _figures(result, law, G, lp, grid, staged, scen_sets)
        result["figures"] = [str(Path(out) / Path(p).relative_to(staged)) for p in written]
    return result


def _linearize(plant: str, scen_sets: list[str], params: FourthOrderParams) -> dict[str, Any]:
    if plant in PRESETS:
        raise ScenarioError("--linearize", [("--plant", "needs a scenario, e.g. ch2_tap_test")])
    rs = load_scenario(plant, [*scen_sets, "plant.ideal=true", "sensors.force_noise_N=0.0"])
    lin = linearize_in_contact(run_loop.build(rs))
    axis = lin.axis_poles()
    return {
        "mujoco_axis_poles": [[float(p.real), float(p.imag)] for p in np.sort_complex(axis)],
        "model_poles": [[float(p.real), float(p.imag)] for p in params.poles()],
        "environment_pole": {
            "mujoco": [lin.environment_pole().real, lin.environment_pole().imag],
            "model": [params.environment_pole().real, params.environment_pole().imag],
        },
        "slow_sensor_pole": {"mujoco": lin.slow_sensor_pole(), "model": params.slow_sensor_pole()},
    }


def _simulate(plant: str, law: str, grid: np.ndarray, scen_sets: list[str]) -> dict[str, Any]:
    if plant in PRESETS:
        raise ScenarioError(
            "--simulate", [("--plant", "needs a scenario, e.g. ch6_fig6_1_proportional")]
        )
    if law not in SCENARIO_GAIN_KEYS:
        raise ScenarioError(
            "--simulate", [("--law", f"expected one of {', '.join(SCENARIO_GAIN_KEYS)}")]
        )
    key = SCENARIO_GAIN_KEYS[law]
    rows = sweep(plant, [(key, [float(g) for g in grid])], scen_sets)
    stable = [bool(r["stable"]) for r in rows]
    limit = next((float(g) for g, s in zip(grid, stable, strict=True) if not s), None)
    growth = [r.get("force_growth_rate_per_s") for r in rows]
    return {
        "key": key,
        "gains": [float(g) for g in grid],
        "stable": stable,
        "first_unstable_gain": limit,
        "growth_rate_per_s": growth,
        "growth_rate_zero_gain": growth_rate_zero(list(grid), growth),
    }


def growth_rate_zero(gains: list[float], growth: list[float | None]) -> float | None:
    """The simulated limit: where the hold's fitted growth rate crosses zero, interpolated
    linearly between the two gains that bracket its first crossing (None: no bracket among
    the gains whose ring could be fitted)."""
    pts = sorted((float(g), float(r)) for g, r in zip(gains, growth, strict=True) if r is not None)
    for (g0, r0), (g1, r1) in itertools.pairwise(pts):
        if r0 < 0.0 <= r1:
            return g0 - r0 * (g1 - g0) / (r1 - r0)
    return None


def _discrete(
    plant: str, law: str, grid: np.ndarray, scen_sets: list[str], lp: LawParams
) -> dict[str, Any]:
    """The sampled-data loop model's limit and poles (:mod:`ddarm.analysis.sampled`); the PD
    laws take the analysis' K_fd and filter pole (``--set k_fd=…``), as its continuous loop
    does."""

    if plant in PRESETS:
        raise ScenarioError("--discrete", [("--plant", "needs a scenario, e.g. ch2_tap_test")])
    if law not in SAMPLED_LAWS:
        raise ScenarioError("--discrete", [("--law", f"expected one of {', '.join(SAMPLED_LAWS)}")])
    model = sampled_loop(plant, scen_sets)
    if law in ("pd", "pd_filtered"):
        model = replace(model, k_fd_s=lp.k_fd, filter_a_rad_s=lp.filter_a_rad_s)
    poles = []
    for g in grid:
        z, s = model.poles(law, float(g))
        order = np.argsort(-np.abs(z))
        poles.append(
            {
                "gain": float(g),
                "z": [[float(v.real), float(v.imag)] for v in z[order]],
                "s": [[float(v.real), float(v.imag)] for v in s[order]],
                "spectral_radius": float(np.max(np.abs(z)) ** len(model.sample_offsets_s)),
            }
        )
    return {
        "stability_limit_gain": model.stability_limit_gain(law),
        "period_s": model.period_s,
        "sample_offsets_s": list(model.sample_offsets_s),
        "velocity_cycles": model.velocity_cycles,
        "torque_scale": model.torque_scale,
        "poles": poles,
    }


def sampled_growth(model: Any, law: str, gains: np.ndarray) -> np.ndarray:
    """The sampled-data loop's growth rate ln ρ / (P T) at each gain [1/s] (ρ the monodromy's
    spectral radius over the P-tick pattern): its largest Re(s), comparable with the
    continuous model's and the simulated hold's."""
    P, T = len(model.sample_offsets_s), model.period_s
    return np.array([np.log(model.spectral_radius(law, float(g))) / (P * T) for g in gains])


def locus_gains(grid: np.ndarray, gain: float, limit: float | None) -> np.ndarray:
    """The gains a root locus is drawn over: from (almost) zero to the requested gains' far
    end, on whichever side of zero they lie, and on the positive side to three times the
    stability limit, geometrically spaced so that the branches leave their open-loop poles
    smoothly; zero itself left out (no closed loop to solve)."""
    lo = min(float(grid.min()), gain, 0.0)
    hi = max(float(grid.max()), gain, 0.0)
    from ddarm.viz.analysis_plots import locus_marks  # lazy: defers matplotlib

    parts = [grid[grid != 0.0]]
    if lo < 0.0:
        parts.append(-np.geomspace(-lo, -lo * 1e-5, 300))
    if hi > 0.0:
        top = 3.0 * max(limit or 0.0, hi)
        parts.append(np.geomspace(top * 1e-5, top, 600))
    gains = np.unique(np.concatenate(parts))
    return np.unique(np.r_[gains, locus_marks(gains)])


def _figures(
    result: dict[str, Any],
    law: str,
    G: Any,
    lp: LawParams,
    grid: np.ndarray,
    out: Path,
    scen_sets: list[str] | None = None,
) -> list[Path]:
    # lazy: defers matplotlib
    from ddarm.viz.analysis_plots import bode_figure, prediction_figure, root_locus_figures

    title = f"{law} on {result['plant']}"
    # the branches from (almost) zero gain to well past the limit and the requested gains, so
    # that they run from the open-loop poles to where they end, not as stubs over the range
    limit = result["stability_limit_gain"]
    dense = locus_gains(grid, float(result["gain"]), limit)
    loci = locus(law, G, dense, lp)
    L1 = loop(law, 1.0, G, lp)
    zeros = np.roots(L1.num[0][0])
    open_poles = np.roots(L1.den[0][0])
    chosen = (float(result["gain"]), closed_loop_poles(law, float(result["gain"]), G, lp))
    crossing = (limit, closed_loop_poles(law, limit, G, lp)) if limit else None
    paths = root_locus_figures(
        loci, dense, open_poles, zeros, title, out, chosen=chosen, crossing=crossing,
        gain_name=result["gain_name"],
    )  # fmt: skip
    paths.append(
        bode_figure(
            loop(law, result["gain"], G, lp), f"{title}, gain {result['gain']:g}", out / "bode.png"
        )
    )
    if "simulated" in result or "discrete" in result:
        limits = [result["stability_limit_gain"], result.get("discrete", {}).get(
            "stability_limit_gain")]  # fmt: skip
        # from the grid's start to past its end and past both limits
        top = max([float(grid.max()), *(1.1 * v for v in limits if v is not None)])
        span = np.linspace(max(float(grid.min()), 1e-9), top, 200)
        max_real = np.array([np.max(closed_loop_poles(law, g, G, lp).real) for g in span])
        sampled = None
        if "discrete" in result:
            model = sampled_loop(result["plant"], scen_sets or [])
            sampled = (sampled_growth(model, law, span), limits[1])
        what = ", ".join(
            w for w, k in (("sampled-data", "discrete"), ("simulated", "simulated")) if k in result
        )
        paths.append(
            prediction_figure(
                span,
                max_real,
                result["stability_limit_gain"],
                result.get("simulated"),
                f"{title}: continuous, {what}",
                out / "prediction.png",
                sampled,
            )
        )
    return paths
