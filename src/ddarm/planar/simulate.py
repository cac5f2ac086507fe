"""Planar arms in artificial potentials (thesis §7.6): ``models/planar2.xml`` and
``models/planar3.xml`` simulated in MuJoCo.

Avoidance (§7.6.1's first method): the field's force on the end effector, less a Cartesian
damping, goes to the joints through the tip Jacobian, τ = J_tipᵀ (−∇U − D ẋ); with link
interaction on, every link also feels the obstacles' force at its point closest to each
obstacle, through that point's Jacobian (§7.6.2, eqs. 7.54-7.56). The closest point is the
scan of :mod:`ddarm.potentials.links` (``link_samples``, ``closest_samples``) without its
refinement, the tip and every link's samples taken in one field evaluation a step;
``closest_point_on_link`` adds the refinement for a single link.

Approach (§7.6.1's second method): the end effector moves as a unit point mass would under
the approach potential along x, position-controlled along y, by resolved acceleration,
q̈ = J⁻¹ (ẍ − J̇ q̇), τ = M q̈ + c. The surface potential A is re-set every step to 90 % of
the point mass's kinetic plus potential energy (§7.6.3).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import mujoco
import numpy as np

from ddarm.core import paths as search
from ddarm.core.jsonsafe import dumps
from ddarm.errors import ModelFileError
from ddarm.planar.scenario import PlanarScenario
from ddarm.potentials import Approach, Field, Obstacle, links
from ddarm.potentials.energies import make_well
from ddarm.potentials.spec import build_field
from ddarm.results.outputs import RUN_FILES, output_folder

ARMS = ("planar2", "planar3")


@dataclass(frozen=True)
class PlanarArm:
    """A planar arm model: its links (bodies ``link1``…) and the ``tip`` site."""

    name: str
    model: mujoco.MjModel

    @classmethod
    def load(cls, name: str) -> PlanarArm:
        path = search.locate("model", name)
        if path is None:
            raise ModelFileError(name, f"no such planar arm (known: {', '.join(ARMS)})")
        return cls(path.stem, mujoco.MjModel.from_xml_path(str(path)))

    @cached_property
    def n_links(self) -> int:
        return int(self.model.nu)

    @cached_property
    def link_bodies(self) -> list[int]:
        return [self.model.body(f"link{i + 1}").id for i in range(self.n_links)]

    @cached_property
    def tip_site(self) -> int:
        return int(self.model.site("tip").id)

    def joints_xy(self, data: mujoco.MjData) -> np.ndarray:
        """Base, every joint and the tip in the plane: (n_links + 1, 2)."""
        pts = [data.xpos[b][:2] for b in self.link_bodies]
        return np.array([*pts, data.site_xpos[self.tip_site][:2]])

    def tip_jacobian(self, data: mujoco.MjData) -> np.ndarray:
        jacp = np.zeros((3, self.model.nv))
        mujoco.mj_jacSite(self.model, data, jacp, None, self.tip_site)
        return jacp[:2]


@dataclass(frozen=True)
class PlanarRun:
    """One simulated motion: time, joint angles, every joint's position, and its outcome."""

    t_s: np.ndarray
    q_rad: np.ndarray  # (n, n_links)
    joints_xy: np.ndarray  # (n, n_links + 1, 2): base … tip
    min_clearance: float  # smallest pseudo-distance K of any link sample to any obstacle
    goal: np.ndarray | None = None

    @property
    def tip_xy(self) -> np.ndarray:
        return self.joints_xy[:, -1]

    @property
    def final_distance(self) -> float:
        if self.goal is None:
            return float("nan")
        return float(np.linalg.norm(self.tip_xy[-1] - self.goal))

    def reached(self, tol: float = 0.05) -> bool:
        return self.final_distance < tol

    def time_to_reach(self, tol: float = 0.05) -> float:
        """The first time the tip comes within ``tol`` of the goal (∞ when it never does)."""
        if self.goal is None:
            return float("inf")
        d = np.linalg.norm(self.tip_xy - self.goal, axis=1)
        hit = np.flatnonzero(d < tol)
        return float(self.t_s[hit[0]]) if len(hit) else float("inf")


