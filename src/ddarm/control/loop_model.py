"""What a law may ask of the loop it runs in: the declared interface through which a law that
schedules its gains on the scenario's sampled-data loop model gets it
(``Controller.needs_loop_model``, :meth:`~ddarm.control.Controller.bind_loop_model`).

The run builds the model (:mod:`ddarm.run.loop_model`, from the built plant, sensors and
law) and hands it to the law before the first tick; the law never imports the loop.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable


@runtime_checkable
class LoopModel(Protocol):
    """The scenario's sampled-data loop (thesis §2.7 with the loop's sampling, ch. 8) as a law
    that schedules on it sees it."""

    @property
    def sensor_stiffness_N_per_m(self) -> float:
        """The force sensor's stiffness k2 [N/m] (the sensor's deflection is f / k2)."""
        ...

    def stability_limits(
        self, law: str, stiffnesses_N_per_m: tuple[float, ...]
    ) -> tuple[float | None, ...]:
        """The stability limit of ``law``'s gain on a surface of each stiffness k3 [N/m], the
        rest of the loop unchanged; ``None`` where none is found below the search's bound."""
        ...
