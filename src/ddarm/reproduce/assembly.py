"""Peg-in-hole on the DD Arm II (``ddarm reproduce assembly``): the insertion law over seeded
misalignments within the chamfer and beyond it (with its spiral search), Whitney's jamming
told from the measured force and moment, the chamfer's crossing against the lateral stiffness,
and the physics step the clearance's contact needs.

The claims' figures are ``assembly.N``; :func:`assembly_figures` writes their plots.
"""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from ddarm.batch.insertion import InsertionBatch, misalignments, run_batch
from ddarm.control.insertion import STALL
from ddarm.reproduce.claims import Claim, ClaimSet, overlaid, run_cached
from ddarm.results.insertion import jam_margin_median
from ddarm.results.runlog import RunLog

CLAIMS = ClaimSet()

#: The batches: 20 misalignments within the chamfer's 2 mm, and 20 beyond it, 2-4 mm.
BATCH_SIZE = 20
WITHIN_M = (0.0, 0.002)
BEYOND_M = (0.002, 0.004)
BATCH_SEED = 28
#: The chamfer's reach: the bore's radius plus the chamfer's width (peg_hole: 5.05 + 2.5 mm).
CHAMFER_REACH_M = 0.00505 + 0.0025
#: What the peg's corner reaches across from the axis: its radius less, so that the chamfer
#: takes a misalignment up to the chamfer's width plus half the clearance.
CHAMFER_TAKES_M = 0.0025 + 0.00005
#: The jam: the tilted peg with the compliant and the stiff lateral gain [N/m].
COMPLIANT_N_PER_M, STIFF_N_PER_M = 50.0, 5000.0
MU = 0.3
#: The chamfer's crossing map: misalignments [m] across, lateral stiffnesses [N/m] up.
MAP_MISALIGNMENTS_M = (0.00025, 0.00075, 0.00125, 0.00175, 0.00225)
MAP_STIFFNESSES_N_PER_M = (1000.0, 2000.0, 4000.0, 6000.0, 8000.0)
MAP_KEYS = ("start.misalignment_m", "controller.gains.lateral_kp_N_per_m")
#: The finer physics step the packaged 1/3000 s is checked against [s].
FINE_STEP_S = 1.0 / 12000.0


#: Each batch's scenario and its overrides: long enough for the slowest point to be in (the
#: within batch's take under 0.3 s from contact, the search's under 1.2 s, after an approach of
#: 0.2 s), or, without the search, for the peg to have stopped on the face or gone in.
BATCHES = {
    "within": ("assembly_peg_in_hole", ("duration_s=1.0",)),
    "beyond": ("assembly_peg_search", ("duration_s=2.0",)),
    "beyond_no_search": (
        "assembly_peg_search",
        ("duration_s=1.0", "controller.gains.search=false"),
    ),
}


@cache
def batch(kind: str) -> InsertionBatch:
    """The batch ``kind`` (:data:`BATCHES`): "within" (r ≤ 2 mm), "beyond" (2-4 mm, with the
    spiral search) or "beyond_no_search" (the same points, the search off)."""
    lo, hi = WITHIN_M if kind == "within" else BEYOND_M
    points = misalignments(BATCH_SIZE, lo, hi, BATCH_SEED + (kind != "within"))
    scenario, sets = BATCHES[kind]
    return run_batch(scenario, points, overlaid(*sets), workers=2)


def _stats(b: InsertionBatch) -> str:
    t, f = b.stat("insertion_time_s"), b.stat("peak_force_N")
    parts = [f"{sum(bool(r.get('inserted')) for r in b.rows)}/{len(b.rows)} in"]
    if t is not None and f is not None:
        parts.append(f"time median {t[0]:.2f} s, max {t[1]:.2f} s; peak force median "
                     f"{f[0]:.1f} N, max {f[1]:.1f} N")  # fmt: skip
    causes = b.causes
    parts.append("failures: " + (", ".join(f"{k} {v}" for k, v in causes.items()) or "none"))
    return "; ".join(parts)


@CLAIMS.claim("assembly_within_chamfer", "assembly.1")
def assembly_within_chamfer() -> Claim:
    """From 20 seeded misalignments within the chamfer (r ≤ 2 mm, 0.1 mm clearance), the
    insertion law puts the peg 20 mm in at least 19 times (≥ 95 %)."""
    b = batch("within")
    return Claim("assembly.1", "peg-in-hole within the chamfer", "≥ 95 % of 20 inserted",
                 _stats(b), b.success_rate >= 0.95)  # fmt: skip