def simulate_avoidance(
    arm: PlanarArm,
    field: Field,
    q0_rad: np.ndarray,
    goal: np.ndarray,
    damping: float = 2.0,
    t_end_s: float = 30.0,
    link_interaction: bool = True,
    link_samples: int = 17,
    max_force: float = 50.0,
) -> PlanarRun:
    """Avoidance (τ = Jᵀ F at the tip plus each link's closest-point force, eqs. 7.54-7.56)
    from rest at ``q0_rad``, the closest point the best of ``link_samples`` along each link;
    forces are limited to ``max_force`` so the explicit control step stays stable near a
    surface, where −∇U grows without bound."""
    m = arm.model
    d = mujoco.MjData(m)
    d.qpos[:] = q0_rad
    mujoco.mj_forward(m, d)
    steps = round(t_end_s / m.opt.timestep)
    nl = arm.n_links
    q_log = np.empty((steps + 1, nl))
    j_log = np.empty((steps + 1, nl + 1, 2))
    min_k = np.inf
    jacp = np.zeros((3, m.nv))
    reach = [(np.asarray(ob.shape.centre, float), influence_radius(ob)) for ob in field.obstacles]

    def clip(f: np.ndarray) -> np.ndarray:
        norm = np.linalg.norm(f, axis=-1, keepdims=True)
        return f * np.minimum(1.0, max_force / np.maximum(norm, 1e-300))

    for k in range(steps + 1):
        joints = arm.joints_xy(d)
        q_log[k], j_log[k] = d.qpos, joints
        if k == steps:
            break
        J = arm.tip_jacobian(d)
        f_tip = -damping * (J @ d.qvel)
        for w in field.wells:
            f_tip -= w.potential_gradient(joints[-1:])[1][0]
        # one evaluation per obstacle for the tip and every link sample
        pts = np.concatenate([joints[-1:], links.link_samples(joints, link_samples)])
        link_forces = []
        for ob, (centre, radius) in zip(field.obstacles, reach, strict=True):
            d2 = np.einsum("ij,ij->i", pts - centre, pts - centre)
            if d2.min() > radius**2:
                continue  # every point is where the obstacle's force is negligible
            K, _, G = ob.evaluate(pts)
            f_tip -= G[0]
            min_k = min(min_k, float(K[1:].min()))
            if link_interaction:
                for i, j in enumerate(1 + links.closest_samples(K[1:], nl)):
                    link_forces.append((i, pts[j], clip(-G[j])))
        tau = J.T @ clip(f_tip)
        for i, p, f in link_forces:
            mujoco.mj_jac(m, d, jacp, None, np.array([p[0], p[1], 0.0]), arm.link_bodies[i])
            tau += jacp[:2].T @ f
        d.ctrl[:] = tau
        mujoco.mj_step(m, d)
    t = np.arange(steps + 1) * m.opt.timestep
    return PlanarRun(t, q_log, j_log, min_k, np.asarray(goal, float))


def influence_radius(ob: Obstacle, grad_tol: float = 1e-4) -> float:
    """A radius about the obstacle's centre beyond which |∇U| < ``grad_tol`` · A: grown
    until the energy's slope at the smallest K on that circle is below it (K grows outward,
    its level sets nested, so the circle bounds everything outside it)."""
    c = np.asarray(ob.shape.centre, float)
    ang = np.linspace(0.0, 2 * np.pi, 96, endpoint=False)
    ring = np.column_stack([np.cos(ang), np.sin(ang)])
    r = 2.0 * max(pr.offset for pr in ob.shape.profiles())
    for _ in range(60):
        K = ob.evaluate(c + r * ring)[0]
        _, dU = ob.energy(np.array([K.min()]), ob.alpha)
        if abs(float(dU[0])) < grad_tol * max(float(ob.energy.A), 1e-12):
            return r
        r *= 1.25
    return float("inf")


@dataclass(frozen=True)
class ApproachRun(PlanarRun):
    contact_speed: float = float("nan")  # tip speed when it first reaches K ≤ contact_k
    initial_speed: float = float("nan")


def simulate_approach(
    arm: PlanarArm,
    obstacle: Obstacle,
    q0_rad: np.ndarray,
    speed: float = 1.0,
    t_end_s: float = 10.0,
    energy_fraction: float = 0.9,
    y_gain: tuple[float, float] = (100.0, 20.0),
    contact_k: float = 1e-3,
) -> ApproachRun:
    """The tip starts at ``speed`` along +x towards ``obstacle`` (whose energy must be
    ``Approach``); x moves as a unit point mass under the approach potential, y is held by a
    PD law (``y_gain`` = (kp, kd)); joints follow by resolved acceleration. A is re-set each
    step to ``energy_fraction`` of the mass's kinetic plus potential energy."""
    if not isinstance(obstacle.energy, Approach):
        raise ValueError("simulate_approach needs an obstacle with the Approach energy")
    m = arm.model
    d = mujoco.MjData(m)
    d.qpos[:] = q0_rad
    mujoco.mj_forward(m, d)
    J = arm.tip_jacobian(d)
    d.qvel[:] = np.linalg.pinv(J) @ np.array([speed, 0.0])
    mujoco.mj_forward(m, d)
    y0 = float(arm.joints_xy(d)[-1, 1])
    dt = m.opt.timestep
    steps = round(t_end_s / dt)
    nl = arm.n_links
    q_log = np.empty((steps + 1, nl))
    j_log = np.empty((steps + 1, nl + 1, 2))
    M = np.zeros((m.nv, m.nv))
    # the approach potential's shape u(K); its height A is set each step
    unit = Obstacle(obstacle.shape, Approach(1.0), obstacle.alpha, obstacle.beta)
    contact_speed, n_done = float("nan"), steps
    prev_J = J
    for k in range(steps + 1):
        joints = arm.joints_xy(d)
        q_log[k], j_log[k] = d.qpos, joints
        J = arm.tip_jacobian(d)
        v = J @ d.qvel
        K, u, G1 = unit.evaluate(joints[-1:])
        if contact_k >= K[0]:
            contact_speed, n_done = float(np.linalg.norm(v)), k
            break
        if k == steps:
            break
        # the surface potential's height A is re-set to 90 % of the current kinetic plus
        # potential energy, the potential energy A·u(K) taken in the re-set potential itself:
        # A = f (E_k + A u)  ⇒  A = f E_k / (1 − f u)   (§7.6.3)
        f = energy_fraction
        A = f * 0.5 * float(v[0] ** 2) / (1.0 - f * float(u[0]))
        ax = -A * float(G1[0, 0])
        ay = y_gain[0] * (y0 - joints[-1, 1]) - y_gain[1] * v[1]
        Jdot_qd = (J - prev_J) / dt @ d.qvel
        prev_J = J
        qdd = np.linalg.pinv(J) @ (np.array([ax, ay]) - Jdot_qd)
        mujoco.mj_fullM(m, d, M)
        d.ctrl[:] = M @ qdd + d.qfrc_bias - d.qfrc_passive
        mujoco.mj_step(m, d)
    t = np.arange(n_done + 1) * dt
    return ApproachRun(
        t,
        q_log[: n_done + 1],
        j_log[: n_done + 1],
        float("nan"),
        None,
        contact_speed=contact_speed,
        initial_speed=speed,
    )


