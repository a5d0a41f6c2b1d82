"""The chapter-5 pipeline: gait data -> a processed, repeated reference trajectory.

Steps (thesis 5.2-5.3, 7.5.2), each recorded in ``Reference.assumptions`` when it fills a gap:

1. Ground reactions per foot; plates without a side are split by the 100 N rule (5.2.1).
2. One gait cycle from right heel strike to the next: the whole file for gait-cycle data
   (the 100 % row is the next cycle's 0 % and is dropped), otherwise the ``cycle``-th
   complete cycle between heel strikes found in the right foot's vertical force (20 N).
   With ``leg="left"`` the cycle is cut between left heel strikes and then moved by half a
   cycle so that phase 0 is still a right heel strike.
3. The cycle is resampled to M uniform phases (M = the source's frames per cycle) by a cubic
   spline, and each channel's end-start seam is blended (7.5.2; `periodic.blend_seam`).
4. One leg to both: unilateral data (GCD means), a missing leg or ``leg="right"/"left"``
   give the other leg the same joint angles half a cycle later (5.3; exactly 50 %: the
   thesis's shift of 26 of 51 rows comes from counting the repeated 100 % row).
5. Joint angles -> absolute segment angles by `fes_gait.model.joints.segment_angles`;
   no lumbar data: body = pelvis (5.3.2); no toe data: toe = foot (5.2.2), except that the toe
   lies flat on the floor while its foot is heel-up in stance and returns to the foot's line
   over 12 % of the cycle after toe off (`pipeline_kinematics.with_flat_toes`;
   events.toe_flat_weights).
6. Velocities and accelerations: exact derivatives of the cycle's Fourier interpolant with
   the zero-lag equivalent of the thesis filter 1/(0.0004 s^2 + 0.04 s + 1) (error model in
   `fes_gait.reference.periodic`); ``filter_tau=0`` for unfiltered derivatives.
7. Repetition over ``cycles`` cycles at ``rate_hz``: t = k / rate_hz for t < cycles x stride
   time (the thesis also stops one step short of the end, 5.2.3).
8. Mass: given, else from the file, else mean total vertical ground reaction over the
   cycle / 9.81 (5.3.1); height: given, else the file's, else 1.70 m (5.3.3; Appendix B's
   code uses 1.75 m, the text 1.70 m: we follow the text).
9. Pelvis translation: measured (OpenSim pelvis_tx/ty): x = mean forward speed x t +
   a periodic part, y periodic; else the thesis's assumption 5.3.3 made explicit: constant
   forward speed stride length / stride time, x = v t from 0, y = 0 (height unknown), zero
   acceleration (``pelvis_motion = "assumed"``). Treadmill trials stay in the lab frame
   unless ``belt_speed`` is given (then x and the centres of pressure gain belt_speed x t).
   The plant's root q[0:2] (upper-body centre of mass) needs the skeleton: not done here.
10. Ground reactions and joint moments are resampled linearly (not differentiated); moments
   given per kg are multiplied by the mass; moments that do not cover the cycle are dropped.

This module orders the steps; the angle steps (3-6, 9) are `pipeline_kinematics`, the force
steps (1, 10) `pipeline_kinetics`, the cycle (2) and events `cycle`.
"""

import numpy as np

from fes_gait.model.joints import joint_angles
from fes_gait.reference.cycle import _cycle_clock, _events
from fes_gait.reference.errors import ReferenceDataError
from fes_gait.reference.events import CONTACT_THRESHOLD_N, assign_to_feet
from fes_gait.reference.gait_data import LEFT, RIGHT, SIDES, frozen_array
from fes_gait.reference.periodic import THESIS_FILTER_TAU, fit_cycle
from fes_gait.reference.pipeline_kinematics import (
    pelvis_trajectory,
    segment_samples,
    with_flat_toes,
)
from fes_gait.reference.pipeline_kinetics import (
    foot_reactions,
    reference_moments,
    reference_reactions,
)
from fes_gait.reference.readers import read_gait_data, with_companion_files
from fes_gait.reference.trajectory import Reference

