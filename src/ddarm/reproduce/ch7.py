"""Chapter 7: superquadric potentials against FIRAS (Figs. 7.14-7.15).

The thesis moves a two-link arm; here a unit point mass (§7.6.1's second method of end
effector interaction) crosses the same kind of field: a 0.5 × 2 rectangle across the path to a
conical well (k = 1, s = 0.5) 1.5 units behind it, starting 2 units in front, slightly off
the axis. The thesis does not give its obstacle's dimensions; for this one the superquadric
potential needs α ≈ 10 (at α = 7 it still holds an uphill minimum), which is what is run.
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache
from typing import Any

import numpy as np
from scipy.optimize import bisect

from ddarm import planar
from ddarm.planar import load_planar_scenario
from ddarm.potentials import (
    Avoidance,
    Field,
    Firas,
    Obstacle,
    QuadraticWell,
    Rectangle,
)
from ddarm.potentials.compiled import pseudo_distance_gradient
from ddarm.potentials.minima import local_minima, simulate_point_mass
from ddarm.potentials.spec import build_obstacle
from ddarm.reproduce.claims import Claim, ClaimSet, run_cached
from ddarm.scenario import load_scenario

#: This chapter's claims, in order (ddarm.reproduce lists the chapter modules).
CLAIMS = ClaimSet()

# Figs. 7.13-7.15's field, for a point mass: a 1.5 × 1 rectangle, long side across the way up
# to the quadratic well (k = 3) above it
RECT = Rectangle(centre=(0.0, 6.0), width=1.5, height=1.0)
GOAL = np.array([-0.4, 8.5])
START = np.array([0.0, 3.5])  # below the rectangle: the approach normal to its face (7.14)
SIDE_START = np.array([-3.0, 5.0])  # Fig. 7.13's start, beside it
WELL = QuadraticWell(tuple(GOAL), k=3.0)


def firas_field() -> Field:
    return Field((Obstacle(RECT, Firas(A=1.0, r0=1.5), metric="euclidean"),), (WELL,))


def superquadric_field(alpha: float = 7.0) -> Field:
    return Field((Obstacle(RECT, Avoidance(A=1.0), alpha=alpha),), (WELL,))


@CLAIMS.claim("firas_trap", "7.13-7.15")
def firas_trap() -> Claim:
    """In the field of Figs. 7.13-7.15, for a point mass: FIRAS (r0 = 1.5) holds a local minimum
    uphill of the rectangle, which traps the mass that approaches normal to the face (7.14)
    but not the one from the side (7.13); the superquadric avoidance potential, α = 7, lets
    both reach the goal (7.15)."""
    face = RECT.centre[1] - RECT.height / 2  # the face towards the start
    below = (np.array([-1.5, face - 3.0]), np.array([1.5, face - 1e-3]))
    uphill = list(local_minima(firas_field(), *below, 8))
    runs = {
        (name, start_name): simulate_point_mass(field, start, GOAL, damping=1.0, t_end=120.0)
        for name, field in (("firas", firas_field()), ("superquadric", superquadric_field()))
        for start_name, start in (("normal", START), ("side", SIDE_START))
    }
    ok = (
        bool(uphill)
        and not runs["firas", "normal"].reached
        and runs["firas", "side"].reached
        and runs["superquadric", "normal"].reached
        and runs["superquadric", "side"].reached
    )
    return Claim(
        "7.13-7.15",
        "FIRAS traps the arm uphill of the obstacle; the superquadric potential does not",
        "FIRAS r0 = 1.5 succeeds from the side (7.13), settles in a local minimum from below "
        "(7.14); superquadric α = 7 succeeds (7.15)",
        f"FIRAS: uphill minimum at {np.round(uphill[0], 3).tolist() if uphill else None}; from "
        f"below it stops {runs['firas', 'normal'].final_distance:.2f} from the goal, from the "
        f"side it reaches it; superquadric α = 7: from below and from the side within "
        f"{max(runs['superquadric', k].final_distance for k in ('normal', 'side')):.3f}",
        ok,
    )


# -- the planar arms of §7.6 (Figs. 7.13-7.21) ----------------------------------------------
# The thesis gives neither its arms' dimensions nor its obstacles': here two links of 5 units
# (three of 3.5, 3.5, 3), a 1.5 × 1 rectangle 6 units out, the goal 2.5 units behind it in a
# quadratic well k = 3, Cartesian damping 3 (scenarios/ch7_fig7_1[3-7]_*.toml).
def planar_run(name: str, *sets: str, alpha: float | None = None) -> tuple[Any, Any]:
    """Scenario ``name`` with overrides ``sets`` (and, given ``alpha``, its first obstacle's
    α replaced), run once per process."""
    return _planar_cached(name, sets, alpha)


@lru_cache(maxsize=64)
def _planar_cached(name: str, sets: tuple[str, ...], alpha: float | None) -> tuple[Any, Any]:
    sc = load_planar_scenario(name, list(sets))
    if alpha is not None:
        first = dataclasses.replace(sc.obstacles[0], alpha=alpha)
        sc = sc.model_copy(update={"obstacles": (first, *sc.obstacles[1:])})
    return sc, planar.run_scenario(sc)


def _shadow(sc: Any, tip: np.ndarray) -> bool:
    """The tip is in front of the (first) obstacle, within its width: the uphill region."""
    o = sc.obstacles[0]
    return bool(abs(tip[0] - o.centre[0]) < o.dimensions["width"] / 2 and tip[1] < o.centre[1])


def escapes(name: str, alpha: float, t_end_s: float = 12.0) -> bool:
    """Does the tip leave the uphill region (get beside or past the obstacle) by t_end?"""
    sc, run = planar_run(name, f"duration_s={t_end_s}", alpha=alpha)
    return not _shadow(sc, run.tip_xy[-1])


def smallest_avoiding_alpha(name: str, bracket: tuple[float, float] = (0.5, 8.0)) -> float:
    """The smallest α whose tip escapes the uphill region, by bisection (scipy) on the
    escape predicate over ``bracket`` to 0.02."""
    return float(
        bisect(lambda a: 1.0 if escapes(name, a) else -1.0, *bracket, xtol=0.02, maxiter=20)
    )


@CLAIMS.claim("firas_arm", "7.13-7.14")
def firas_arm() -> Claim:
    """FIRAS (r0 = 1.5) on the two-link arm: from the first start the links' repulsion helps
    the tip round to the goal; approaching normal to the face it settles uphill."""
    sc13, r13 = planar_run("ch7_fig7_13_firas_success")
    sc14, r14 = planar_run("ch7_fig7_14_firas_trap")
    ok = r13.reached(sc13.goal_tolerance) and _shadow(sc14, r14.tip_xy[-1])
    return Claim(
        "7.13-7.14",
        "FIRAS succeeds from one start and is trapped uphill from the other",
        "7.13: reaches the goal; 7.14: settles in the local minimum uphill",
        f"7.13: {r13.final_distance:.2f} from the goal at the end; 7.14: stops at "
        f"{np.round(r14.tip_xy[-1], 2).tolist()}, in front of the face",
        ok,
    )


@CLAIMS.claim("superquadric_arm", "7.15")
def superquadric_arm() -> Claim:
    """The superquadric avoidance potential (α = 7) from the start of Fig. 7.13."""
    sc, r = planar_run("ch7_fig7_15_superquadric")
    return Claim(
        "7.15",
        "the superquadric potential (α = 7) takes the two-link arm to the goal",
        "reaches the goal",
        f"reaches it in {r.time_to_reach(sc.goal_tolerance):.1f} s; final distance "
        f"{r.final_distance:.3f}, smallest K of any link {r.min_clearance:.2f}",
        r.reached(sc.goal_tolerance),
    )


@CLAIMS.claim("min_alpha_two_link", "7.16")
def min_alpha_two_link() -> Claim:
    """The smallest α that gets the two-link tip out of the uphill region from the start of
    Fig. 7.14; with it the arm gets round the side and is stopped by its own geometry."""
    name = "ch7_fig7_16_min_alpha_two_link"
    a = smallest_avoiding_alpha(name)
    sc, run = planar_run(name, alpha=1.05 * a)
    stopped = not _shadow(sc, run.tip_xy[-1]) and not run.reached(sc.goal_tolerance)
    return Claim(
        "7.16",
        "minimum avoiding α, two links: round the obstacle, then stopped by the geometry",
        "α = 4.4; the arm cannot reach the goal",
        f"α = {a:.2f} (this geometry; the thesis' is not given); at 1.05 α the tip ends at "
        f"{np.round(run.tip_xy[-1], 2).tolist()}, {run.final_distance:.2f} from the goal",
        stopped and not escapes(name, 0.95 * a),
    )


@CLAIMS.claim("min_alpha_three_link", "7.17")
def min_alpha_three_link() -> Claim:
    """The same for the redundant three-link arm, which then snakes round to the goal."""
    name = "ch7_fig7_17_min_alpha_three_link"
    a = smallest_avoiding_alpha(name)
    sc, run = planar_run(name, "duration_s=40", alpha=1.1 * a)
    return Claim(
        "7.17",
        "minimum avoiding α, three links: the redundant arm snakes round to the goal",
        "α = 3.76; the goal is reached",
        f"α = {a:.2f}; at 1.1 α the goal is reached in "
        f"{run.time_to_reach(sc.goal_tolerance):.1f} s ({run.final_distance:.2f} at the end)",
        run.reached(sc.goal_tolerance) and not escapes(name, 0.95 * a),
    )


@CLAIMS.claim("four_obstacles", "7.18-7.19")
def four_obstacles() -> Claim:
    """Four obstacles in a conical well, start and goal interchanged."""
    sa, ra = planar_run("ch7_fig7_18_four_obstacles")
    sb, rb = planar_run("ch7_fig7_19_four_obstacles_swapped")
    ta, tb = ra.time_to_reach(sa.goal_tolerance), rb.time_to_reach(sb.goal_tolerance)
    ok = np.isfinite(ta) and np.isfinite(tb) and abs(ta - tb) <= 0.2 * min(ta, tb)
    return Claim(
        "7.18-7.19",
        "between four obstacles both ways, about the same time",
        "both reach the goal; traversal times about the same",
        f"both reach it: {ta:.2f} s and {tb:.2f} s",
        bool(ok),
    )


@CLAIMS.claim("approach", "7.20-7.21")
def approach() -> Claim:
    """The approach potential from 1 unit/s with the surface potential at a fraction f of
    the energy. With the energy conserved the contact speed is √(1 − f) of the initial one
    whatever the shape: 0.316 at the thesis' f = 0.9. The thesis' 0.06 and 0.05 unit/s
    correspond to f ≈ 0.996 (its discrete-time integration lost energy); the claim checks
    √(1 − f) at f = 0.9 and the ≤ 10 % contact at f = 0.996."""
    out = []
    for name in ("ch7_fig7_20_approach_rectangle", "ch7_fig7_21_approach_triangle"):
        for f in (0.9, 0.996):
            _, r = planar_run(name, f"approach.energy_fraction={f}")
            out.append(r.contact_speed / r.initial_speed)
    rect90, rect996, tri90, tri996 = out
    law = np.sqrt(0.1)
    ok = all(abs(v - law) < 0.02 * law for v in (rect90, tri90)) and all(
        0 < v <= 0.1 for v in (rect996, tri996)
    )
    return Claim(
        "7.20-7.21",
        "the approach potential reaches the surface gently",
        "contact at 0.06 (rectangle) and 0.05 (triangle) of 1 unit/s, surface at 90 % of E",
        f"f = 0.9: {rect90:.3f} and {tri90:.3f} (= √0.1, energy conservation); "
        f"f = 0.996: {rect996:.3f} and {tri996:.3f}",
        ok,
    )


# -- the DD Arm II in its horizontal plane (§7.7, Figs. 7.22-7.23) -----------------------------
def _tool_xy(name: str) -> np.ndarray:
    return run_cached(name).arrays["x_tool_world_m"][:, :2]


def _obstacles(name: str) -> list[Any]:
    return [build_obstacle(o) for o in load_scenario(name).gains.obstacles]


@CLAIMS.claim("ddarm_one_obstacle", "7.22")
def ddarm_one_obstacle() -> Claim:
    """Both starts reach the goal of the conical well round one obstacle."""

    dists = []
    for s in ("a", "b"):
        name = f"ch7_fig7_22_one_obstacle_{s}"
        goal = np.array(load_scenario(name).gains.goal_world_m[:2])
        dists.append(float(np.linalg.norm(_tool_xy(name)[-1] - goal)))
    return Claim(
        "7.22",
        "DD Arm II: from two starts round one obstacle to the goal",
        "the goal is always reached, no local minimum",
        f"final distances {dists[0] * 1e3:.1f} mm and {dists[1] * 1e3:.1f} mm",
        all(d < 0.02 for d in dists),
    )


@CLAIMS.claim("ddarm_two_obstacles", "7.23")
def ddarm_two_obstacles() -> Claim:
    """The path between a rectangle and a triangle: it crosses the segment joining their
    centres between them, and reaches the goal."""

    name = "ch7_fig7_23_two_obstacles"
    g = load_scenario(name).gains
    xy = _tool_xy(name)
    a, b = (np.array(o.centre) for o in g.obstacles)
    ab = b - a
    side = np.sign(ab[0] * (xy[:, 1] - a[1]) - ab[1] * (xy[:, 0] - a[0]))
    i = np.flatnonzero(np.diff(side) != 0)
    t = float(np.dot(xy[i[0]] - a, ab) / ab.dot(ab)) if len(i) else float("nan")
    dist = float(np.linalg.norm(xy[-1] - np.array(g.goal_world_m[:2])))
    return Claim(
        "7.23",
        "DD Arm II: between two obstacles to the goal",
        "the path passes between the rectangle and the triangle",
        f"crosses their centre line at {t:.2f} of the way from the rectangle; "
        f"final distance {dist * 1e3:.1f} mm",
        0.0 < t < 1.0 and dist < 0.02,
    )


@CLAIMS.claim("teleoperation", "7.7")
def teleoperation() -> Claim:
    """A scripted operator drives straight through an obstacle; the tool goes round."""
    name = "ch7_teleoperation"
    xy = _tool_xy(name)
    k = min(
        float(pseudo_distance_gradient(ob.shape, xy[::3], ob.alpha)[0].min())
        for ob in _obstacles(name)
    )
    return Claim(
        "§7.7",
        "teleoperation with avoidance potentials: the tool never enters the obstacle",
        "collisions prevented",
        f"smallest pseudo-distance K along the path {k:.3f} (> 0: outside)",
        k > 0.0,
    )
