"""Named plant variants (``plant.variant``): a set of scenario keys that apply wherever the
scenario (or ``--set``) does not set them itself.

``as_measured`` is a DD Arm II as stable as the thesis found the real arm (issue 14): P went
unstable near K_fp ≈ 1 (Fig. 6.1; Fig. 6.20 rings at 0.75 without diverging), integral control
only in the upper thirties, and the tap test rang at ω ≈ 90 rad/s, σ ≈ −11.3 1/s (§2.7.4).
The default plant goes unstable at K_fp 0.54 and K_fi 29.5 in simulation. No single plausible
feature closes that gap within the tap test's damping (the table of docs/guide/analysis.md
rules each out);
together, five small ones do:

- a shorter force path: the force sample taken in step with the 300 Hz loop, as each tick
  starts (``sensors.force_rate_hz = 300``, ``force_phase_s = 0``), not 400 Hz asynchronously
  up to 2.5 ms old;
- a one-cycle velocity on the arm's joints (``sensors.velocity_cycles``; §6.7.1 tried 1, 3
  and 5 on the arm and found about the same limit);
- passive damping of 4 N·s/m on the z joint (a direct-drive motor's back-EMF, its bearings);
- the force sensor's c2 10 % higher (4016 N·s/m, within what §2.7.4's fit can tell);
- the motors delivering 0.90 of the commanded torque, against ddarm's default 0.97. The thesis'
  open-loop push measured 18.6 of 20 N (0.93): this is 3 % below that.

Simulated (``ddarm reproduce ch3``, claim ``as_measured_variant``): P 0.92, I 35.7, the tap
ring −12.8 ± 88.3j.
"""

from __future__ import annotations

from typing import Any

#: Each variant's keys, as a scenario file would write them.
VARIANTS: dict[str, dict[str, Any]] = {
    "default": {},
    "as_measured": {
        "plant": {
            "z_joint_damping_Ns_per_m": 4.0,
            "sensor_damping_Ns_per_m": 4016.0,
            "imperfections": {"torque_scale": 0.90},
        },
        "sensors": {
            "force_rate_hz": 300.0,
            "force_phase_s": 0.0,
            "velocity_cycles": [1, 1, 1, 3, 3, 3],
        },
    },
}


def with_variant(raw: dict[str, Any], merge: Any) -> dict[str, Any]:
    """``raw`` (a scenario as read, overrides applied) under its ``plant.variant``'s keys:
    what ``raw`` sets wins. An unknown variant is left for validation to name."""
    plant = raw.get("plant")
    name = plant.get("variant") if isinstance(plant, dict) else None
    if not isinstance(name, str) or name not in VARIANTS:
        return raw
    return merge(VARIANTS[name], raw)
