"""Physics time-step convergence study: the press and the tap test at dt and dt/2.

``python -m ddarm.studies.convergence`` (``make convergence``) prints the table that
docs/guide/model.md records; ``tests/test_convergence.py`` asserts the 2 % agreement at the
default step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from rich.console import Console
from rich.table import Table

from ddarm.run import loop
from ddarm.scenario import load_scenario

#: Each scenario with the metrics compared: the press's step peak and steady force, the tap
#: test's peak after the tap and its steady force.
SCENARIOS = {
    "press_soft": ("peak_force_true_N", "steady_force_true_N"),
    "ch2_tap_test": ("disturbance_peak_force_true_N", "steady_force_true_N"),
}
#: The steel press (open loop, 20 N on the pedestal top), studied at its own, smaller step.
STEEL = ['plant.environment="steel_z"', "duration_s=2.0"]


@dataclass(frozen=True)
class ConvergenceRow:
    scenario: str
    metric: str
    at_dt: float
    at_half_dt: float

    @property
    def relative_difference(self) -> float:
        return abs(self.at_dt - self.at_half_dt) / abs(self.at_half_dt)


def study(dt_s: float = 1.0 / 3000.0, integrator: str = "implicitfast") -> list[ConvergenceRow]:
    """Peak and steady true force of each scenario at ``dt_s`` and ``dt_s / 2``."""
    rows = []
    for name, metrics in SCENARIOS.items():
        results = []
        for step in (dt_s, dt_s / 2):
            rs = load_scenario(
                name, [f"plant.timestep_s={step!r}", f'plant.integrator="{integrator}"']
            )
            results.append(loop.run(loop.build(rs)))
        for metric in metrics:
            rows.append(
                ConvergenceRow(name, metric, results[0].metrics[metric], results[1].metrics[metric])
            )
    return rows


def steel_study(dt_s: float = 1.0 / 12000.0) -> list[ConvergenceRow]:
    """The open-loop press on ``steel_z`` at ``dt_s`` and ``dt_s / 2``: peak, steady force and
    the force's peak-to-peak over the last second (the stiff contact's chatter)."""
    logs = [
        loop.run(loop.build(load_scenario("press_soft", [*STEEL, f"plant.timestep_s={step!r}"])))
        for step in (dt_s, dt_s / 2)
    ]
    rows = [
        ConvergenceRow("press_steel_z", m, logs[0].metrics[m], logs[1].metrics[m])
        for m in ("peak_force_true_N", "steady_force_true_N")
    ]
    ptp = []
    for log in logs:
        t, f = log.arrays["t_s"], log.arrays["force_true_N"]
        ptp.append(float(np.ptp(f[t > t[-1] - 1.0])))
    rows.append(ConvergenceRow("press_steel_z", "late_ptp_force_N", ptp[0], ptp[1]))
    return rows


def main() -> None:
    for dt in (1.0 / 3000.0, 1.0 / 1500.0):
        table = Table(title=f"implicitfast, dt = 1/{round(1 / dt)} s against dt/2")
        for col in ("scenario", "metric", "dt", "dt/2", "difference"):
            table.add_column(col)
        for r in study(dt):
            table.add_row(
                r.scenario,
                r.metric,
                f"{r.at_dt:.4f}",
                f"{r.at_half_dt:.4f}",
                f"{100 * r.relative_difference:.3f} %",
            )
        Console().print(table)
    table = Table(title="steel_z press: dt = 1/3000, 1/6000, 1/12000 s against dt/2")
    for col in ("dt", "metric", "dt", "dt/2"):
        table.add_column(col)
    for dt in (1.0 / 3000.0, 1.0 / 6000.0, 1.0 / 12000.0):
        for r in steel_study(dt):
            table.add_row(f"1/{round(1 / dt)}", r.metric, f"{r.at_dt:.4f}", f"{r.at_half_dt:.4f}")
    Console().print(table)


if __name__ == "__main__":
    main()
