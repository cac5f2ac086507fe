"""The controller modes as every view shows them: one colour and one label each, shared by the
figures' shading (:mod:`ddarm.viz.plots`) and the recording's state timeline
(:mod:`ddarm.viz.recording`)."""

from __future__ import annotations

from ddarm.control import Mode

#: each mode's name, indexed by its logged value (``run.npz``'s ``mode``)
MODES = tuple(m.name.lower() for m in sorted(Mode))

#: each mode's colour (8-bit RGB, matplotlib's tab10) and its label in a legend
MODE_STYLE: dict[Mode, tuple[tuple[int, int, int], str]] = {
    Mode.POSITION: ((160, 160, 160), "position control"),
    Mode.IMPACT: ((214, 39, 40), "impact control"),
    Mode.BLEND: ((255, 127, 14), "blend (impact → force)"),
    Mode.FORCE: ((44, 160, 44), "force control"),
}