# -- scenarios ------------------------------------------------------------------------------
def scenario_field(sc: PlanarScenario) -> Field:
    """The scenario's obstacles and well as a ``Field``, by the potentials' one builder
    (:func:`ddarm.potentials.spec.build_field`)."""
    w = sc.well
    well = make_well(w.kind, w.goal, w.k, w.s)
    return build_field(sc.obstacles, () if well is None else (well,))


def run_scenario(sc: PlanarScenario) -> PlanarRun:
    """The scenario's motion: approach or avoidance, from rest at its start joints."""
    arm = PlanarArm.load(sc.arm)
    field = scenario_field(sc)
    q0 = np.array(sc.start_joints_rad)
    if sc.mode == "approach":
        ob = next(o for o in field.obstacles if isinstance(o.energy, Approach))
        return simulate_approach(
            arm,
            ob,
            q0,
            speed=sc.approach.speed,
            t_end_s=sc.duration_s,
            energy_fraction=sc.approach.energy_fraction,
        )
    return simulate_avoidance(
        arm,
        field,
        q0,
        np.array(sc.well.goal),
        damping=sc.damping,
        t_end_s=sc.duration_s,
        link_interaction=sc.link_interaction,
    )


def summary(sc: PlanarScenario, run: PlanarRun) -> dict[str, object]:
    """The outcome of a planar run, as ``summary.json`` holds it."""
    tol = sc.goal_tolerance
    out: dict[str, object] = {
        "scenario": sc.name,
        "kind": "planar",
        "arm": sc.arm,
        "mode": sc.mode,
        "sim_time_s": float(run.t_s[-1]),
        "tip_final": run.tip_xy[-1].tolist(),
    }
    if sc.mode == "avoidance":
        out |= {
            "reached": run.reached(tol),
            "final_distance": run.final_distance,
            "time_to_reach_s": run.time_to_reach(tol),
            "min_clearance_K": run.min_clearance,
        }
    else:
        assert isinstance(run, ApproachRun)
        out |= {
            "contact_speed": run.contact_speed,
            "initial_speed": run.initial_speed,
            "contact_speed_ratio": run.contact_speed / run.initial_speed,
        }
    return out


def save(sc: PlanarScenario, run: PlanarRun, out_dir: Path, force: bool = False) -> dict[str, Path]:
    """run.npz (t_s, q_rad, joints_xy) and summary.json as the folder ``out_dir``, whole or
    not at all (:mod:`ddarm.results.outputs`); the plot is the viz layer's
    (:func:`ddarm.viz.planar_plots.write_planar_plots`)."""

    with output_folder(Path(out_dir), force, names=RUN_FILES) as staged:
        write_into(sc, run, staged)
    return {"npz": Path(out_dir) / "run.npz", "summary": Path(out_dir) / "summary.json"}


def write_into(sc: PlanarScenario, run: PlanarRun, out_dir: Path) -> dict[str, Path]:
    """run.npz and summary.json into an existing folder (a staging folder)."""

    paths = {"npz": out_dir / "run.npz", "summary": out_dir / "summary.json"}
    np.savez_compressed(paths["npz"], t_s=run.t_s, q_rad=run.q_rad, joints_xy=run.joints_xy)
    paths["summary"].write_text(dumps(summary(sc, run), indent=2) + "\n")
    return paths
