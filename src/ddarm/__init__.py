"""ddarm: a MuJoCo laboratory for the force control of the CMU DD Arm II (Volpe, 1990).

The public API (everything in ``__all__``)::

    import ddarm

    sc = ddarm.load_scenario("press_soft", {"duration_s": 2.0})
    log = ddarm.simulate(sc)                          # the scenario's own law
    log = ddarm.simulate(sc, controller="integral")   # another law, by spec or instance
    sim = ddarm.Simulation(sc)                        # steppable: reset(seed), step(), log()

Names are imported when first used, so ``import ddarm`` stays cheap.
"""

from __future__ import annotations

import importlib
import os
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ddarm.errors import InputError as _InputError
from ddarm.errors import RunInterruptedError as _Interrupted
from ddarm.scenario.overrides import controller_override


def _version() -> str:
    """The installed distribution's version (pyproject.toml is its one source)."""

    try:
        return version("ddarm")
    except PackageNotFoundError:  # imported from a source tree that is not installed
        return "0+unknown"


__version__ = _version()

# the modules of the earlier layout stay importable, with a warning, for one release
from ddarm.core import moved as _moved  # noqa: E402

_moved.install()

# gymnasium's ids of the tasks (ddarm/Force-v0, ...), without importing gymnasium
from ddarm.integrations import gym_registration as _gym_registration  # noqa: E402

_gym_registration.install()

#: public name -> the module that defines it
_EXPORTS: dict[str, str] = {
    "load_scenario": "ddarm.scenario.load",
    "ResolvedScenario": "ddarm.scenario.load",
    "Scenario": "ddarm.scenario.schema",
    "Simulation": "ddarm.run.loop",
    "RunLog": "ddarm.results.runlog",
    "Controller": "ddarm.control.controller",
    "gains": "ddarm.control.gains",
    "Command": "ddarm.control.controller",
    "Mode": "ddarm.control.controller",
    "HybridController": "ddarm.control.hybrid",
    "PositionGains": "ddarm.control.position",
    "resolve_law": "ddarm.control.registry",
    "Observation": "ddarm.sensing.observation",
    "Kinematics": "ddarm.dynamics.arm_model",
    "ArmModel": "ddarm.dynamics.arm_model",
    "ReferenceSample": "ddarm.control.controller",
    "ForceProfile": "ddarm.run.reference",
    "PositionPath": "ddarm.run.reference",
    "References": "ddarm.run.reference",
    "DdarmError": "ddarm.errors",
    "InputError": "ddarm.errors",
    "RunFailedError": "ddarm.errors",
}

__all__ = [
    "ArmModel",
    "Command",
    "Controller",
    "DdarmError",
    "ForceProfile",
    "HybridController",
    "InputError",
    "Kinematics",
    "Mode",
    "Observation",
    "PositionGains",
    "PositionPath",
    "ReferenceSample",
    "References",
    "ResolvedScenario",
    "RunFailedError",
    "RunLog",
    "Scenario",
    "Simulation",
    "__version__",
    "gains",
    "load_scenario",
    "resolve_law",
    "simulate",
]

if TYPE_CHECKING:
    from ddarm.control.controller import Command, Controller, Mode, ReferenceSample
    from ddarm.control.gains import gains
    from ddarm.control.hybrid import HybridController
    from ddarm.control.position import PositionGains
    from ddarm.control.registry import resolve_law
    from ddarm.dynamics.arm_model import ArmModel, Kinematics
    from ddarm.errors import DdarmError, InputError, RunFailedError
    from ddarm.results.runlog import RunLog
    from ddarm.run.loop import Simulation
    from ddarm.run.reference import ForceProfile, PositionPath, References
    from ddarm.scenario.load import ResolvedScenario, load_scenario
    from ddarm.scenario.schema import Scenario


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'ddarm' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


def simulate(
    scenario: ResolvedScenario | str | os.PathLike[str],
    *,
    controller: Controller | type[Controller] | str | None = None,
    out: str | os.PathLike[str] | None = None,
    force: bool = False,
    plots: bool = True,
    rrd: str | os.PathLike[str] | None = None,
    checkpoint_s: float = 0.0,
) -> RunLog:
    """Run ``scenario`` to the end and return its log.

    ``scenario`` is a loaded scenario (:func:`load_scenario`) or a scenario name or file.
    ``controller`` replaces the scenario's law: an instance, a law class (built with its
    default gains), or one string as ``ddarm run --controller`` takes it: a controller preset
    (``"integral"``: the thesis' gains) or a law spec (``"package.module:Class"``,
    ``"path/to/file.py:Class"``, relative to the current folder). The log's provenance names
    the law that ran.

    With ``out``, the run's folder is written as ``ddarm run --out`` writes it, by the same
    function (:func:`ddarm.run.folder.run_into_folder`): ``run.npz``, ``summary.json``,
    ``plots/`` (unless ``plots`` is false), the recording ``rrd`` if given, and, with
    ``checkpoint_s`` > 0, checkpoints as it runs (``ddarm recover`` resolves the scenario
    again by its name or file). A failed run's partial log goes beside a complete result as
    ``NAME.failed``, never over it; a folder holding files ddarm did not write is refused
    before the run (:class:`~ddarm.errors.InputError`) unless ``force``
    (:mod:`ddarm.results.outputs`). A failed run's log carries the error in ``RunLog.error``
    (it is not raised).
    """
    # lazy: the loop's layers load MuJoCo, Pinocchio and numba; `import ddarm` loads none
    from ddarm.control.controller import Controller as _Controller
    from ddarm.run.folder import run_into_folder
    from ddarm.run.loop import Simulation as _Simulation
    from ddarm.scenario.controllers import resolve_controller, resolve_law_class
    from ddarm.scenario.load import ResolvedScenario as _Resolved
    from ddarm.scenario.load import load_scenario as _load

    resolved = scenario if isinstance(scenario, _Resolved) else _load(scenario)
    instance = None
    if isinstance(controller, _Controller):
        instance = controller
    elif isinstance(controller, str):
        resolved = resolved.with_controller(*resolve_controller(controller, Path.cwd()))
    elif controller is not None:
        resolved = resolved.with_controller(*resolve_law_class(controller))
    spec = resolved.source if isinstance(scenario, _Resolved) else str(scenario)
    sets = controller_override(controller) if isinstance(controller, str) else []
    if (
        out is not None
        and checkpoint_s > 0
        and (
            instance is not None
            or (controller is not None and not sets)
            or "(with overrides" in spec
        )
    ):  # ddarm recover resolves the scenario again from its name and overrides
        raise _InputError(
            "checkpoint_s: a checkpoint is recovered by resolving the scenario again, by its "
            "name or file and a controller spec; give those (not a loaded scenario with "
            "overrides, a law class or an instance), or checkpoint_s=0"
        )
    sim = _Simulation(resolved, instance)
    if out is None:
        return sim.run()
    log = run_into_folder(
        sim, Path(out), scenario=spec, sets=sets, force=force, plots=plots,
        rrd=None if rrd is None else Path(rrd), checkpoint_s=checkpoint_s,
    ).log  # fmt: skip
    if isinstance(log.error, _Interrupted):  # its ticks are written; Ctrl-C goes on up
        raise KeyboardInterrupt
    return log