GRAVITY = 9.81  # m/s^2, as the thesis's mass rule (5.3.1)
DEFAULT_HEIGHT = 1.70  # m, thesis 5.3.3
REQUIRED_LEG_JOINTS = ("hip", "knee", "ankle")
LEGS = ("both", "right", "left")
MASS_GRID = 4096  # phases at which the mean vertical force is integrated


def load_reference(
    path,
    *,
    cycles=3,
    rate_hz=1000.0,
    leg="both",
    fmt="auto",
    grf_path=None,
    moments_path=None,
    cycle=0,
    stride_time=None,
    mass=None,
    height=None,
    filter_tau=THESIS_FILTER_TAU,
    belt_speed=0.0,
    contact_threshold=CONTACT_THRESHOLD_N,
    blend=True,
):
    """Read gait data (GCD, OpenSim .mot/.sto, CSV, C3D) and process it into a `Reference`.

    ``grf_path``: ground reactions in a separate file (found automatically as ``*_grf.mot``
    beside an ``*_ik.mot``); ``moments_path``: inverse-dynamics moments (.sto). The other
    options are those of `build_reference`.
    """
    data = with_companion_files(
        read_gait_data(path, fmt), grf_path=grf_path, moments_path=moments_path
    )
    return build_reference(
        data,
        cycles=cycles,
        rate_hz=rate_hz,
        leg=leg,
        cycle=cycle,
        stride_time=stride_time,
        mass=mass,
        height=height,
        filter_tau=filter_tau,
        belt_speed=belt_speed,
        contact_threshold=contact_threshold,
        blend=blend,
    )


def build_reference(
    data,
    *,
    cycles=3,
    rate_hz=1000.0,
    leg="both",
    cycle=0,
    stride_time=None,
    mass=None,
    height=None,
    filter_tau=THESIS_FILTER_TAU,
    belt_speed=0.0,
    contact_threshold=CONTACT_THRESHOLD_N,
    blend=True,
):
    """Process `GaitData` into a `Reference` (module docstring). ``blend=False`` skips the
    end-start blend (for demonstrating the seam transient, 7.5.2)."""
    _check_options(cycles, rate_hz, leg, cycle, filter_tau)
    notes = []
    if data.kinematics is None:
        raise ReferenceDataError(data.source, "no joint angles: a reference needs them")
    feet = assign_to_feet(
        data.ground_reactions, data.kinematics, data.source, contact_threshold, data.markers
    )
    source_side, mirrored = _source_legs(data, leg, notes)
    clock = _cycle_clock(
        data, feet, source_side if mirrored else RIGHT, cycle, stride_time, contact_threshold
    )

    events = _events(data, feet, clock, source_side, mirrored, contact_threshold)
    samples, toes_from_foot = segment_samples(data, clock, source_side, mirrored, blend, notes)
    segments = with_flat_toes(fit_cycle(samples, clock.period), events, toes_from_foot)
    count = int(np.ceil(cycles * clock.period * rate_hz - 1e-9))
    t = np.arange(count) / rate_hz
    phase = np.mod(t / clock.period, 1.0)
    cycle_index = np.minimum(np.floor(t / clock.period).astype(int), cycles - 1)
    angles, velocities, accelerations = segments.evaluate(phase, orders=(0, 1, 2), tau=filter_tau)

    mass = _checked_mass(mass if mass is not None else data.mass)
    reactions = None
    if any(feet[side] for side in SIDES):
        if mass is None:  # the mean total vertical force over a cycle is the body weight (5.3.1)
            grid = np.arange(MASS_GRID) / MASS_GRID
            loads = foot_reactions(data, feet, clock, grid, source_side, mirrored)
            mass = sum(float(np.mean(foot["force"][:, 1])) for foot in loads.values()) / GRAVITY
            notes.append(
                "mass from the ground reactions: mean total vertical force / 9.81 (thesis 5.3.1)"
            )
        reactions = reference_reactions(
            foot_reactions(data, feet, clock, phase, source_side, mirrored),
            mass,
            belt_speed,
            t,
            data.source,
        )
        if mirrored:
            notes.append(
                "ground reaction of the other foot = the measured foot's half a cycle "
                "later (thesis 5.2.1)"
            )
    moments, moment_sd = reference_moments(data, clock, phase, source_side, mirrored, mass, notes)
    position, velocity, acceleration, pelvis_motion = pelvis_trajectory(
        data, clock, t, phase, filter_tau, belt_speed, blend, notes
    )
    if height is None:
        height = data.height
    if height is None:
        height = DEFAULT_HEIGHT
        notes.append(f"height unknown: assumed {DEFAULT_HEIGHT} m (thesis 5.3.3)")
    return Reference(
        source=data.source,
        t=frozen_array(t),
        rate_hz=float(rate_hz),
        stride_time=clock.period,
        cycles=int(cycles),
        phase=frozen_array(phase),
        cycle_index=frozen_array(cycle_index, int),
        segment_angles=frozen_array(angles),
        segment_velocities=frozen_array(velocities),
        segment_accelerations=frozen_array(accelerations),
        joint_angles=frozen_array(joint_angles(angles)),
        pelvis_position=position,
        pelvis_velocity=velocity,
        pelvis_acceleration=acceleration,
        pelvis_motion=pelvis_motion,
        ground_reactions=reactions,
        joint_moments=moments,
        joint_moment_sd=moment_sd,
        mass=mass,
        height=float(height),
        stride_length=data.stride_length,
        events=events,
        assumptions=tuple(notes),
    )


