"""Physics time-step convergence study: the press and the tap test at dt and dt/2.

``python -m ddarm.plant.convergence`` (``make convergence``) prints the table that the README
records; ``tests/test_convergence.py`` asserts the 2 % agreement at the default step.
"""

from __future__ import annotations

from dataclasses import dataclass

from ddarm import loop
from ddarm.scenario import load_scenario

#: Each scenario with the metrics compared: the press's step peak and steady force, the tap
#: test's peak after the tap and its steady force.
SCENARIOS = {
    "press_soft": ("peak_force_true_N", "steady_force_true_N"),
    "ch2_tap_test": ("disturbance_peak_force_true_N", "steady_force_true_N"),
}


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


def main() -> None:
    from rich.console import Console
    from rich.table import Table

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


if __name__ == "__main__":
    main()
