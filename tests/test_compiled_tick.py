"""The tick compiled whole (ddarm.run.compiled_tick) against the general tick: the same bits
in every array a run writes, the same switches and counts, the same failures; and which runs
take it."""

from __future__ import annotations

import functools
from collections.abc import Iterator

import numpy as np
import pytest

from ddarm.control import Mode
from ddarm.errors import NonFiniteTorqueError, SimulationUnstableError
from ddarm.results.runlog import RunLog
from ddarm.run import compiled_tick, loop
from ddarm.scenario import load_scenario


@pytest.fixture(autouse=True)
def always_compiled(monkeypatch: pytest.MonkeyPatch) -> None:
    """Runs of any length take the compiled tick where they can, cached or not (its policy
    for short uncached runs is tested on its own, below)."""
    monkeypatch.setattr(compiled_tick, "WORTH_COMPILING_TICKS", 0)


@pytest.fixture
def general() -> Iterator[None]:
    """Runs to the end take the general tick while the fixture holds."""
    loop.Simulation.compiled = False
    try:
        yield
    finally:
        loop.Simulation.compiled = True


def run_both(name: str, sets: list[str]) -> tuple[RunLog, RunLog, loop.Simulation]:
    """(the general tick's log, the compiled tick's log, the compiled run's simulation)."""
    loop.Simulation.compiled = False
    try:
        slow = loop.run(loop.build(load_scenario(name, sets)))
    finally:
        loop.Simulation.compiled = True
    sim = loop.build(load_scenario(name, sets))
    sim.reset()
    assert compiled_tick.compiles(sim), f"{name} should take the compiled tick"
    fast = loop.run(sim)
    assert sim.tick_path == "compiled"
    return slow, fast, sim


def assert_same_run(a: RunLog, b: RunLog) -> None:
    assert sorted(a.arrays) == sorted(b.arrays)
    differ = [k for k in a.arrays if not np.array_equal(a.arrays[k], b.arrays[k], equal_nan=True)]
    assert not differ, f"arrays that differ between the general and the compiled tick: {differ}"
    assert a.switches == b.switches
    timed = {"real_time_factor", "wall_time_s"}  # the one thing that should differ
    assert {k: v for k, v in a.metrics.items() if k not in timed} == {
        k: v for k, v in b.metrics.items() if k not in timed
    }
    assert type(a.error) is type(b.error)


# Each shipped law the compiled tick plays: open-loop, proportional and integral force
# control, the supervisor with a PD approach, with and without an impact law, through
# contact, impact, the blend (which ends at 0.53 s in Fig. 6.13), integral control and
# contact loss; full_task (the potentials' approach) below.
RELEASE = ["reference.force.segments=[{start_s=0.0, force_N=20.0}, {start_s=0.7, force_N=0.0}]"]
CASES = [
    ("press_soft", ["duration_s=1.0"]),
    ("ch6_fig6_1_proportional", ["duration_s=1.0"]),
    ("ch6_fig6_17_steel_x_integral", ["duration_s=1.0"]),
    ("ch6_fig6_10_integral_impact", ["duration_s=1.5"]),
    ("ch6_fig6_13_impact_transition", ["duration_s=1.0"]),
    ("ch6_fig6_19_steel_x_impact", ["duration_s=1.5"]),
    # the supervisor without an impact law (straight to integral control), one-way (no
    # return to position control), and with an anti-windup bound on the contact law
    (
        "ch6_fig6_13_impact_transition",
        ["duration_s=1.0", 'controller.gains.impact=""', "controller.gains.blend_s=0"],
    ),
    # the force reference dropped to 0 N at 0.7 s: contact lost, and made again and again
    # (a new contact point each time), bidirectional and not
    ("ch6_fig6_13_impact_transition", [*RELEASE, "duration_s=1.5"]),
    (
        "ch6_fig6_13_impact_transition",
        [*RELEASE, "duration_s=1.5", "controller.gains.bidirectional=false"],
    ),
    (
        "ch6_fig6_13_impact_transition",
        ["duration_s=1.0", "controller.gains.contact_gains={anti_windup_N=4.0}"],
    ),
]