# --- the options and the source leg (the steps themselves: pipeline_kinematics, _kinetics) ---


def _check_options(cycles, rate_hz, leg, cycle, filter_tau):
    if int(cycles) != cycles or cycles < 1:
        raise ValueError(f"cycles must be a positive integer, not {cycles!r}")
    if not (np.isfinite(rate_hz) and rate_hz > 0.0):
        raise ValueError(f"rate_hz must be positive, not {rate_hz!r}")
    if leg not in LEGS:
        raise ValueError(f"leg must be one of {LEGS}, not {leg!r}")
    if int(cycle) != cycle or cycle < 0:
        raise ValueError(f"cycle must be a non-negative integer, not {cycle!r}")
    if not filter_tau >= 0.0:
        raise ValueError(f"filter_tau must be >= 0, not {filter_tau!r}")


def _source_legs(data, leg, notes):
    """The measured leg to read, and whether the other leg is made from it."""
    present = {
        side: all(f"{side[0]}_{joint}" in data.kinematics.values for joint in REQUIRED_LEG_JOINTS)
        for side in SIDES
    }
    if data.unilateral:
        source = RIGHT
    elif leg == "both":
        if present[RIGHT] and present[LEFT]:
            return RIGHT, False
        source = LEFT if present[LEFT] else RIGHT
    else:
        source = leg
    if not present[source]:
        missing = [
            f"{source[0]}_{joint}"
            for joint in REQUIRED_LEG_JOINTS
            if f"{source[0]}_{joint}" not in data.kinematics.values
        ]
        raise ReferenceDataError(
            data.source,
            f"no {source}-leg joint angles",
            label=", ".join(data.source_names.get(name, name) for name in missing),
        )
    other = LEFT if source == RIGHT else RIGHT
    why = (
        "unilateral data"
        if data.unilateral
        else f"leg={leg!r}"
        if leg != "both"
        else f"no {other}-leg data"
    )
    notes.append(f"{why}: {other} leg = {source} leg half a cycle later (thesis 5.3)")
    return source, True


def _checked_mass(mass):
    if mass is None:
        return None
    if not (np.isfinite(mass) and mass > 0.0):
        raise ValueError(f"mass must be positive, not {mass!r}")
    return float(mass)
