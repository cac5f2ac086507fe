"""The hybrid supervisor (thesis §6.7.3, Fig. 6.13): position control in free space, impact
control at contact, a linear blend into integral force control, and back on contact loss."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numba
import numpy as np

from ddarm.control.controller import Command, Controller, Mode, ReferenceSample
from ddarm.control.gains import check_positive, check_range, gains
from ddarm.control.hybrid import ExplicitForceController
from ddarm.sensing import Observation


@dataclass(frozen=True)
class Phase:
    """The law that plays one phase, resolved by the scenario layer: the law's class, its
    validated gains, and the spec and preset it came from (for provenance)."""

    law: type[Controller]
    gains: Any
    spec: str
    preset: str
    #: the law as the registry found it (a :class:`~ddarm.control.registry.LawRef`): what it
    #: travels by to another process
    ref: Any = field(default=None, compare=False, repr=False)

    def __reduce__(self) -> tuple[Any, ...]:
        # the law travels by its spec (a cluster worker finds it again), and is found before
        # its gains are unpickled, so that a law file's gains class is there to be found
        law = self.law if self.ref is None else self.ref
        return (_phase, (law, self.gains, self.spec, self.preset))


def _phase(law: Any, gains: Any, spec: str, preset: str) -> Phase:
    if isinstance(law, type):  # a phase built without the registry: its class, by reference
        return Phase(law, gains, spec, preset)
    return Phase(law.cls, gains, spec, preset, law)


@gains
class SupervisorGains:
    """Which controllers play each phase, and when to switch.

    ``approach``, ``impact`` and ``contact`` name controller presets (``controllers/*.toml``);
    ``*_gains`` override their gains. ``impact = ""`` goes straight to the contact law. The
    scenario layer resolves the three into ``phases`` (approach, impact or ``None``,
    contact); a file never sets ``phases`` itself.
    Thresholds on the measured force along the reference direction [N]; ``rate_hz`` is how
    often the supervisor looks (150 Hz on the DD Arm II); the impact law is held
    ``impact_hold_s`` after contact, then its gains are blended linearly into the contact
    law's over ``blend_s`` (both must be explicit force laws for a blend).
    """

    approach: str = "position"
    impact: str = "impact"
    contact: str = "integral"
    approach_gains: dict[str, Any] = field(default_factory=dict)
    impact_gains: dict[str, Any] = field(default_factory=dict)
    contact_gains: dict[str, Any] = field(default_factory=dict)
    up_threshold_N: float = 2.0
    down_threshold_N: float = 1.0
    bidirectional: bool = True
    rate_hz: float = 150.0
    impact_hold_s: float = 0.15
    blend_s: float = 0.15
    phases: tuple[Phase | None, ...] = ()

    def __post_init__(self) -> None:
        check_range("up_threshold_N", self.up_threshold_N, 0.0, 100.0)
        check_range("down_threshold_N", self.down_threshold_N, 0.0, self.up_threshold_N)
        check_positive("rate_hz", self.rate_hz, 3000.0)
        check_range("impact_hold_s", self.impact_hold_s, 0.0, 10.0)
        check_range("blend_s", self.blend_s, 0.0, 10.0)


class Switch(NamedTuple):
    """One mode switch, as logged in ``summary.json``."""

    t_s: float
    from_mode: str
    to_mode: str
    force_N: float | None  # measured force for threshold switches; None for timed ones


#: The modes as the kernel compares them.
POSITION, IMPACT, BLEND, FORCE = (int(m) for m in Mode)
#: :func:`supervise`'s ``state`` (the supervisor's whole state, in one array): the ticks
#: computed, the mode, the time of the last contact [s], the contact point (3) [m], and the
#: number of switches the last tick took (their rows in ``events``: the mode switched to, and
#: the measured force, NaN for a timed switch).
S_TICK, S_MODE, S_CONTACT_T, S_CONTACT_X, S_SWITCHES = 0, 1, 2, 3, 6
#: Its ``settings``: ticks between decisions, the up and down thresholds [N], bidirectional
#: (0/1), the impact hold and the blend [s], and whether there is an impact law (0/1).
P_EVERY, P_UP, P_DOWN, P_BIDIRECTIONAL, P_HOLD, P_BLEND, P_IMPACT = range(7)
#: Its ``blend_ends``: the impact law's K_ff and K_fp, the contact law's own K_ff, K_fp, K_fi.
B_IMPACT_KFF, B_IMPACT_KFP, B_CONTACT_KFF, B_CONTACT_KFP, B_CONTACT_KFI = range(5)


@numba.njit(cache=True, inline="always")
def _switch_to(state: np.ndarray, events: np.ndarray, count: int, to: int, force: float) -> int:
    events[count, 0] = to
    events[count, 1] = force
    state[S_MODE] = to
    return count + 1


@numba.njit(cache=True)
def supervise(
    t_s: float,
    x_tool_world_m: np.ndarray,
    f_world_N: np.ndarray,
    direction_world: np.ndarray,
    state: np.ndarray,
    settings: np.ndarray,
    blend_ends: np.ndarray,
    blend_out: np.ndarray,
    events: np.ndarray,
) -> int:
    """One tick of the supervisor's decisions (§6.7.3, Fig. 6.13), compiled: every
    ``settings[P_EVERY]`` ticks, on the measured force along the reference direction, to
    contact (impact control, or force control without an impact law; the contact time and
    point kept) above the up threshold, and, bidirectional, back to position control below the
    down threshold; then the impact hold's end (into the blend, or force control without one)
    and the blend's end, timed from the contact. In the blend, ``blend_out`` takes the blended
    K_ff 1 → 0, K_fp −0.75 → 0, K_fi 0 → 15 (from ``blend_ends``). The switches go to the rows
    of ``events`` and their number to ``state[S_SWITCHES]``; returns it.

    The one implementation of the decisions: :meth:`Supervisor.compute` calls it, and so does
    the tick compiled whole (:mod:`ddarm.run.compiled_tick`)."""
    count = 0
    tick = int(state[S_TICK])
    if tick % int(settings[P_EVERY]) == 0:
        force = direction_world[0] * f_world_N[0]
        force += direction_world[1] * f_world_N[1]
        force += direction_world[2] * f_world_N[2]
        if state[S_MODE] == POSITION:
            if force > settings[P_UP]:
                state[S_CONTACT_T] = t_s
                for i in range(3):
                    state[S_CONTACT_X + i] = x_tool_world_m[i]
                to = IMPACT if settings[P_IMPACT] else FORCE
                count = _switch_to(state, events, count, to, force)
        elif settings[P_BIDIRECTIONAL] and force < settings[P_DOWN]:
            count = _switch_to(state, events, count, POSITION, force)
    state[S_TICK] = tick + 1
    since = t_s - state[S_CONTACT_T]
    if state[S_MODE] == IMPACT and since >= settings[P_HOLD]:
        to = BLEND if settings[P_BLEND] > 0 else FORCE
        count = _switch_to(state, events, count, to, np.nan)
    if state[S_MODE] == BLEND:
        if since >= settings[P_HOLD] + settings[P_BLEND]:
            count = _switch_to(state, events, count, FORCE, np.nan)
        else:
            a = (t_s - state[S_CONTACT_T] - settings[P_HOLD]) / settings[P_BLEND]
            a = min(max(a, 0.0), 1.0)
            blend_out[0] = (1 - a) * blend_ends[B_IMPACT_KFF] + a * blend_ends[B_CONTACT_KFF]
            blend_out[1] = (1 - a) * blend_ends[B_IMPACT_KFP] + a * blend_ends[B_CONTACT_KFP]
            blend_out[2] = a * blend_ends[B_CONTACT_KFI]
    state[S_SWITCHES] = count
    return count


class Supervisor(Controller):
    """Modes position → impact → blend → force, on measured force (§6.7.3):

    to force control (through impact control when configured) when f_m > 2 N, back to
    position control when f_m < 1 N (bidirectional only); impact control for 0.15 s from
    contact, then K_ff 1 → 0, K_fp −0.75 → 0, K_fi 0 → 15 linearly over 0.15 s (Fig. 6.13),
    the integrator starting from zero at the blend; then integral control. Decisions are
    taken at ``rate_hz``; between them the mode holds.
    """

    law = "supervisor"
    description = "hybrid supervisor: position, impact, blend, force (§6.7.3, Fig. 6.13)"
    Gains = SupervisorGains
    gains: SupervisorGains
    needs_arm = True  # handed on to phase laws that need it

    @classmethod
    def check_scenario(cls, gains: Any, scenario: Any) -> list[tuple[str, str]]:
        """Each phase's own needs, and no phase that schedules its own gains on the
        simulation it runs in (the supervisor's switches and blend would override them)."""
        problems: list[tuple[str, str]] = []
        for name, phase in zip(("approach", "impact", "contact"), gains.phases, strict=False):
            if phase is None:
                continue
            if phase.law.needs_loop_model:
                problems.append((f"controller.gains.{name}", (
                    f"{phase.law.law!r} schedules its own gains on the loop it runs in, "
                    "gains which the supervisor's switches and blend would override: run it "
                    "as the scenario's law (controller.preset), not as a phase")))  # fmt: skip
            problems += phase.law.check_scenario(phase.gains, scenario)
        return problems

    def setup(self) -> None:
        g = self.gains
        if len(g.phases) != 3:
            raise ValueError(
                "a supervisor's phases are resolved from its preset names by the scenario "
                "layer (ddarm.load_scenario, or ddarm.scenario.resolve_phases)"
            )

        def build(phase: Phase) -> Controller:
            if issubclass(phase.law, Supervisor):
                raise ValueError(f"a supervisor cannot nest another supervisor ({phase.preset!r})")
            return phase.law(phase.gains, self.period_s, self.arm)

        approach, impact, contact = g.phases
        assert approach is not None and contact is not None
        self.approach = build(approach)
        self.impact = build(impact) if impact is not None else None
        self.contact = build(contact)
        blend_i = self.impact if isinstance(self.impact, ExplicitForceController) else None
        blend_c = self.contact if isinstance(self.contact, ExplicitForceController) else None
        if g.blend_s > 0 and self.impact is not None and (blend_i is None or blend_c is None):
            raise ValueError(
                "blend_s > 0 needs explicit force laws (proportional, integral, "
                "proportional_integral) for impact and contact; set blend_s = 0 otherwise"
            )
        # the blend's ends: the impact law's gains and the contact law's own
        self._blend = (blend_i, blend_c)
        every = max(1, round(1.0 / (g.rate_hz * self.period_s)))
        self._settings = np.array([
            every, g.up_threshold_N, g.down_threshold_N, float(g.bidirectional), g.impact_hold_s,
            g.blend_s, float(self.impact is not None),
        ])  # fmt: skip
        # the blend's ends: the impact law's gains and the contact law's own
        ends = np.zeros(5)
        if blend_i is not None:
            ends[B_IMPACT_KFF : B_IMPACT_KFP + 1] = blend_i.force_gains()[:2]
        if blend_c is not None:
            ends[B_CONTACT_KFF:] = blend_c.force_gains()
        self._blend_ends = ends
        self.reset()

    def reset(self) -> None:
        for c in (self.approach, self.impact, self.contact):
            if c is not None:
                c.reset()
        self._restore_contact_gains()  # a reset mid-blend starts from the contact law's own
        self.mode = Mode.POSITION
        self.switches: list[Switch] = []
        #: (the state, the switches of the last tick, the blended gains): :func:`supervise`'s
        self._state = np.zeros(S_SWITCHES + 1)
        self._events = np.zeros((4, 2))  # a decision's switch and two timed ones, at most
        self._blend_out = np.zeros(3)
        self._axes_src: np.ndarray | None = None  # the force axes _held was made for
        self._held: tuple[np.ndarray, np.ndarray] = (np.zeros(3), np.ones(3))

    def kernel_state(self) -> tuple[np.ndarray, ...]:
        """What :func:`supervise` takes of the supervisor, for a tick compiled whole
        (:mod:`ddarm.run.compiled_tick`): its state, settings, blend ends, blended gains and
        the last tick's switches, updated in place (then :meth:`take_switches`)."""
        return self._state, self._settings, self._blend_ends, self._blend_out, self._events

    @property
    def contact_gains(self) -> tuple[float, float, float]:
        """The contact law's own (K_ff, K_fp, K_fi) where it is an explicit force law (which a
        blend moves away from, and the blend's end and a contact loss restore); zeros else."""
        ends = self._blend_ends
        return float(ends[B_CONTACT_KFF]), float(ends[B_CONTACT_KFP]), float(ends[B_CONTACT_KFI])

    @property
    def contact_point(self) -> np.ndarray | None:
        """Where the tool was at the last contact (3,) [m], None before one."""
        if not self.switches:
            return None
        return self._state[S_CONTACT_X : S_CONTACT_X + 3]

    def take_switches(self, t: float) -> None:
        """Log the switches :func:`supervise` took this tick and take them on: the mode, and
        the contact law's own gains back on contact loss and at the blend's end."""
        for to, force in self._events[: int(self._state[S_SWITCHES])]:
            mode = Mode(int(to))
            if self.mode == Mode.POSITION:  # a new contact: a new contact reference
                self._axes_src = None
            if mode in (Mode.POSITION, Mode.FORCE):
                self._restore_contact_gains()
            self.switch(t, mode, None if np.isnan(force) else float(force))

    def switch(self, t: float, to: Mode, force: float | None) -> None:
        """Log a switch to mode ``to`` at ``t`` with the measured force (None: a timed one)."""
        self.switches.append(Switch(t, self.mode.name.lower(), to.name.lower(), force))
        self.mode = to

    def _contact_reference(self, ref: ReferenceSample) -> ReferenceSample:
        """In contact the position reference along the force axes holds the contact point
        (so an impedance law's K Δx is the commanded force there, as in §6.5.3)."""
        a = ref.force_axes
        if a is not self._axes_src:  # the axes rarely change: a x_c and 1 − a kept
            x_contact = self._state[S_CONTACT_X : S_CONTACT_X + 3]
            self._axes_src, self._held = a, (a * x_contact, 1.0 - a)
        held, free = self._held
        x = held + free * ref.x_world_m
        return ref._replace(x_world_m=x, xd_world_m_s=free * ref.xd_world_m_s)

    def _restore_contact_gains(self) -> None:
        blend_c = self._blend[1]
        if blend_c is not None:
            blend_c.set_force_gains(*self.contact_gains)

    def position_axes(self, mode: Mode, force_axes: np.ndarray) -> np.ndarray:
        # the phase that reports this mode: approach, impact (or contact without one), contact;
        # a blend holds only the axes both its laws hold
        if mode == Mode.POSITION:
            laws = [self.approach]
        elif mode == Mode.IMPACT:
            laws = [self.impact or self.contact]
        elif mode == Mode.BLEND:
            laws = [self.impact or self.contact, self.contact]
        else:
            laws = [self.contact]
        held = np.ones(3, bool)
        for law in laws:
            held &= law.position_axes(law.mode, force_axes)
        if mode != Mode.POSITION:  # the force axes are held at the contact, not on the path
            held &= np.asarray(force_axes) == 0
        return held

    def compute(self, obs: Observation, ref: ReferenceSample) -> Command:
        t = ref.t_s
        if supervise(
            t, obs.x_tool_world_m, obs.f_world_N, ref.force_direction_world, self._state,
            self._settings, self._blend_ends, self._blend_out, self._events,
        ):  # fmt: skip
            if Mode.BLEND in self._events[: int(self._state[S_SWITCHES]), 0]:
                blend_c = self._blend[1]
                assert blend_c is not None
                blend_c.reset()  # the integrator starts from zero at the blend
            self.take_switches(t)
        if self.mode == Mode.POSITION:
            return self.approach.compute(obs, ref)
        ref = self._contact_reference(ref)
        if self.mode == Mode.IMPACT:
            assert self.impact is not None
            return self.impact.compute(obs, ref)
        if self.mode == Mode.BLEND:
            blend_c = self._blend[1]
            assert blend_c is not None
            k_ff, k_fp, k_fi = self._blend_out
            blend_c.set_force_gains(float(k_ff), float(k_fp), float(k_fi))
        return self.contact.compute(obs, ref)