@CLAIMS.claim("assembly_spiral_search", "assembly.2")
def assembly_spiral_search() -> Claim:
    """From 20 seeded misalignments beyond the chamfer (2-4 mm), the spiral search finds the
    hole at least 16 times (≥ 80 %); without it, only those the chamfer still takes go in."""
    b, off = batch("beyond"), batch("beyond_no_search")
    search_s = [r["search_s"] for r in b.rows if r.get("inserted") and r.get("search_s")]
    taken = sum(float(np.hypot(*r["misalignment_m"])) <= CHAMFER_TAKES_M for r in off.rows)
    ok = b.success_rate >= 0.80 and off.success_rate < b.success_rate
    searched = float(np.median(search_s)) if search_s else 0.0
    return Claim(
        "assembly.2", "the spiral search beyond the chamfer", "≥ 80 % of 20 inserted",
        f"with the search {_stats(b)}; searched median {searched:.2f} s;"
        f" without it {sum(bool(r.get('inserted')) for r in off.rows)}/{len(off.rows)} in "
        f"({taken} within the chamfer's {1e3 * CHAMFER_TAKES_M:.2f} mm)",
        ok,
    )  # fmt: skip


#: The tilt [deg] at which two-point contact comes before l = μD: a wedge.
WEDGE_TILT_DEG = 3.0


def tilted(stiffness_N_per_m: float, tilt_deg: float = 1.0) -> RunLog:
    """The tilted peg (1° as the scenario) with the lateral stiffness ``stiffness_N_per_m``."""
    sets = [f"controller.gains.lateral_kp_N_per_m={stiffness_N_per_m}"]
    if tilt_deg != 1.0:
        sets.append(f"start.misalignment_deg={tilt_deg}")
    return run_cached("assembly_peg_tilted", *sets)


def _or_nan(value: float | None) -> float:
    return math.nan if value is None else value


#: The margin a stall's median may keep and still be on Whitney's jamming line: the moment
#: channel's noise and the soft contact's creep (a jammed peg creeps at about 0.02 mm/s) blur
#: the line by about this much (measured: the margin's spread over a stall is about ±0.15). A
#: stall beyond the line (a negative margin) is jammed too: the friction could hold more.
ON_LINE = 0.1


@CLAIMS.claim("assembly_whitney_jam", "assembly.3")
def assembly_whitney_jam() -> Claim:
    """Tilted 1° on a 20 N·m/rad wrist: with 50 N/m across the axis the peg slides in, its
    measured ratios inside Whitney's parallelogram (median margin > :data:`ON_LINE`) through
    two-point contact; with 5000 N/m it stops in the bore, the law calls it jammed (λ ≥ 1, not a
    wedge), and over the stall its ratios are on or beyond the jamming line (median margin ≤
    :data:`ON_LINE`): the friction holds the whole axial force. Tilted 3°, it
    meets two-point contact shallower than μD and wedges (λ < 1) with either gain: no
    compliance frees a wedge."""
    soft, stiff = tilted(COMPLIANT_N_PER_M), tilted(STIFF_N_PER_M)
    ms, mf = soft.metrics["insertion"], stiff.metrics["insertion"]
    inside = _or_nan(ms["jam_margin_median"])
    a = stiff.arrays
    stalled = a["law_phase"] == STALL
    end = {k: v[stalled] for k, v in a.items() if k.startswith("law_") or k == "force_meas_world_N"}
    beyond = _or_nan(jam_margin_median(end)) if stalled.any() else math.nan
    lam = mf["whitney_lambda"]
    wedges = [tilted(k, WEDGE_TILT_DEG).metrics["insertion"]
              for k in (COMPLIANT_N_PER_M, STIFF_N_PER_M)]  # fmt: skip
    wedged = all(w["outcome"] == "wedged" and (w["whitney_lambda"] or 2.0) < 1.0 for w in wedges)
    ok = (
        wedged
        and ms["inserted"] == 1
        and mf["inserted"] == 0
        and mf["outcome"] == "jammed"
        and lam is not None
        and lam >= 1.0
        and inside > ON_LINE
        and beyond <= ON_LINE
    )
    return Claim(
        "assembly.3", "a stiff lateral gain jams where a compliant one inserts",
        "Whitney: jammed where |m + μ(1 + λ) f| ≥ λ",
        f"{COMPLIANT_N_PER_M:g} N/m: {ms['outcome']} in {ms['insertion_time_s']:.2f} s, median "
        f"margin {inside:+.2f}; {STIFF_N_PER_M:g} N/m: {mf['outcome']} at "
        f"{1e3 * mf['depth_m']:.1f} mm, λ {lam:.2f}, f {mf['whitney_force_ratio']:+.2f}, "
        f"m {mf['whitney_moment_ratio']:+.2f}, median margin over the stall {beyond:+.2f}; tilted "
        f"{WEDGE_TILT_DEG:g}°: " + ", ".join(
            f"{k:g} N/m {w['outcome']} at λ {w['whitney_lambda']:.2f}"
            for k, w in zip((COMPLIANT_N_PER_M, STIFF_N_PER_M), wedges, strict=True)),
        ok,
    )  # fmt: skip


@cache
def crossing_map() -> Any:
    """The chamfer's crossing map: assembly_peg_in_hole over misalignment × lateral stiffness."""
    from ddarm.batch.stability_map import run_map  # lazy: defers matplotlib

    return run_map("assembly_peg_in_hole", (MAP_KEYS[0], list(MAP_MISALIGNMENTS_M)),
                   (MAP_KEYS[1], list(MAP_STIFFNESSES_N_PER_M)), overlaid("duration_s=1.0"),
                   workers=2)  # fmt: skip


