"""Plant parameter sets by name (the thesis' presets) and the fourth-order parameters a built
simulation's plant implies, read off its MuJoCo model."""

from __future__ import annotations

from dataclasses import replace
from typing import Protocol

import mujoco
import numpy as np

from ddarm.analysis.fourth_order import FIRST_ESTIMATE_2_7_4, MODIFIED_2_7_5, FourthOrderParams
from ddarm.control import Controller
from ddarm.errors import ScenarioError
from ddarm.plant import Plant, contact
from ddarm.run.reference import References
from ddarm.scenario import ResolvedScenario
from ddarm.sensing import SensorModel


class BuiltSimulation(Protocol):
    """What the models read off a built simulation (:class:`ddarm.run.loop.Simulation` is one):
    the scenario, the plant, the sensors, the law, the references, the loop period and the
    start pose."""

    resolved: ResolvedScenario
    plant: Plant
    sensors: SensorModel
    references: References
    period_s: float
    q0: np.ndarray

    @property
    def controller(self) -> Controller: ...


#: Named plants: (parameters, which model) for ``ddarm analyze --plant``.
PRESETS: dict[str, tuple[FourthOrderParams, str]] = {
    "thesis4": (MODIFIED_2_7_5, "fourth"),
    "thesis4_first": (FIRST_ESTIMATE_2_7_4, "fourth"),
    "thesis2": (MODIFIED_2_7_5, "second"),
}


def fourth_order_of(sim: BuiltSimulation) -> FourthOrderParams:
    """The fourth-order parameters of a built simulation's plant (see
    :func:`params_from_scenario`); the surface's k3 is its spring's at the moment of the call."""
    rs = sim.resolved
    m = sim.plant.model
    lay = sim.plant.layout
    if lay.env_dof < 0 and not lay.contact_rendered:
        raise ScenarioError(rs.source, [("plant.environment", "analysis needs an environment")])
    quill = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "quill"))
    m_tool = float(m.body_subtreemass[lay.tool_body])
    off_axes = sim.references.at(0.0).force_selection is not None
    if quill >= 0 and lay.held_joints and not off_axes:  # the DD Arm II: what moves with j3
        mA = float(m.body_subtreemass[quill]) - m_tool
    elif off_axes or not lay.held_joints:
        # the inertia along n: an arm whose force drives every joint, or a direction off the
        # world axes (a tilted surface), whose force loop runs through the planar joints too
        mA = arm_mass_along_force(sim) - m_tool
    else:
        raise ScenarioError(rs.source, [("plant.model", (
            "the fourth-order model reads m_A from the DD Arm II's body 'quill' (what moves with "
            "its z slide), or from the inertia of an arm whose force drives every joint; this "
            "arm holds a wrist and has no 'quill'"))])  # fmt: skip
    sensor_z = lay.sensor_dof.start + 2
    if lay.contact_rendered:  # fixed geometry: the tool alone meets MuJoCo's calibrated contact
        mB = m_tool
        surface = contact.rendered(m, lay.env_pairs[0], lay.tool_body)
        k3, c3 = surface.stiffness_N_per_m, surface.damping_Ns_per_m
    else:  # the tool and the surface's moving body on its slide joint's spring
        mB = m_tool + float(m.body_subtreemass[lay.env_body])
        k3 = float(m.jnt_stiffness[m.dof_jntid[lay.env_dof]])
        c3 = float(m.dof_damping[lay.env_dof])
    gains = rs.gains
    kv = getattr(gains, "kv_Ns_per_m", None)
    if kv is None and hasattr(gains, "contact"):
        kv = 10.0
    return FourthOrderParams(
        mA=mA,
        mB=mB,
        k2=float(m.jnt_stiffness[m.dof_jntid[sensor_z]]),
        k3=k3,
        c1=float(kv if kv is not None else 10.0),
        c2=float(m.dof_damping[sensor_z]),
        c3=c3,
    )


def arm_mass_along_force(sim: BuiltSimulation) -> float:
    """The mass [kg] the Cartesian force moves along the scenario's force direction n, at the
    start configuration, for an arm whose force drives every joint (its tool frame held by
    the posture hold's orientation PD, :mod:`ddarm.control.posture`): 1 / (nᵀ J_v M⁻¹ J_vᵀ n),
    the tool's free-orientation mass, tool included, of the plant itself (MuJoCo's M and
    tool-tip Jacobian at the start, the sensor slides at rest: not the controller's model,
    which has its modelling errors). The orientation PD is slow beside the contact's ring, so
    the tool turns nearly freely at the ring's frequencies; the rigid-orientation mass
    nᵀ Λ_vv n is the other bound (tests/test_panda.py compares both with the simulation).

    On an arm whose laws hold a wrist (the DD Arm II, along a direction off the world axes:
    a tilted surface), the force moves the leading joints it drives, the wrist held rigid by
    its joint PD: M and J_v are theirs."""
    n = sim.references.at(0.0).force_direction_world  # −z without a force reference
    M, Jv = plant_arm_inertia(sim)
    f = sim.plant.layout.force_joints
    M, Jv = M[:f, :f], Jv[:, :f]
    return float(1.0 / (n @ Jv @ np.linalg.solve(M, Jv.T) @ n))


def plant_arm_inertia(sim: BuiltSimulation) -> tuple[np.ndarray, np.ndarray]:
    """The plant's arm mass matrix (joints, joints) and tool-tip linear Jacobian (3, joints)
    at the start configuration, with the sensor slides rigid (MuJoCo's, of the true arm)."""
    m, lay = sim.plant.model, sim.plant.layout
    d = mujoco.MjData(m)
    d.qpos[lay.arm_qpos] = sim.q0
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    jacp = np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jacp, None, lay.tool_site)
    arm = lay.arm_dof
    return full[arm, arm], jacp[:, arm]


def with_overrides(p: FourthOrderParams, values: dict[str, float]) -> FourthOrderParams:
    """``p`` with some of mA, mB, k2, k3, c1, c2, c3 replaced."""
    bad = set(values) - {"mA", "mB", "k2", "k3", "c1", "c2", "c3"}
    if bad:
        raise ScenarioError(
            "--set",
            [
                (k, "unknown plant parameter; expected one of mA, mB, k2, k3, c1, c2, c3")
                for k in sorted(bad)
            ],
        )
    return replace(p, **values)