@functools.cache
def full_task_runs() -> tuple[RunLog, RunLog, loop.Simulation]:
    """The flagship whole (potentials, contact, impact, blend, integral control, the
    chapter-6 ramp) through both ticks, once for the tests that read it."""
    loop.Simulation.compiled = False
    try:
        slow = loop.run(loop.build(load_scenario("full_task")))
    finally:
        loop.Simulation.compiled = True
    sim = loop.build(load_scenario("full_task"))  # 2700 ticks: compiled, cached or not
    fast = loop.run(sim)
    assert sim.tick_path == "compiled"
    return slow, fast, sim


def test_full_task_through_the_compiled_tick_writes_the_general_ticks_bits():
    slow, fast, _ = full_task_runs()
    assert_same_run(slow, fast)


@pytest.mark.parametrize(("name", "sets"), CASES, ids=[f"{c[0]}-{i}" for i, c in enumerate(CASES)])
def test_the_compiled_tick_writes_the_general_ticks_bits(name, sets):
    slow, fast, _ = run_both(name, sets)
    assert_same_run(slow, fast)


def test_full_task_plays_every_phase_through_the_compiled_tick():
    """The flagship's every mode is recorded, and its switches are the supervisor's own
    (threshold ones with a force, timed ones without), in Fig. 6.13's order."""
    _, fast, sim = full_task_runs()
    modes = set(np.unique(fast.arrays["mode"]).tolist())
    assert modes == {int(m) for m in Mode}
    sw = fast.switches
    assert [(s["from"], s["to"]) for s in sw[:3]] == [
        ("position", "impact"),
        ("impact", "blend"),
        ("blend", "force"),
    ]
    assert sw[0]["force_N"] > sim.controller.gains.up_threshold_N
    assert sw[1]["force_N"] is None
    # the supervisor took on the kernel's state: the contact point is the tool's at contact
    k = round(sw[0]["t_s"] * 300)
    np.testing.assert_array_equal(
        sim.controller.contact_point, fast.arrays["x_tool_meas_world_m"][k]
    )


def test_a_run_stepped_then_run_to_the_end_is_the_same_run(general):
    """Ticks stepped one at a time (the general tick), then the rest run (the compiled one):
    the same bits as a run through the general tick alone."""
    sets = ["duration_s=1.0"]
    whole = loop.run(loop.build(load_scenario("ch6_fig6_13_impact_transition", sets)))
    loop.Simulation.compiled = True
    sim = loop.build(load_scenario("ch6_fig6_13_impact_transition", sets))
    for _ in range(137):
        sim.step()
    assert compiled_tick.compiles(sim)
    assert_same_run(whole, sim.run())


def test_a_run_done_runs_again_to_its_log():
    """run() on a simulation that has run to its end (or failed) returns its log again."""
    sim = loop.build(load_scenario("press_soft", ["duration_s=0.05"]))
    first = sim.run()
    again = sim.run()
    assert_same_run(first, again)


def test_a_clamped_press_counts_the_same_ticks():
    slow, fast, _ = run_both(
        "press_soft", ["duration_s=0.3", "reference.force.segments=[{start_s=0.0, force_N=400.0}]"]
    )
    assert fast.metrics["torque_clamp_ticks"] == 90
    assert_same_run(slow, fast)


def test_a_diverging_run_stops_at_the_same_tick_with_the_same_error():
    slow, fast, _ = run_both("press_soft", ['plant.integrator="RK4"'])
    assert isinstance(fast.error, SimulationUnstableError)
    assert fast.error.sim_time_s == slow.error.sim_time_s  # type: ignore[union-attr]
    assert_same_run(slow, fast)


