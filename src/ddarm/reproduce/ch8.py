"""Beyond the thesis: the questions its §8.3 leaves open, answered on the simulated arm.

- A soft force sensor: "does PD control work better with this sensor?" P, PD (the derivative
  by differencing, eq. 3.4, as §6.2.3 proposes for a soft sensor) and I on the stock sensor
  (k2 = 5e5 N/m) and on covers of 5e4 and 2e4 N/m: the sampled-data loop model's stability
  limits, checked by simulation, and what the derivative buys on each.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from ddarm.reproduce.claims import Claim, ClaimSet, overlaid, run_cached

#: This chapter's claims, in order (ddarm.reproduce lists the chapter modules).
CLAIMS = ClaimSet()

SOFT_SCENARIO = "ch8_soft_sensor"
#: The sensors' k2 [N/m]: the stock one (models/ddarm2.xml's sensor slides) and the two
#: covers.
SENSORS: tuple[tuple[str, float], ...] = (("stock", 5e5), ("5e4", 5e4), ("2e4", 2e4))
#: The stock sensor's identified damping (§2.7.4, models/ddarm2.xml) [N·s/m].
STOCK_C2_NS_PER_M = 3651.0
SOFT_LAWS = {"proportional": "k_fp", "pd": "k_fp", "integral": "k_fi"}
#: PD's derivative gains [s]: on each sensor the one the model gives the highest limit.
K_FD_GRID_S = (0.005, 0.01, 0.02, 0.05)
#: The simulation brackets each model limit: stable at LOW times it, unstable at HIGH times.
LOW, HIGH = 0.8, 1.25


@dataclass(frozen=True)
class SoftSensorLaw:
    """One law on one sensor: its model limit, the simulation at LOW and HIGH times it, and
    its true-force RMS error at half of it."""

    law: str
    limit: float
    k_fd_s: float
    stable_low: bool
    stable_high: bool
    rms_half_N: float
    losses_half: int

    @property
    def bracketed(self) -> bool:
        return self.stable_low and not self.stable_high


def soft_sensor_law(k2: float, law: str) -> SoftSensorLaw:
    """``law`` on the sensor ``k2`` [N/m], in :data:`SOFT_SCENARIO`."""
    from ddarm.analysis.sampled import sampled_loop

    sets = [f"plant.sensor_stiffness_N_per_m={k2:g}", f'controller.preset="{law}"']
    model = sampled_loop(SOFT_SCENARIO, overlaid(*sets))
    k_fd = 0.0
    if law == "pd":
        limits = {g: replace(model, k_fd_s=g).stability_limit_gain(law) for g in K_FD_GRID_S}
        k_fd = max(limits, key=lambda g: limits[g] or 0.0)
        sets.append(f"controller.gains.k_fd={k_fd}")
        model = replace(model, k_fd_s=k_fd)
    limit = model.stability_limit_gain(law)
    if limit is None:
        raise ValueError(f"{law} on k2 = {k2}: no limit below the model's search bound")
    key = f"controller.gains.{SOFT_LAWS[law]}"

    def run(factor: float) -> dict:
        return run_cached(SOFT_SCENARIO, *sets, f"{key}={factor * limit:.6g}").metrics

    half = run(0.5)
    low, high = bool(run(LOW)["stable"]), bool(run(HIGH)["stable"])
    rms, losses = float(half["force_rms_error_true_N"]), int(half["contact_losses"])
    return SoftSensorLaw(law, limit, k_fd, low, high, rms, losses)


def soft_sensor_table() -> dict[str, dict[str, SoftSensorLaw]]:
    """Every law on every sensor of :data:`SENSORS`."""
    return {name: {law: soft_sensor_law(k2, law) for law in SOFT_LAWS} for name, k2 in SENSORS}


def derivative_gain(table: dict[str, dict[str, SoftSensorLaw]], sensor: str) -> float:
    """What the derivative buys on ``sensor``: PD's limit over P's (K_fp)."""
    return table[sensor]["pd"].limit / table[sensor]["proportional"].limit


def _scaled_damping_gain(k2: float) -> float:
    """PD's limit over P's in the model alone for a cover whose damping scales with its
    stiffness (the stock sensor's c2/k2 kept), at the best K_fd of :data:`K_FD_GRID_S`."""
    from ddarm.analysis.sampled import sampled_loop

    c2 = STOCK_C2_NS_PER_M * k2 / SENSORS[0][1]
    sets = [f"plant.sensor_stiffness_N_per_m={k2:g}", f"plant.sensor_damping_Ns_per_m={c2:g}",
            'controller.preset="pd"']  # fmt: skip
    model = sampled_loop(SOFT_SCENARIO, overlaid(*sets))
    pd = max(replace(model, k_fd_s=g).stability_limit_gain("pd") or 0.0 for g in K_FD_GRID_S)
    return pd / (model.stability_limit_gain("proportional") or float("nan"))


@CLAIMS.claim("soft_sensor_pd", "§8.3")
def soft_sensor_pd() -> Claim:
    """Does PD control work better with a soft sensor (§8.3)? On the stock sensor and on
    covers of 5e4 and 2e4 N/m (the cover changes k2 alone; the sensor's identified damping
    c2 = 3651 N·s/m stays), each law's sampled-data limit is checked by simulation: a 20 N
    hold, ramped in, is stable at 0.8 times the limit and not at 1.25 times it (the bracket's
    width is what the hold's ring fit resolves at growth rates of a few per second). The
    answer is then read off the limits: PD's limit over P's, on each sensor, and the RMS
    error of each law at half its limit. The claim passes when every bracket holds, whichever
    way the answer goes; the tests assert the answer found."""
    table = soft_sensor_table()
    ok = all(r.bracketed for laws in table.values() for r in laws.values())
    lines = []
    for sensor, laws in table.items():
        p, pd, i = laws["proportional"], laws["pd"], laws["integral"]
        misses = [r.law for r in laws.values() if not r.bracketed]
        lines.append(
            f"{sensor}: limits P {p.limit:.3g}, PD {pd.limit:.3g} (K_fd {pd.k_fd_s:g} s; "
            f"×{derivative_gain(table, sensor):.2f} P's), I {i.limit:.3g}; RMS at half the "
            f"limit P {p.rms_half_N:.2f}, PD {pd.rms_half_N:.2f}, I {i.rms_half_N:.2f} N"
            + (f"; not bracketed: {', '.join(misses)}" if misses else "")
        )
    scaled = [f"{s} ×{_scaled_damping_gain(k2):.2f}" for s, k2 in SENSORS[1:]]
    lines.append(
        f"model only, a cover whose c2 scales with k2 (c2/k2 kept): PD/P {', '.join(scaled)}"
    )
    stock = derivative_gain(table, "stock")
    covers = max(derivative_gain(table, s) for s, _ in SENSORS[1:])
    answer = (
        "no: the derivative buys less on a cover" if covers < stock
        else "yes: the derivative buys more on a cover"
    )  # fmt: skip
    return Claim("§8.3", "does PD control work better with a soft sensor?",
                 "the compliance filters without delay, so a differenced derivative may serve "
                 "(§6.2.3); an open question (§8.3)",
                 f"{answer} (×{covers:.2f} at best against ×{stock:.2f} on the stock sensor); "
                 + "; ".join(lines), ok)  # fmt: skip


__all__ = ["CLAIMS", "SENSORS", "SoftSensorLaw", "derivative_gain", "soft_sensor_table"]
