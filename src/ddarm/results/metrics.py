"""A run's metrics (``summary.json``'s ``metrics``): per force segment, the error, overshoot,
settling, ring-down and contact losses once force control is engaged; free-space chatter;
the steady window. Each is defined in the outputs guide (docs/guide/outputs.md)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ddarm.control.controller import Mode
from ddarm.results.ringdown import fit_ring

#: The steady-state window at the end of a run [s].
STEADY_WINDOW_S = 0.5


def dominant_frequency_rad_s(t: np.ndarray, y: np.ndarray) -> float | None:
    """The frequency of the ring in ``y``: a damped sinusoid fitted from its largest
    excursion on (:func:`ddarm.results.ringdown.fit_ring`, the estimator ``ddarm identify`` uses);
    ``None`` where no ring explains the signal, never the DC bin."""
    ring = fit_ring(t, y)
    return None if ring is None else ring.omega_rad_s


#: The growth rate is fitted from this long after its hold starts [s] (past the step's
#: first swing).
GROWTH_SKIP_S = 0.1


def growth_rate_per_s(
    t: np.ndarray, err: np.ndarray, segments: list[dict[str, Any]]
) -> float | None:
    """The growth rate σ [1/s] of the ring in the true force error over the last hold
    (positive: growing): a damped sinusoid fitted from GROWTH_SKIP_S after the hold's start
    (not from its largest excursion: a growing ring's is its end) to the hold's end
    (:func:`ddarm.results.ringdown.fit_ring`); ``None`` without a hold or a ring in it."""
    holds = [s for s in segments if s.get("kind") == "hold"]
    if not holds:
        return None
    last = holds[-1]
    w = (t >= last["from_s"] + GROWTH_SKIP_S) & (t < last["end_s"])  # [start, end)
    ring = fit_ring(t[w], err[w], from_excursion=False)
    return None if ring is None else ring.sigma_per_s


#: Free-space chatter: the RMS of the true tool velocity in this band [Hz], per axis, over
#: windows of CHATTER_WINDOW_S wholly in free space; the first window starts CHATTER_START_S
#: after the run's start, past the arm's release from rest (a step response, not chatter).
CHATTER_BAND_HZ = (5.0, 60.0)


CHATTER_WINDOW_S = 0.3


CHATTER_START_S = 0.3


def free_space_chatter(
    t: np.ndarray, xd_world_m_s: np.ndarray, contact: np.ndarray
) -> tuple[float, float] | None:
    """The worst free-space chatter of a run: the largest, over axes and over every
    CHATTER_WINDOW_S window of free space, of the RMS of the tool velocity (n, 3) band-passed
    to CHATTER_BAND_HZ, in m/s, and the start of that window [s]; ``None`` when no window is
    free. Each stretch of free space from CHATTER_START_S on is filtered on its own (a
    4th-order Butterworth run forward and back, so without phase lag), so that an impact's
    ringing cannot leak back into the free space before it; its windows are laid from the
    stretch's start."""

    if len(t) < 2:
        return None
    dt = float(t[1] - t[0])
    fs = 1.0 / dt
    lo, hi = CHATTER_BAND_HZ
    n_win = round(CHATTER_WINDOW_S / dt)
    if hi >= fs / 2:
        return None
    free = ~np.asarray(contact, dtype=bool)
    free[: round(CHATTER_START_S / dt)] = False
    edges = np.flatnonzero(np.diff(np.r_[0, free.astype(np.int8), 0]))
    worst: tuple[float, float] | None = None
    stretches = [(a, b) for a, b in zip(edges[::2], edges[1::2], strict=True) if b - a >= n_win]
    if not stretches:
        return None
    # lazy: scipy.signal's filter only for a run with a window of free space to filter
    from scipy.signal import butter, sosfiltfilt

    sos = butter(4, [lo, hi], btype="band", fs=fs, output="sos")
    for first, stop in stretches:  # each free stretch
        band = sosfiltfilt(sos, xd_world_m_s[first:stop], axis=0)
        for i in range(0, stop - first - n_win + 1, n_win):
            rms = float(np.sqrt(np.mean(band[i : i + n_win] ** 2, axis=0)).max())
            if worst is None or rms > worst[0]:
                worst = (rms, float(t[first + i]))
    return worst


#: Settled: |f_meas − its final value| within max(SETTLE_ABS_N, SETTLE_REL × f_ref) for good.
SETTLE_ABS_N = 1.0


SETTLE_REL = 0.05


#: A hold segment's oscillation "decays" when the true force error's peak-to-peak over its last
#: DECAY_WINDOW_S is at most DECAY_RATIO times that over its first, or below SETTLE_ABS_N.
DECAY_WINDOW_S = 0.3


DECAY_RATIO = 0.5


#: A hold measured over less than this [s] (force control engaged just before its end) has
#: its overshoot and settling time left null: a few ticks hold no response to judge.
MIN_MEASURED_S = 0.1


#: More contact losses than this after the first contact is "keeps losing contact".
MAX_CONTACT_LOSSES = 2


#: The controller modes recorded for position and for force control (``mode`` in run.npz).
POSITION_MODE, FORCE_MODE = int(Mode.POSITION), int(Mode.FORCE)


#: The impact peak is the largest true force within this time after first contact [s].
IMPACT_WINDOW_S = 0.1


def engaged_time_s(t: np.ndarray, contact: np.ndarray, mode: np.ndarray) -> float | None:
    """When force control is engaged: the first contact, or, where the controller enters force
    mode (a supervisor), the first tick in force mode after it; ``None`` if never."""
    if not contact.any():
        return None
    first = int(np.argmax(contact))
    if (mode == FORCE_MODE).all() or not (mode == FORCE_MODE).any():
        return float(t[first])  # a force law from the start, or none at all: the contact
    force = np.flatnonzero((mode == FORCE_MODE) & (np.arange(len(t)) >= first))
    return float(t[force[0]]) if len(force) else None


def segment_metrics(
    t: np.ndarray,
    f_meas: np.ndarray,
    f_true: np.ndarray,
    f_ref: np.ndarray,
    starts: list[float],
    engaged_s: float | None = 0.0,
) -> list[dict[str, Any]]:
    """RMS and steady error, overshoot and settling time of the measured force for each
    reference segment, counted from ``engaged_s`` (:func:`engaged_time_s`): a segment that
    ends before it is left out, one that straddles it is measured from it (``from_s``); whether
    the (noise-free) force oscillation decays in a hold."""
    out: list[dict[str, Any]] = []
    if not starts or engaged_s is None:
        return out
    dt = t[1] - t[0] if len(t) > 1 else 0.0
    ends = [*starts[1:], float(t[-1]) + dt]
    for a, b in zip(starts, ends, strict=True):
        m = (t >= a) & (t < b)
        hold = bool(np.ptp(f_ref[m]) < 1e-9) if m.any() else True
        prev = float(f_ref[t < a][-1]) if (t < a).any() else 0.0
        first_ref = float(f_ref[m][0]) if m.any() else 0.0
        m &= t >= engaged_s - 1e-12
        if m.sum() < 2:
            continue
        e = f_ref[m] - f_meas[m]
        ts = t[m]
        steady = ts >= ts[-1] - STEADY_WINDOW_S
        row: dict[str, Any] = {
            "start_s": a,
            "end_s": b,
            "from_s": float(ts[0]),
            "kind": "hold" if hold else "ramp",
            "ref_N": float(f_ref[m][-1]),
            "rms_error_N": float(np.sqrt(np.mean(e**2))),
            "steady_error_N": float(e[steady].mean()),
        }
        if hold and ts[-1] - ts[0] < MIN_MEASURED_S:  # a few ticks: no response to judge
            row["step_N"] = first_ref - prev
            row["overshoot"] = row["settling_time_s"] = None
        elif hold:
            step = first_ref - prev
            row["step_N"] = step
            # a step under the settling band (e.g. a hold after a ramp that reached its value)
            # has no overshoot to speak of
            row["overshoot"] = (
                float(max(0.0, (f_meas[m] - f_ref[m]).max() * np.sign(step)) / abs(step))
                if abs(step) > SETTLE_ABS_N
                else None
            )
            # settling to the segment's own final value (a Type-0 law never reaches f_ref)
            tol = max(SETTLE_ABS_N, SETTLE_REL * abs(row["ref_N"]))
            final = float(f_meas[m][steady].mean())
            outside = np.flatnonzero(np.abs(f_meas[m] - final) > tol)
            if len(outside) == 0:
                row["settling_time_s"] = 0.0
            elif outside[-1] < len(e) - 1:
                origin = a if ts[0] - a < dt else float(ts[0])  # from the engagement, if later
                row["settling_time_s"] = float(ts[outside[-1] + 1] - origin)
            else:
                row["settling_time_s"] = None  # never settles within the segment
            n_win = round(DECAY_WINDOW_S / dt)
            if len(e) >= 3 * n_win:
                e_true = f_ref[m] - f_true[m]
                early, late = np.ptp(e_true[:n_win]), np.ptp(e_true[-n_win:])
                row["decays"] = bool(late <= max(SETTLE_ABS_N, DECAY_RATIO * early))
        out.append(row)
    return out


def max_position_error_m(
    a: dict[str, np.ndarray], position_axes: Mapping[int, np.ndarray] | None
) -> float | None:
    """The largest distance along a world axis [m] between the tool and its position
    reference, over the axes and ticks the law holds to it (``position_axes``: per mode, the
    (3,) axes; none: every axis throughout); None where the law never holds an axis to it."""
    table = np.ones((max(int(m) for m in Mode) + 1, 3), bool)
    for mode, axes in (position_axes or {}).items():
        table[mode] = axes
    held = table[a["mode"].astype(np.intp)]
    err = np.abs(a["x_ref_world_m"] - a["x_tool_world_m"])[held]
    return float(err.max()) if err.size else None


def compute_metrics(
    a: dict[str, np.ndarray],
    disturbances: Sequence[Any] = (),
    segment_starts: Sequence[float] = (),
    completed: bool = True,
    position_axes: Mapping[int, np.ndarray] | None = None,
) -> dict[str, Any]:
    """The metrics of ``summary.json`` (defined in docs/guide/outputs.md); ``position_axes``:
    per controller mode, the world axes the law holds to the reference position."""
    t, f_meas, f_true = a["t_s"], a["force_meas_N"], a["force_true_N"]
    if len(t) < 2:
        return {"ticks": len(t), "stable": False}
    steady = t >= t[-1] - STEADY_WINDOW_S
    contact = a["in_contact"]
    first = int(np.argmax(contact)) if contact.any() else None
    losses = 0
    if first is not None:
        c = contact[first:]
        losses = int(np.count_nonzero(c[:-1] & ~c[1:]))
    engaged = engaged_time_s(t, contact, a["mode"])
    segments = segment_metrics(t, f_meas, f_true, a["force_ref_N"], list(segment_starts), engaged)
    after = t >= (t[first] if first is not None else t[0])
    err = a["force_ref_N"] - f_true
    out: dict[str, Any] = {
        "ticks": len(t),
        "peak_force_meas_N": float(f_meas.max()),
        "peak_force_true_N": float(f_true.max()),
        "steady_force_meas_N": float(f_meas[steady].mean()),
        "steady_force_true_N": float(f_true[steady].mean()),
        "steady_force_ref_N": float(a["force_ref_N"][steady].mean()),
        "first_contact_s": None if first is None else float(t[first]),
        "peak_impact_force_N": None
        if first is None
        else float(f_true[(t >= t[first]) & (t < t[first] + IMPACT_WINDOW_S)].max()),
        "contact_losses": losses,
        "dominant_freq_rad_s": dominant_frequency_rad_s(t[after], err[after]),
        "max_tracking_error_m": max_position_error_m(a, position_axes),
        "force_rms_error_true_N": None,
        "force_growth_rate_per_s": None,
        "segments": segments,
    }
    if engaged is not None:  # the true force's tracking error while force control is engaged
        held = t >= engaged
        out["force_rms_error_true_N"] = float(np.sqrt(np.mean(err[held] ** 2)))
    out["force_growth_rate_per_s"] = growth_rate_per_s(t, err, segments)
    chatter = free_space_chatter(t, a["xd_tool_world_m_s"], contact)
    out["free_space_chatter_mm_s"] = None if chatter is None else 1e3 * chatter[0]
    out["free_space_chatter_at_s"] = None if chatter is None else chatter[1]
    decays = [s.get("decays", True) for s in segments]
    out["stable"] = bool(completed and losses <= MAX_CONTACT_LOSSES and all(decays))
    if disturbances:
        t_end = max(d.start_s + d.duration_s for d in disturbances)
        t_start = min(d.start_s for d in disturbances)
        after_d, during = t >= t_end, t >= t_start
        # None when the run ended (or failed) before the first disturbance
        out["disturbance_peak_force_true_N"] = float(f_true[during].max()) if during.any() else None
        out["oscillation_freq_rad_s"] = dominant_frequency_rad_s(t[after_d], f_true[after_d])
    return out