def test_a_non_finite_gain_never_reaches_the_motors():
    """A NaN force gain (set on the law before the run): the compiled tick refuses the torque
    as the general tick does, at tick 0, and the motors keep their zero."""
    logs = []
    for compiled in (False, True):
        loop.Simulation.compiled = compiled
        try:
            sim = loop.build(load_scenario("press_soft", ["duration_s=0.1"]))
            sim.reset()
            sim.controller.core.k_ff = float("nan")
            logs.append(loop.run(sim))
        finally:
            loop.Simulation.compiled = True
        assert isinstance(logs[-1].error, NonFiniteTorqueError)
        assert not sim.plant.data.ctrl.any()
    assert logs[0].error.joint == logs[1].error.joint  # type: ignore[union-attr]
    assert len(logs[1].arrays["t_s"]) == 0


@pytest.mark.parametrize(
    ("name", "sets"),
    [
        ("position_path", []),  # the PD law alone: the general tick's
        ("ch6_fig6_12_impedance_impact", []),  # an impedance law as the contact phase
        ("ch8_panda_tracking", []),  # a posture hold
        ("press_soft", ["sensors.accelerometer=true"]),
        ("press_soft", ["faults.force_latency_ms=5"]),
    ],
)
def test_what_the_compiled_tick_does_not_play_takes_the_general_tick(name, sets):
    sim = loop.build(load_scenario(name, [*sets, "duration_s=0.1"]))
    sim.reset()
    assert not compiled_tick.compiles(sim)


def test_a_subclass_that_changes_what_the_kernel_plays_takes_the_general_tick():
    """A subclass of a shipped explicit law that overrides its reset (the kernel would skip
    it), and a supervisor whose contact law is such a subclass."""
    from ddarm.control.integral import IntegralForceController

    class Leaky(IntegralForceController):
        law = "leaky"

        def reset(self) -> None:
            super().reset()
            self.core.integral[:] = 1.0

    sim = loop.build(load_scenario("ch6_fig6_2_integral", ["duration_s=0.1"]))
    sim.controller = Leaky(sim.controller.gains, sim.period_s, sim.arm)
    sim.reset()
    assert not compiled_tick.compiles(sim)
    sup = loop.build(load_scenario("full_task", ["duration_s=0.1"]))
    sup.reset()
    assert compiled_tick.compiles(sup)
    sup.controller.contact = Leaky(sup.controller.contact.gains, sup.period_s, sup.arm)
    assert not compiled_tick.compiles(sup)


def test_a_patched_law_takes_the_general_tick():
    """A law whose compute is replaced on the instance (a spy, a wrapper) is called."""
    sim = loop.build(load_scenario("press_soft", ["duration_s=0.1"]))
    calls = []
    compute = sim.controller.compute

    def spy(obs, ref):
        calls.append(obs.t_s)
        return compute(obs, ref)

    sim.controller.compute = spy  # type: ignore[method-assign]
    sim.reset()
    assert not compiled_tick.compiles(sim)
    loop.run(sim)
    assert len(calls) == sim.n_ticks


def test_a_short_run_compiles_the_tick_only_where_it_pays(monkeypatch):
    """A run shorter than WORTH_COMPILING_TICKS takes the general tick while the compiled
    tick's kernels are not cached (compiling them would cost the first run more than they
    save it), and the compiled one once they are; a longer run compiles them."""
    monkeypatch.setattr(compiled_tick, "WORTH_COMPILING_TICKS", 600)
    held = {"act": False}
    monkeypatch.setattr(compiled_tick, "cached", lambda kernel: held["act"])
    ticks = {}
    for duration, is_cached in ((1.0, False), (1.0, True), (2.0, False)):
        held["act"] = is_cached
        sim = loop.build(load_scenario("press_soft", [f"duration_s={duration}"]))
        loop.run(sim)
        ticks[duration, is_cached] = sim.tick_path
    assert ticks == {
        (1.0, False): "general",  # 300 ticks, not cached
        (1.0, True): "compiled",
        (2.0, False): "compiled",  # 600 ticks: worth compiling
    }
