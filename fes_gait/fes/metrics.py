"""The "fes" entry of the metrics schema: what the FES controller and the stimulator did.

Over the analysed (last) cycle, per channel that delivered: charge per cycle [uC] (charge per
pulse phase x pulses), the share of the cycle it was on, and when it switched on and off as
fractions of the reference's cycle (0 = the cycle's start, right heel strike); the
stimulator's counters over the whole run (commands, clamps, watchdog stops, refused channels).
Per cycle of the whole walk (`per_cycle`): the largest joint angle error [deg], the largest right
ankle error [deg], the right and left toe clearance over swing [mm], the charge [uC] of every
channel together, the largest current of any channel [mA], the RMS of the right ankle's deficit
the stimulation could not give [N m] (sliding_mode only) and the lowest fitness of a stimulated
muscle at the cycle's end, so fatigue over a long walk shows as a trend, and the cycle where the
stimulated muscles run out of strength as the unmet deficit's and the tracking error's rise.
"""

import numpy as np

from fes_gait.control.metrics import analysed_cycle
from fes_gait.model.joints import JOINT_INDEX, JOINTS, ROOT_DOFS, joint_angles


def _edges(on, phase):
    """(onset, offset) cycle phases of the channel's first switch-on and first switch-off in the
    cycle, read circularly (a stimulation running over the cycle's start switches on in the cycle
    before); None where the channel never switches."""
    order = np.argsort(phase)
    on, phase = on[order], phase[order]
    before = np.roll(on, 1)
    rising, falling = np.flatnonzero(on & ~before), np.flatnonzero(~on & before)
    return (
        float(phase[rising[0]]) if rising.size else None,
        float(phase[falling[0]]) if falling.size else None,
    )


def channel_metrics(record, rows, phase, period_s):
    """{channel label: {...}} over the rows (bool mask) of a FesRecord."""
    charge = record.charge_uc[rows] * record.frequency_hz[rows] * period_s
    entries = {}
    for index, (number, muscle) in enumerate(zip(record.channels, record.muscles)):
        on = (
            (record.current_ma[rows, index] > 0)
            & (record.pulse_width_us[rows, index] > 0)
            & (record.frequency_hz[rows, index] > 0)
        )
        if not on.any():
            continue
        onset, offset = _edges(on, phase)
        entries[f"{number}:{muscle}"] = {
            "charge_uC_per_cycle": float(charge[:, index].sum()),
            "on_pct": float(100.0 * on.mean()),
            "onset_cycle_fraction": onset,
            "offset_cycle_fraction": offset,
            "peak_current_ma": float(record.current_ma[rows, index].max()),
            "peak_pulse_width_us": float(record.pulse_width_us[rows, index].max()),
        }
    return entries


def per_cycle(result, record, cycles=None):
    """Per gait cycle of the walk: largest joint error and right ankle error [deg], toe clearance
    [mm] per side, charge [uC], lowest fitness of a stimulated muscle at the cycle's end (None
    without a patient's stimulated muscles). A run a fall ended has rows only for the cycles it
    reached. cycles: the 0-based cycles to give rows for (default all), so a run in progress
    (fes_gait.fes.loop.CycleWatch) reports each cycle once, as it ends."""
    from fes_gait.patient.metrics import clearance_over_swing

    run, reference = result.run, result.reference
    period = result.controller.period
    stride = reference.stride_time
    index = np.minimum((run.t / stride).astype(int), reference.cycles - 1)
    rows = []
    for cycle in range(reference.cycles) if cycles is None else cycles:
        mask = index == cycle
        if not mask.any():
            break
        errors = np.degrees(np.abs(joint_angles(run.error[mask, ROOT_DOFS:])))
        clearance = {}
        for side in ("right", "left"):
            swing = clearance_over_swing(result, mask, side)
            clearance[side] = None if swing is None else float(swing[1].min() * 1000.0)
        charge = float((record.charge_uc[mask] * record.frequency_hz[mask]).sum() * period)
        unmet = record.unmet_Nm[mask][:, JOINT_INDEX["r_ankle"]]
        fitness = (
            None
            if run.patient is None or not run.patient["fitness"].size
            else run.patient["fitness"][mask]
        )
        rows.append(
            {
                "cycle": cycle + 1,
                "max_joint_error_deg": float(errors.max()),
                "r_ankle_max_error_deg": float(errors[:, JOINT_INDEX["r_ankle"]].max()),
                "toe_clearance_min_mm": clearance,
                "charge_uC": charge,
                "peak_current_ma": float(record.current_ma[mask].max(initial=0.0)),
                "r_ankle_unmet_rms_Nm": None
                if np.isnan(unmet).all()
                else float(np.sqrt(np.nanmean(unmet**2))),
                "fitness_min": None
                if fitness is None or not len(fitness)
                else float(fitness[-1].min()),
            }
        )
    return rows


def fes_metrics(fes_result):
    """The "fes" metrics mapping of a fes_gait.fes.loop.FesResult."""
    result, record = fes_result.tracking, fes_result.fes
    run, reference = result.run, result.reference
    cycle = analysed_cycle(run, reference.stride_time, reference.cycles)
    phase = np.mod(run.t[cycle] / reference.stride_time, 1.0)
    unmet = record.unmet_Nm[cycle]
    return {
        "controller": record.controller,
        "channels": channel_metrics(record, cycle, phase, result.controller.period),
        "unmet_deficit_rms_Nm": (
            None
            if np.isnan(unmet).all()
            else {
                joint: float(np.sqrt(np.nanmean(unmet[:, j] ** 2)))
                for j, joint in enumerate(JOINTS)
                if not np.isnan(unmet[:, j]).all()
            }
        ),
        "stimulator": record.stimulator,
        "refused_channel_periods": record.refused_channel_periods,
        "per_cycle": per_cycle(result, record),
    }


def fes_summary(metrics):
    """A few lines for the command line: the FES controller, its channels, the patient's headline
    figures."""
    fes, patient = metrics["fes"], metrics.get("patient") or {}
    lines = [f"FES controller: {fes['controller']}"]
    for label, entry in fes["channels"].items():
        lines.append(
            f"  channel {label}: {entry['charge_uC_per_cycle']:.0f} uC per cycle, on "
            f"{entry['on_pct']:.0f} % "
            f"(on at {_fraction(entry['onset_cycle_fraction'])}, off at "
            f"{_fraction(entry['offset_cycle_fraction'])} of the cycle)"
        )
    counters = fes["stimulator"]
    lines.append(
        f"  stimulator: {counters['commands_accepted']} commands, "
        f"{counters['clamp_count']} clamps, "
        f"{counters['commands_rejected']} rejected, {counters['watchdog_stops']} watchdog stops, "
        f"{fes['refused_channel_periods']} periods on non-stimulable muscles refused"
    )
    clearance = patient.get("toe_clearance_min_mm")
    if clearance:
        lines.append(
            "  toe clearance min [mm]: "
            + ", ".join(
                f"{side} {value:.1f}" if value is not None else f"{side} n/a"
                for side, value in clearance.items()
            )
        )
    return "\n".join(lines)


def _fraction(value):
    return "n/a" if value is None else f"{value:.2f}"
