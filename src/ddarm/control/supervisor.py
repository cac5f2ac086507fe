"""The hybrid supervisor (thesis §6.7.3, Fig. 6.13): position control in free space, impact
control at contact, a linear blend into integral force control, and back on contact loss."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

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
        self._contact_gains = blend_c.force_gains() if blend_c is not None else None
        self._every = max(1, round(1.0 / (g.rate_hz * self.period_s)))
        self.reset()

    def reset(self) -> None:
        for c in (self.approach, self.impact, self.contact):
            if c is not None:
                c.reset()
        self.mode = Mode.POSITION
        self.switches: list[Switch] = []
        self._tick = 0
        self._contact_t = 0.0
        self._x_contact: np.ndarray | None = None
        self._axes_src: np.ndarray | None = None  # the force axes _held was made for
        self._held: tuple[np.ndarray, np.ndarray] = (np.zeros(3), np.ones(3))

    @property
    def every_ticks(self) -> int:
        """Ticks between the supervisor's decisions (``rate_hz`` at the loop's period)."""
        return self._every

    @property
    def ticks(self) -> int:
        """The ticks computed since the last reset."""
        return self._tick

    @property
    def contact_time_s(self) -> float:
        """When the last contact was made [s]."""
        return self._contact_t

    @property
    def contact_gains(self) -> tuple[float, float, float] | None:
        """The contact law's own (K_ff, K_fp, K_fi), which a blend moves away from and the
        end of a blend or a contact loss restores (None: a contact law that does not blend)."""
        return self._contact_gains

    @property
    def contact_point(self) -> np.ndarray | None:
        """Where the tool was at the last contact (3,) [m], None before one."""
        return self._x_contact

    def adopt(self, ticks: float, contact_time_s: float, contact_point: np.ndarray) -> None:
        """Take on the state a tick compiled whole (:mod:`ddarm.run.compiled_tick`) reached:
        the ticks computed and the last contact (the mode comes by :meth:`switch`)."""
        self._tick = int(ticks)
        if self.mode != Mode.POSITION:
            self._contact_t = contact_time_s
            if self._x_contact is None or not np.array_equal(self._x_contact, contact_point):
                self._x_contact, self._axes_src = contact_point, None

    def switch(self, t: float, to: Mode, force: float | None) -> None:
        """Switch to mode ``to`` at ``t``, logged with the measured force (None: a timed
        switch)."""
        self.switches.append(Switch(t, self.mode.name.lower(), to.name.lower(), force))
        self.mode = to

    def _decide(self, t: float, force: float) -> None:
        g = self.gains
        if self.mode == Mode.POSITION:
            if force > g.up_threshold_N:
                self._contact_t = t
                self._x_contact = self._x_now
                self._axes_src = None
                self.switch(t, Mode.IMPACT if self.impact is not None else Mode.FORCE, force)
            return
        if g.bidirectional and force < g.down_threshold_N:
            self._restore_contact_gains()
            self.switch(t, Mode.POSITION, force)

    def _contact_reference(self, ref: ReferenceSample) -> ReferenceSample:
        """In contact the position reference along the force axes holds the contact point
        (so an impedance law's K Δx is the commanded force there, as in §6.5.3)."""
        if self._x_contact is None:
            return ref
        a = ref.force_axes
        if a is not self._axes_src:  # the axes rarely change: a x_c and 1 − a kept
            self._axes_src, self._held = a, (a * self._x_contact, 1.0 - a)
        held, free = self._held
        x = held + free * ref.x_world_m
        return ref._replace(x_world_m=x, xd_world_m_s=free * ref.xd_world_m_s)

    def _restore_contact_gains(self) -> None:
        blend_c = self._blend[1]
        if blend_c is not None and self._contact_gains is not None:
            blend_c.set_force_gains(*self._contact_gains)

    def _timed(self, t: float) -> None:
        """Impact hold and blend: transitions driven by time since contact."""
        g = self.gains
        since = t - self._contact_t
        if self.mode == Mode.IMPACT and since >= g.impact_hold_s:
            if g.blend_s > 0:
                assert self._blend[1] is not None
                self._blend[1].reset()
                self.switch(t, Mode.BLEND, None)
            else:
                self.switch(t, Mode.FORCE, None)
        if self.mode == Mode.BLEND and since >= g.impact_hold_s + g.blend_s:
            self._restore_contact_gains()
            self.switch(t, Mode.FORCE, None)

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
        self._x_now = obs.x_tool_world_m
        if self._tick % self._every == 0:
            self._decide(t, float(ref.force_direction_world.dot(obs.f_world_N)))
        self._tick += 1
        if self.mode in (Mode.IMPACT, Mode.BLEND):
            self._timed(t)
        if self.mode == Mode.POSITION:
            return self.approach.compute(obs, ref)
        ref = self._contact_reference(ref)
        if self.mode == Mode.IMPACT:
            assert self.impact is not None
            return self.impact.compute(obs, ref)
        if self.mode == Mode.BLEND:
            blend_i, blend_c = self._blend
            assert blend_i is not None and blend_c is not None
            assert self._contact_gains is not None
            a = (t - self._contact_t - self.gains.impact_hold_s) / self.gains.blend_s
            a = min(max(a, 0.0), 1.0)
            i_ff, i_fp, _ = blend_i.force_gains()
            kff, kfp, kfi = self._contact_gains
            blend_c.set_force_gains((1 - a) * i_ff + a * kff, (1 - a) * i_fp + a * kfp, a * kfi)
        return self.contact.compute(obs, ref)
