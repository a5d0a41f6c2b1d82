"""The chapter-5 pipeline's kinematic steps (`pipeline` steps 3-6 and 9): the cycle's joint
angles resampled, blended at the seam and mirrored to segment angles, the flat-toe rule, and the
pelvis translation (measured, or the thesis's constant-speed assumption).

Split from `pipeline` (which orders the steps and checks the options) so that each step's rule
about angles stands in one module, beside the kinetic steps in `pipeline_kinetics`.
"""

import numpy as np
from scipy.interpolate import CubicSpline

from fes_gait.model.joints import JOINT_INDEX, N_JOINTS, SEGMENT_INDEX, segment_angles
from fes_gait.reference.errors import ReferenceDataError
from fes_gait.reference.events import TOE_RETURN, toe_flat_weights
from fes_gait.reference.gait_data import SIDES, frozen_array
from fes_gait.reference.periodic import blend_seam, fit_cycle, shift_samples

LEG_JOINTS = ("hip", "knee", "ankle", "toe")
PELVIS_MEASURED = "measured"
PELVIS_ASSUMED = "assumed"
TOE_RULE_SAMPLES = (
    512  # phases at which the flat-toe rule is applied and the segment cycle refitted
)
TOE_SMOOTHING = np.radians(1.0)  # rad, corner width of the flat-toe rule's max(-foot angle, 0)


def _own_samples(data, clock, names, smooth):
    """(M, len(names)) blended samples of kinematic channels at the cycle's own uniform phases."""
    kinematics = data.kinematics
    where = clock.start + np.arange(clock.samples) / clock.samples * clock.extent
    values = np.column_stack([kinematics.values[name] for name in names])
    return smooth(CubicSpline(kinematics.base, values, axis=0)(where))


def _on_reference_phases(samples, clock, side=None, later=0.0):
    """Own-phase uniform samples re-read at the reference's uniform phases."""
    fraction = float(clock.own_phase(0.0, side, later))
    return shift_samples(samples, fraction) if fraction else samples


def segment_samples(data, clock, source_side, mirrored, blend, notes):
    """(M, 10) segment angles at the reference's uniform phases k / M."""
    kinematics = data.kinematics
    smooth = blend_seam if blend else (lambda samples: samples)
    if "pelvis" not in kinematics.values:
        raise ReferenceDataError(
            data.source, "no pelvis angle", label=data.source_names.get("pelvis", "pelvis")
        )
    joint_samples = np.zeros((clock.samples, N_JOINTS))
    trunk = ["pelvis"] + (["lumbar"] if "lumbar" in kinematics.values else [])
    trunk_samples = _on_reference_phases(_own_samples(data, clock, trunk, smooth), clock)
    pelvis = trunk_samples[:, 0]
    if "lumbar" in kinematics.values:
        joint_samples[:, JOINT_INDEX["lumbar"]] = trunk_samples[:, 1]
    else:
        notes.append("no lumbar angle: body = pelvis (thesis 5.3.2)")
    toes_from_foot = []
    for side in SIDES:
        read_side, later = (
            (source_side, 0.0 if side == source_side else 0.5) if mirrored else (side, 0.0)
        )
        names = [
            f"{read_side[0]}_{joint}"
            for joint in LEG_JOINTS
            if f"{read_side[0]}_{joint}" in kinematics.values
        ]
        samples = _on_reference_phases(
            _own_samples(data, clock, names, smooth), clock, read_side, later
        )
        for column, name in enumerate(names):
            joint_samples[:, JOINT_INDEX[f"{side[0]}{name[1:]}"]] = samples[:, column]
        if f"{read_side[0]}_toe" not in kinematics.values:
            toes_from_foot.append(side)
            notes.append(
                f"no {side} toe angle: {side} toe = {side} foot (thesis 5.2.2), except "
                "that it lies "
                "flat on the floor while the heel is up in stance and returns to the "
                "foot's line over "
                f"{100 * TOE_RETURN:g} % of the cycle after toe off"
            )
    return segment_angles(pelvis, joint_samples), toes_from_foot


def with_flat_toes(segments, events, sides):
    """The segment cycle with each unmeasured toe (sides) kept flat on the floor while its foot is
    heel-up (toe = foot + w smooth_positive(-foot), w = events.toe_flat_weights): with toe = foot
    alone, push-off drives the toe through the floor, which then holds it (docs/reference.md)."""
    if not sides:
        return segments
    phases = np.arange(TOE_RULE_SAMPLES) / TOE_RULE_SAMPLES
    (angles,) = segments.evaluate(phases)
    weights = toe_flat_weights(events, phases)
    for side in sides:
        foot, toe = SEGMENT_INDEX[f"{side[0]}_foot"], SEGMENT_INDEX[f"{side[0]}_toe"]
        angles[:, toe] = angles[:, foot] + weights[:, SIDES.index(side)] * smooth_positive(
            -angles[:, foot]
        )
    return fit_cycle(angles, segments.period)


def smooth_positive(x, width=TOE_SMOOTHING):
    """max(x, 0) with its corner rounded over about `width` (infinitely differentiable)."""
    return 0.5 * (x + np.sqrt(x * x + width * width))


def pelvis_trajectory(data, clock, t, phase, filter_tau, belt_speed, blend, notes):
    kinematics = data.kinematics
    if "pelvis_x" in kinematics.values and "pelvis_y" in kinematics.values:
        samples = _own_samples(data, clock, ["pelvis_x", "pelvis_y"], lambda samples: samples)
        end = float(
            CubicSpline(kinematics.base, kinematics.values["pelvis_x"])(clock.start + clock.extent)
        )
        speed = (end - samples[0, 0]) / clock.period
        if abs(speed) < 0.1:
            notes.append(
                f"the pelvis hardly progresses ({speed:.3f} m/s): a treadmill trial; "
                + (
                    f"ground moved by belt_speed {belt_speed} m/s"
                    if belt_speed
                    else "lab frame kept"
                )
            )
        samples[:, 0] -= speed * clock.period * np.arange(clock.samples) / clock.samples
        if blend:
            samples = blend_seam(samples)
        start_x = speed * clock.period * float(clock.own_phase(0.0))
        cycle = fit_cycle(_on_reference_phases(samples, clock), clock.period)
        position, velocity, acceleration = cycle.evaluate(phase, orders=(0, 1, 2), tau=filter_tau)
        position[:, 0] += (speed + belt_speed) * t + start_x
        velocity[:, 0] += speed + belt_speed
        return (
            frozen_array(position),
            frozen_array(velocity),
            frozen_array(acceleration),
            PELVIS_MEASURED,
        )
    if data.stride_length is None:
        notes.append("no pelvis translation and no stride length: pelvis motion unknown")
        return None, None, None, None
    speed = data.stride_length / clock.period
    notes.append(
        "no pelvis translation: constant forward speed stride length / stride time = "
        f"{speed:.3f} m/s, "
        "x = v t from 0, y = 0 (height unknown), zero acceleration (thesis 5.3.3)"
    )
    position = np.column_stack([speed * t, np.zeros_like(t)])
    velocity = np.column_stack([np.full_like(t, speed), np.zeros_like(t)])
    return (
        frozen_array(position),
        frozen_array(velocity),
        frozen_array(np.zeros_like(position)),
        PELVIS_ASSUMED,
    )