@CLAIMS.claim("assembly_chamfer_crossing", "assembly.4")
def assembly_chamfer_crossing() -> Claim:
    """Over misalignment × lateral stiffness, the peg goes in where K e < F_z cot(α + atan μ)
    and stops on the chamfer beyond: at every point but those within one grid step of the
    line, the map agrees with the prediction."""
    from ddarm.batch.stability_map import chamfer_boundary  # lazy: defers matplotlib

    m = crossing_map()
    grid = m.grid("inserted")
    step = MAP_MISALIGNMENTS_M[1] - MAP_MISALIGNMENTS_M[0]
    boundary = chamfer_boundary("assembly_peg_in_hole", m.y_values, overlaid())
    assert boundary is not None
    limits = dict(zip(boundary[0].tolist(), boundary[1].tolist(), strict=True))
    agree = disagree = near = 0
    for i, k in enumerate(m.y_values):
        limit = limits[float(k)]
        for j, e in enumerate(m.x_values):
            if abs(e - limit) < step:
                near += 1
                continue
            predicted = e < limit
            if bool(grid[i, j] == 1.0) == predicted:
                agree += 1
            else:
                disagree += 1
    return Claim(
        "assembly.4", "the chamfer's crossing against the lateral stiffness",
        "in where K e < F_z cot(α + atan μ) (45°, μ 0.3: 0.538 F_z / K)",
        f"{agree} of {agree + disagree} points away from the line agree ({near} within "
        f"{1e3 * step:.1f} mm of it not judged)",
        disagree == 0 and agree > 0,
    )  # fmt: skip


@CLAIMS.claim("assembly_physics_step", "assembly.5")
def assembly_physics_step() -> Claim:
    """The clearance's contact at the packaged 1/3000 s step gives what 1/12000 s gives: the
    same outcomes for the compliant and the stiff tilted peg, and the jam's depth within 0.2 mm."""
    rows = []
    ok = True
    for k in (COMPLIANT_N_PER_M, STIFF_N_PER_M):
        coarse = tilted(k).metrics["insertion"]
        fine = run_cached("assembly_peg_tilted", f"controller.gains.lateral_kp_N_per_m={k}",
                          f"plant.timestep_s={FINE_STEP_S!r}").metrics["insertion"]  # fmt: skip
        same = coarse["outcome"] == fine["outcome"]
        close = coarse["inserted"] or abs(coarse["depth_m"] - fine["depth_m"]) <= 2e-4
        ok = ok and same and bool(close)
        rows.append(f"{k:g} N/m: {coarse['outcome']} / {fine['outcome']}, depth "
                    f"{1e3 * coarse['depth_m']:.2f} / {1e3 * fine['depth_m']:.2f} mm")  # fmt: skip
    run = tilted(COMPLIANT_N_PER_M)
    rtf = run.sim_time_s / run.wall_time_s
    return Claim(
        "assembly.5", "the physics step the clearance needs", "1/3000 s as 1/12000 s",
        "; ".join(rows) + f" (1/3000 s vs 1/12000 s; real-time factor {rtf:.1f})",
        ok,
    )  # fmt: skip


def assembly_figures(out_dir: Path) -> list[Path]:
    """The assembly claims' figures (:mod:`ddarm.viz.assembly_plots`): the batches' outcomes,
    Whitney's diagram with the tilted peg's ratios, the chamfer's crossing map."""
    from ddarm.batch.stability_map import chamfer_boundary, plot  # lazy: defers matplotlib
    from ddarm.viz import assembly_plots as plots  # lazy: defers matplotlib

    out_dir.mkdir(parents=True, exist_ok=True)
    batches: list[tuple[str, list[dict[str, Any]]]] = [
        ("within", batch("within").rows),
        ("beyond, search", batch("beyond").rows),
    ]
    stiff = tilted(STIFF_N_PER_M)
    lam = stiff.metrics["insertion"]["whitney_lambda"] or 1.0
    runs = [(f"1°, {COMPLIANT_N_PER_M:g} N/m (in)", tilted(COMPLIANT_N_PER_M).arrays),
            (f"1°, {STIFF_N_PER_M:g} N/m (jammed)", stiff.arrays),
            (f"{WEDGE_TILT_DEG:g}°, {STIFF_N_PER_M:g} N/m (wedged)",
             tilted(STIFF_N_PER_M, WEDGE_TILT_DEG).arrays)]  # fmt: skip
    m = crossing_map()
    boundary = chamfer_boundary("assembly_peg_in_hole", m.y_values, overlaid())
    return [
        plots.batch_figure(batches, CHAMFER_TAKES_M, out_dir / "assembly_1_2_batches.png"),
        plots.whitney_figure(runs, MU, float(lam), out_dir / "assembly_3_whitney.png"),
        plot(m, "inserted", out_dir / "assembly_4_crossing_map.png", boundary),
    ]
