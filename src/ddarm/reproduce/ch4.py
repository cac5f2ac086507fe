"""Chapter 4's other impedance controllers (§4.7), which ddarm adds beyond the thesis'
experiments: accommodation control (eqs. 4.60-4.69) and stiffness control (eqs. 4.70-4.76), each
on the chapter-6 force reference (10 N, 20 N, a 5 N/s ramp, 30 N) on the soft and the steel
surface. The claims are what §4.7 derives: accommodation gives the arm no stiffness (K = 0) and
carries a PI force law inside; stiffness control holds a stiffness K_x, not a force."""

from __future__ import annotations

from ddarm.reproduce.claims import Claim, ClaimSet, run_cached
from ddarm.results.metrics import STEADY_WINDOW_S
from ddarm.results.runlog import RunLog

#: This chapter's claims, in order (ddarm.reproduce lists the chapter modules).
CLAIMS = ClaimSet()

HOLDS = (0, 1, 3)  # the reference's holds: 10 N, 20 N and 30 N (segment 2 is the ramp)


def _steady(log: RunLog) -> list[float]:
    return [log.metrics["segments"][i]["steady_error_N"] for i in HOLDS]


def _gain(log: RunLog, name: str) -> float:
    return float(log.scenario["controller"]["gains"][name])


def _yield_mm(log: RunLog) -> list[float]:
    """How far below its reference point the controller sees the tool at the end of each hold
    (the surface's give) [mm]: x_ref,z − x_z over the steady window, which a stiffness K_x
    turns into K_x Δx of force."""
    a = log.arrays
    t = a["t_s"]
    starts = [s["start_s"] for s in log.scenario["reference"]["force"]["segments"]]
    ends = [*starts[1:], float(t[-1]) + 1e-9]
    out = []
    for i in HOLDS:
        m = (t >= ends[i] - STEADY_WINDOW_S) & (t < ends[i])
        dz = a["x_ref_world_m"][m, 2] - a["x_tool_meas_world_m"][m, 2]
        out.append(1e3 * float(dz.mean()))
    return out


def _holds(scenario: str) -> tuple[RunLog, list[float], list[float], bool, str]:
    """A run's hold errors [N], the tool's give below its reference [mm], whether it stayed
    stable in contact, and the words that say so."""
    log = run_cached(scenario)
    m = log.metrics
    kept = bool(m["stable"]) and m["contact_losses"] == 0
    return (
        log,
        _steady(log),
        _yield_mm(log),
        kept,
        (f"stable {m['stable']}, contact losses {m['contact_losses']}"),
    )


def _accommodation(scenario: str) -> tuple[bool, str]:
    log, errs, dz, kept, status = _holds(scenario)
    k_fi = _gain(log, "kx_N_per_m") * _gain(log, "k_fa_m_per_Ns")
    ramp = log.metrics["segments"][2]["steady_error_N"]
    ramp_expected = 5.0 / k_fi  # type 1 on a ramp: rate / K_fi of the inner PI (eq. 4.66)
    ok = (
        kept
        and max(abs(e) for e in errs) < 0.1
        and abs(ramp - ramp_expected) < 0.15 * ramp_expected
    )
    said = (
        f"steady errors at 10/20/30 N: {', '.join(f'{e:+.3f}' for e in errs)} N, while the tool "
        f"sits {', '.join(f'{d:.3f}' for d in dz)} mm below its reference (no K·Δx in the "
        f"force: K = 0); ramp error {ramp:.3f} N against rate/K_fi = 5/{k_fi:g} = "
        f"{ramp_expected:.3f} N; {status}"
    )
    return bool(ok), said


@CLAIMS.claim("accommodation_no_stiffness", "§4.7.1")
def accommodation_no_stiffness() -> Claim:
    """Accommodation control on the soft surface: the holds settle on the reference whatever
    the surface's give (K = 0, eq. 4.69), and the ramp's error is that of its inner PI law,
    rate / (K_x K_fa) (eq. 4.66: type 1). Bounds: 0.1 N on a hold (the sensor's noise is
    0.1 N; a stiffness of even 100 N/m would cost 0.15 N at 20 N on 13 000 N/m); 15 % on the
    ramp (the measured velocity's lag)."""
    ok, said = _accommodation("ch4_accommodation_soft")
    return Claim("§4.7.1", "accommodation control gives no stiffness; a PI law inside (soft)",
                 "K = 0 (eq. 4.69); PI internal force controller (eq. 4.66)", said, ok)  # fmt: skip


@CLAIMS.claim("accommodation_steel", "§4.7.1")
def accommodation_steel() -> Claim:
    """The same on the steel pedestal (k = 2e6 N/m), which the inner PI's small K_fp = 0.2
    keeps stable."""
    ok, said = _accommodation("ch4_accommodation_steel")
    return Claim("§4.7.1", "accommodation control on steel: stable, K = 0",
                 "K = 0 (eq. 4.69); PI internal force controller (eq. 4.66)", said, ok)  # fmt: skip


def _stiffness(scenario: str) -> tuple[bool, str]:
    log, errs, dz, kept, status = _holds(scenario)
    kx = _gain(log, "kx_N_per_m")
    predicted = [kx * d * 1e-3 for d in dz]
    off = [e - p for e, p in zip(errs, predicted, strict=True)]
    ok = kept and max(abs(o) for o in off) < 0.05
    said = (
        f"steady errors at 10/20/30 N: {', '.join(f'{e:+.3f}' for e in errs)} N; K_x Δx with "
        f"K_x = {kx:g} N/m and the tool {', '.join(f'{d:.4f}' for d in dz)} mm below its "
        f"reference: {', '.join(f'{p:+.3f}' for p in predicted)} N (differences "
        f"{', '.join(f'{o:+.3f}' for o in off)} N); {status}"
    )
    return bool(ok), said


@CLAIMS.claim("stiffness_holds_a_stiffness", "§4.7.2")
def stiffness_holds_a_stiffness() -> Claim:
    """Stiffness control on the soft surface settles where f_m = f_c + K_x Δx: each hold's
    error is the stiffness's force K_x Δx over the surface's give (K = K_x, eq. 4.76), within
    0.05 N (half the sensor's noise). Its force loop has no proportional gain, so the arm's
    inertia is not modified: at best a first-order impedance (§4.7.2)."""
    ok, said = _stiffness("ch4_stiffness_soft")
    return Claim("§4.7.2", "stiffness control holds a stiffness K_x, not a force (soft)",
                 "K = K_x; no inertia modification: at best first-order impedance (§4.7.2)",
                 said, ok)  # fmt: skip


@CLAIMS.claim("stiffness_steel", "§4.7.2")
def stiffness_steel() -> Claim:
    """On steel the give is a few hundredths of a millimetre, and so is the force the
    stiffness costs: the holds come within a few hundredths of a newton of the reference."""
    ok, said = _stiffness("ch4_stiffness_steel")
    return Claim("§4.7.2", "stiffness control on steel: stable, error K_x Δx",
                 "K = K_x (eq. 4.76)", said, ok)  # fmt: skip


__all__ = ["CLAIMS"]
