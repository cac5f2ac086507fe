"""The one error hierarchy of ddarm.

Every error a user can cause or meet derives from :class:`DdarmError`. Each carries structured
fields and a message that says what was expected, what was got and, where there is a choice,
the valid names. The command line maps :class:`InputError` to exit code 2 and
:class:`RunFailedError` to exit code 1.
"""

from __future__ import annotations

from collections.abc import Iterable

from ddarm.core.names import natural_sorted, nearest


class DdarmError(Exception):
    """Root of all ddarm errors."""


class InputError(DdarmError):
    """Bad input: a file, key, type or value the user supplied (exit code 2)."""


#: The problems a :class:`ScenarioError`'s message lists; the others are counted.
MAX_PROBLEMS_SHOWN = 20


class ScenarioError(InputError):
    """A scenario or controller file (or a ``--set`` override) failed validation.

    ``file`` is the file concerned, ``problems`` a list of ``(key_path, message)`` pairs.
    """

    def __init__(self, file: str, problems: Iterable[tuple[str, str]]) -> None:
        self.file = file
        self.problems = list(problems)
        shown = self.problems[:MAX_PROBLEMS_SHOWN]
        lines = [f"{file}: invalid scenario"] + [f"  {key}: {msg}" for key, msg in shown]
        if len(self.problems) > len(shown):
            lines.append(f"  ... and {len(self.problems) - len(shown)} more problems")
        super().__init__("\n".join(lines))


#: The most valid names an unknown name's message lists (every shipped scenario; the others
#: are counted: the scenario schema's keys, ``ddarm schema`` lists them).
MAX_NAMES_SHOWN = 60


def _some(names: list[str]) -> str:
    """The names, the first :data:`MAX_NAMES_SHOWN` of them and a count of the others."""
    if not names:
        return "(none)"
    shown = ", ".join(names[:MAX_NAMES_SHOWN])
    more = len(names) - MAX_NAMES_SHOWN
    return shown + (f" and {more} more" if more > 0 else "")


class UnknownNameError(InputError):
    """A name (scenario, controller, model, environment) that does not exist."""

    def __init__(self, kind: str, name: str, valid: Iterable[str], hint: str = "") -> None:
        self.kind = kind
        self.name = name
        self.valid = natural_sorted(valid)
        close = nearest(name, self.valid)
        super().__init__(
            f"unknown {kind} {name!r}"
            + (f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else "")
            + f"; expected one of: {_some(self.valid)}"
            + (f"; {hint}" if hint else "")
        )


class ModelFileError(InputError):
    """A model file that is missing or that MuJoCo or Pinocchio cannot compile."""

    def __init__(self, path: str, reason: str) -> None:
        self.path = path
        self.reason = reason
        super().__init__(f"{path}: cannot load model: {reason}")


class RunFailedError(DdarmError):
    """The run itself failed (exit code 1); the partial log has been written."""


def seconds(t_s: float) -> str:
    """A time as errors give it: to the microsecond, which tells any 300 Hz tick from the next
    whatever the run's length ("0.003333", "1000.003333", "0")."""
    return f"{t_s:.6f}".rstrip("0").rstrip(".")


class SimulationUnstableError(RunFailedError):
    """MuJoCo flagged a bad state: the simulation diverged.

    ``sim_time_s`` is the time of the last good tick, ``dof`` the name of the offending degree
    of freedom and ``warning`` MuJoCo's warning name.
    """

    def __init__(
        self,
        sim_time_s: float,
        dof: str,
        warning: str,
        mujoco_time_s: float | None = None,
        mujoco_dof: int | None = None,
    ) -> None:
        self.sim_time_s = sim_time_s
        self.dof = dof
        self.warning = warning
        #: MuJoCo's own time of its first bad state (its warning's "Time = 0.0013", to the four
        #: decimals MuJoCo prints), where it gave one; and its DOF index
        self.mujoco_time_s = mujoco_time_s
        self.mujoco_dof = mujoco_dof
        when = (
            f"t = {mujoco_time_s:.4f} s (MuJoCo's time of its first bad state, to the 4 decimals "
            f"it gives; the last good tick ended at t = {seconds(sim_time_s)} s)"
            if mujoco_time_s is not None
            else f"t = {seconds(sim_time_s)} s (the end of the last good tick)"
        )
        where = f" (MuJoCo's DOF {mujoco_dof})" if mujoco_dof is not None else ""
        super().__init__(
            f"simulation went unstable at {when}: MuJoCo reported {warning} at degree of "
            f"freedom {dof!r}{where}"
        )


class NonFiniteTorqueError(RunFailedError):
    """A controller produced a NaN or infinite torque; it never reaches the motors."""

    def __init__(self, sim_time_s: float, joint: str, value: float) -> None:
        self.sim_time_s = sim_time_s
        self.joint = joint
        self.value = value
        super().__init__(
            f"non-finite torque {value} commanded for joint {joint!r} at "
            f"t = {seconds(sim_time_s)} s; expected a finite number"
        )


class ControllerFailedError(RunFailedError):
    """The controller raised, or returned something that is not a command: the run stops at
    that tick (its partial log is kept) with the law, the time and what went wrong."""

    def __init__(self, sim_time_s: float, law: str, problem: str) -> None:
        self.sim_time_s = sim_time_s
        self.law = law
        self.problem = problem
        super().__init__(f"the controller {law!r} failed at t = {seconds(sim_time_s)} s: {problem}")


class IdentificationError(RunFailedError):
    """An identification that found nothing it can stand by (no ring in the window, a
    growing one, a non-physical mass): exit code 1, never a made-up number."""


class ClusterError(RunFailedError):
    """A cluster backend that cannot be reached, or whose workers cannot run this ddarm
    (exit code 1)."""


class RunInterruptedError(RunFailedError):
    """The run was interrupted (Ctrl-C); the ticks done so far are kept."""

    def __init__(self, sim_time_s: float) -> None:
        self.sim_time_s = sim_time_s
        super().__init__(f"interrupted at t = {seconds(sim_time_s)} s; the ticks before are kept")


class OutputsInterruptedError(DdarmError):
    """Ctrl-C while a run's outputs were written: none of them was put in place, the output
    folder is as it was (exit code 130, as an interrupted run's)."""
