"""The thesis' models of a scenario, read off the simulation it builds: its plant's fourth-order
parameters (eq. 2.32) and its sampled-data loop (chapter 8's model of the loop's sampling)."""

from __future__ import annotations

from ddarm.analysis.fourth_order import FourthOrderParams
from ddarm.analysis.sampled import SampledLoop
from ddarm.run import loop
from ddarm.run.loop_model import loop_model
from ddarm.run.plant_params import fourth_order_of
from ddarm.scenario import load_scenario


def params_from_scenario(name: str, overrides: list[str] | None = None) -> FourthOrderParams:
    """The fourth-order parameters of a scenario's plant: m_A (everything moving with joint 3
    up to the sensor spring), m_B (tool + surface), k2 and c2 (the sensor slides), k3 and c3
    (the surface's mount) and c1 = the controller's K_v (10 if it has none)."""
    return fourth_order_of(loop.build(load_scenario(name, overrides or [])))


def sampled_loop(scenario: str, overrides: list[str] | None = None) -> SampledLoop:
    """The sampled-data loop of ``scenario``: its plant (``params_from_scenario``), its loop
    rate, its force sensor's schedule over one pattern, its velocity window on the axis, its
    torque scale, its law's K_v and integrator."""
    return loop_model(loop.build(load_scenario(scenario, overrides or [])))
