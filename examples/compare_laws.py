"""Run a user's PI force law beside the shipped integral law on the thesis' soft surface
(the force-tracking reference of Fig. 6.2) and plot both.

    python examples/compare_laws.py [FIGURE.png]

Prints each law's RMS force error per reference segment and writes the figure
(``out/compare_laws.png`` by default).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import ddarm

HERE = Path(__file__).resolve().parent


def main(figure: Path) -> dict[str, float]:
    scenario = ddarm.load_scenario("ch6_fig6_2_integral")
    runs = {
        "integral (shipped, K_fi = 15)": ddarm.simulate(scenario),
        "PI (examples/pi_force_law.py)": ddarm.simulate(
            scenario, controller=f"{HERE / 'pi_force_law.py'}:PIForceLaw"
        ),
    }
    fig, ax = plt.subplots(figsize=(8, 4))
    t = next(iter(runs.values())).arrays["t_s"]
    ax.plot(t, next(iter(runs.values())).arrays["force_ref_N"], "k--", lw=1, label="reference")
    rms = {}
    for label, log in runs.items():
        if not log.ok:
            raise SystemExit(f"{label}: {log.error}")
        a = log.arrays
        ax.plot(a["t_s"], a["force_meas_N"], lw=1, label=f"{label}: measured")
        rms[label] = max(s["rms_error_N"] for s in log.metrics["segments"])
        print(f"{label:32s} law {log.summary()['law']['spec']}")
        for s in log.metrics["segments"]:
            print(
                f"    {s['start_s']:4.1f}-{s['end_s']:4.1f} s  {s['kind']:4s}  "
                f"RMS error {s['rms_error_N']:6.2f} N"
            )
    ax.set(
        xlabel="time [s]",
        ylabel="force along the reference direction [N]",
        title="a user's PI law beside the shipped integral law (soft surface)",
    )
    ax.legend(loc="lower right", fontsize=8)
    figure.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(figure, dpi=110, bbox_inches="tight")
    print(f"figure: {figure}")
    return rms


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out/compare_laws.png"))
