"""Reader for C3D motion-capture files (c3d.org, "The C3D File Format User Guide"), through ezc3d.

Gait labs (Vicon, Qualisys, Motion Analysis) store a trial as one C3D file: 3-D "points"
(markers, and model outputs such as Plug-in Gait's joint angles) and analog channels
(force plates), sampled on one clock. ezc3d (the field's maintained C++ reader) decodes the
binary file (Intel and DEC processors, integer and float storage, more than 65535 frames,
LABELS2..., ANALOG:SCALE/OFFSET/GEN_SCALE); this module is the semantic layer, into a
time-based `GaitData`:

* joint angles from Plug-in Gait outputs ``LHipAngles``, ``RKneeAngles``, ``LAnkleAngles``,
  ``RPelvisAngles`` (x component = sagittal; POINT:ANGLE_UNITS, degrees by default) and
  moments ``LHipMoment``, ``RKneeMoment``, ``LAnkleMoment`` (POINT:MOMENT_UNITS N mm or N m,
  default N mm), mapped with the same rule as the GCD reader (`vicon.SAGITTAL_CURVES`).
  Moments are per kg when the unit says ``/kg``, and also when it does not but none reaches
  10 (N m): Vicon writes ``Nmm`` over its body-mass-normalised outputs, and no walking moment
  per kg comes near 10 N m/kg while absolute ones exceed it;
* the pelvis translation: the ASIS midpoint (markers LASI, RASI), which is the origin of
  Delp's pelvis frame that `coordinates` expects;
* the Plug-in Gait lower-body markers (`MARKERS`: ASIS, PSIS, sacrum, thigh, knee, tibia,
  ankle, heel, toe) in our frame (m) as ``GaitData.markers``: the ankles tell which foot is
  on a plate (thesis 5.2.1), the heels and toes give foot strikes without plates, and
  `markers.sagittal_angles` turns them into joint angles for trials without model outputs
  (with the subject measurements of PROCESSING, as Plug-in Gait uses them);
* ground reactions from FORCE_PLATFORM types 1-4 on their analog clock, one `GroundReaction`
  per plate with ``side=None`` and its surface centre (the pipeline assigns each contact to
  the foot whose ankle marker is nearest that centre when the force first exceeds 100 N);
  their 3-D force, centre of pressure and free moment in our frame go to ``extra``
  (``plate1_force``, ``plate1_cop``, ``plate1_free_moment``). The plate frame comes from
  CORNERS (quadrants +x+y, -x+y, -x-y, +x-y); ORIGIN is the vector from the plate origin to
  the surface centre (z < 0; a positive z, the old AMTI sign, is flipped); type 1 gives the
  centre of pressure from the surface centre, type 3 (Kistler) ORIGIN = a, b, az0, type 4
  applies CAL_MATRIX (stored column by column) to volts. Forces are taken as N, moments
  as N x POINT:UNITS (as the C3D guide requires). The channels are the action on the plate
  (the C3D guide) or the reaction on the foot (Vicon Nexus: Fz < 0 under load): the one whose
  loaded vertical reaction points up is taken;
* gait events from the EVENT group (``Foot Strike`` / ``Foot Off`` with context ``Right`` /
  ``Left``, TIMES as minutes and seconds), as times on the same clock as the frames;
* the body mass and height from PROCESSING:Bodymass / Height (Vicon), when present.

Labels may carry a subject prefix (``Subject1:LHipAngles``); frames with an invalid point
(residual < 0) at the start or end of the record are dropped, gaps inside are refused (the
markers keep their gaps as NaN: `markers` fills short ones).

Frames. Our frame is x forward, y up, z to the subject's right. Up is the lab axis named by
POINT:Y_SCREEN (the axis drawn upwards), else +Z (most labs). Forward is the lab's
horizontal axis nearest the pelvis's mean anterior direction: ASIS midpoint minus PSIS
midpoint (LPSI, RPSI) or SACR; that works on a treadmill too. Without those markers pass
``forward="+x"`` (etc.) to `read_c3d`; the direction is only needed for plates and markers.
Time: frame k (1-based) is at t = (k - 1) / POINT:RATE, as in Vicon's event times.

Opening the file safely (malformed files crash or hang ezc3d) and reading its samples is
`c3d_file`. Not read: MIPS (big-endian) files (ezc3d does not read them), force-plate baselines
(FORCE_PLATFORM:ZERO), plate types 5 and up, other analog channels (EMG), lumbar and toe angles
(Plug-in Gait has no sagittal output for them).
"""

from types import MappingProxyType

import numpy as np

from fes_gait.reference.c3d_file import C3DFile, parameter_unit, read_samples
from fes_gait.reference.c3d_plates import force_plates
from fes_gait.reference.errors import ReferenceDataError
from fes_gait.reference.gait_data import LEFT, RIGHT, TIME, GaitData, Series, frozen_mapping
from fes_gait.reference.markers import sagittal_angles
from fes_gait.reference.plausible import (
    check_angle_unit,
    check_angles,
    check_forces,
    check_moments,
)
from fes_gait.reference.points import (
    LENGTH_UNITS,
    SIDE_LETTERS,
    lab_axis,
    lab_markers,
    pelvis_translation,
    trimmed_series,
    walking_axis,
)
from fes_gait.reference.vicon import ANGLE, SAGITTAL_CURVES

ANGLE_UNITS = {"deg": np.pi / 180.0, "rad": 1.0}
MOMENT_UNITS = {
    "nmm": 1e-3,
    "nm": 1.0,
    "nmm/kg": 1e-3,
    "nm/kg": 1.0,
}  # per kg or not: _model_outputs
ABSOLUTE_MOMENT = (
    10.0  # N m: no sagittal joint moment per kg of walking (or running) gets near this
)
EVENT_KINDS = {"foot strike": "heel_strike", "foot off": "toe_off"}
PLUG_IN_GAIT = {curve.plug_in_gait: curve for curve in SAGITTAL_CURVES}
SOURCE_NAMES = {
    **{
        curve.our_name(side): f"{letter}{curve.plug_in_gait}"
        for letter, side in reversed(SIDE_LETTERS.items())
        for curve in SAGITTAL_CURVES
        if curve.kind == ANGLE
    },  # the right side's pelvis last: it is preferred
    "lumbar": "(no C3D output)",
    "r_toe": "(no C3D output)",
    "l_toe": "(no C3D output)",
}


def _up(c3d):
    screen = c3d.strings("POINT:Y_SCREEN")
    if not screen:
        return np.array([0.0, 0.0, 1.0])
    if lab_axis(screen[0]) is None:
        raise c3d.error("POINT:Y_SCREEN", f"{screen[0]!r} is not an axis (+X, -Y, +Z...)")
    return lab_axis(screen[0])


def _model_outputs(c3d, samples):
    """Joint angles and moments from Plug-in Gait outputs, each {our name: (source label, values)},
    and whether the moments are per kg: when POINT:MOMENT_UNITS says so (``Nmm/kg``), and also
    when it does not but no moment reaches `ABSOLUTE_MOMENT` (Vicon writes ``Nmm`` over its
    body-mass-normalised outputs)."""
    _, angle_scale = parameter_unit(c3d, "POINT:ANGLE_UNITS", ANGLE_UNITS, "deg")
    unit, moment_scale = parameter_unit(c3d, "POINT:MOMENT_UNITS", MOMENT_UNITS, "nmm")
    per_kg = unit.endswith("/kg")
    angles, moments = {}, {}
    for column, label in enumerate(samples.point_labels):
        side, output = SIDE_LETTERS.get(label[:1]), PLUG_IN_GAIT.get(label[1:])
        if side is None or output is None:
            continue
        name = output.our_name(side)
        x = samples.points[:, column, 0]
        if output.kind == ANGLE:
            if name == "pelvis" and name in angles and side == LEFT:
                continue  # one pelvis: the right output when both are present
            angles[name] = (label, output.sign * angle_scale * x)
        else:
            moments[name] = (label, output.sign * moment_scale * x)
    if moments and not per_kg:
        per_kg = (
            max(np.nanmax(np.abs(values), initial=0.0) for _, values in moments.values())
            < ABSOLUTE_MOMENT
        )
    return angles, moments, per_kg


def _events(c3d):
    """Foot strikes and foot offs of the EVENT group: {"right_heel_strike": times (s), ...}."""
    used = int(c3d.scalar("EVENT:USED", 0.0))
    if not used:
        return {}
    labels, contexts, times = (
        c3d.strings("EVENT:LABELS"),
        c3d.strings("EVENT:CONTEXTS"),
        c3d.numbers("EVENT:TIMES"),
    )
    if len(labels) < used or len(contexts) < used or times is None or len(times) < 2 * used:
        raise c3d.error("EVENT:USED", f"{used} events, but LABELS, CONTEXTS or TIMES hold fewer")
    events = {}
    for label, context, (minutes, seconds) in zip(
        labels, contexts, times[: 2 * used].reshape(used, 2)
    ):
        kind, side = (
            EVENT_KINDS.get(label.lower()),
            {"right": RIGHT, "left": LEFT}.get(context.lower()),
        )
        if kind is not None and side is not None:
            events.setdefault(f"{side}_{kind}", []).append(60.0 * minutes + seconds)
    return {name: sorted(values) for name, values in events.items()}


def _check(
    path, c3d, samples, kinematics, angles, moment_series, moments, per_kg, reactions, mass, model
):
    """`plausible` ranges, naming the frame (1-based, of the file's record) and the point or
    plate."""

    def locate(labels, series):
        first = (
            0
            if series is None
            else int(np.searchsorted(samples.point_time, series.base[0] - 1e-9))
        )
        return lambda name, row: (None, f"frame {first + row + 1}, point {labels[name][0]}")

    if kinematics is not None:
        unit = parameter_unit(c3d, "POINT:ANGLE_UNITS", ANGLE_UNITS, "deg")[0]
        for name, (label, values) in angles.items():
            if model and name not in ("pelvis_x", "pelvis_y"):
                check_angle_unit(
                    path, unit, label, values[np.isfinite(values)], "POINT:ANGLE_UNITS says rad"
                )
        check_angles(path, kinematics.base, kinematics.values, locate(angles, kinematics))
    if moment_series is not None:
        check_moments(path, moment_series.values, locate(moments, moment_series), per_kg)
    for reaction in reactions:
        check_forces(
            path,
            reaction.name,
            reaction.force,
            lambda name, row, _: (None, f"{name} sample {row + 1}"),
            mass if mass > 0.0 else None,
        )


def _subject_measurements(c3d):
    """PROCESSING lengths and widths (mm -> m) and static offsets (rad) that `markers` uses."""
    values = {}
    for name in (
        "LegLength",
        "AsisTrocanterDistance",
        "KneeWidth",
        "AnkleWidth",
        "StaticPlantFlex",
    ):
        for letter in SIDE_LETTERS:
            value = c3d.scalar(f"PROCESSING:{letter}{name}", np.nan)
            if np.isfinite(value) and (value > 0.0 or name == "StaticPlantFlex"):
                values[f"{letter}{name}"] = value if name.startswith("Static") else value / 1000.0
    return values


def _marker_angles(path, c3d, samples, markers):
    """Joint angles from the markers ({our name: (source, values)}), for files without model
    outputs."""
    time = samples.point_time
    angles = sagittal_angles(path, Series.build(time, markers), _subject_measurements(c3d))
    return {name: ("markers", values) for name, values in angles.items()}


def read_c3d(path, forward=None, angles="auto"):
    """Read a C3D file into a time-based `GaitData` (see the module docstring).

    ``forward`` names the lab axis the subject walks along (``"+x"``, ``"-y"``...) when the
    file lacks the pelvis markers it is otherwise found from. ``angles``: ``"model"`` (the
    Plug-in Gait outputs), ``"markers"`` (`markers.sagittal_angles`) or ``"auto"`` (the model
    outputs when the file has them, else the markers).
    """
    if angles not in ("auto", "model", "markers"):
        raise ValueError(f"angles must be 'auto', 'model' or 'markers', not {angles!r}")
    path = str(path)
    c3d = C3DFile(path)
    if c3d.get("POINT:USED") is None:
        raise c3d.error("POINT:USED", "missing: no POINT group")
    samples = read_samples(c3d)
    _, length = parameter_unit(c3d, "POINT:UNITS", LENGTH_UNITS, "mm")
    up = _up(c3d)
    forward_axis = walking_axis(samples, up, forward)
    to_ours = (
        None if forward_axis is None else np.array([forward_axis, up, np.cross(forward_axis, up)])
    )

    model_angles, moments, per_kg = _model_outputs(c3d, samples)
    reactions, extra = force_plates(c3d, samples, to_ours, length)
    markers = lab_markers(samples, to_ours, length)
    use_markers = angles == "markers" or (angles == "auto" and not model_angles and markers)
    angles = _marker_angles(path, c3d, samples, markers) if use_markers else model_angles
    if not (angles or reactions):
        raise ReferenceDataError(
            path,
            "neither Plug-in Gait joint angles (e.g. LHipAngles, RKneeAngles, "
            "RPelvisAngles) nor force plates (FORCE_PLATFORM:USED > 0)",
        )
    if angles:
        angles.update(pelvis_translation(samples, to_ours, length))
    mass = c3d.scalar("PROCESSING:BODYMASS", 0.0)
    height = c3d.scalar("PROCESSING:HEIGHT", 0.0) / 1000.0  # Vicon writes mm
    kinematics = trimmed_series(path, samples.point_time, angles)
    moment_series = trimmed_series(path, samples.point_time, moments)
    _check(
        path,
        c3d,
        samples,
        kinematics,
        angles,
        moment_series,
        moments,
        per_kg,
        reactions,
        mass,
        not use_markers,
    )
    return GaitData(
        source=path,
        format="c3d",
        base_kind=TIME,
        kinematics=kinematics,
        moments=moment_series,
        moments_per_kg=per_kg,
        ground_reactions=tuple(reactions),
        mass=mass if mass > 0.0 else None,
        height=height if height > 0.0 else None,
        events=frozen_mapping(_events(c3d)),
        markers=Series.build(samples.point_time, markers) if markers else None,
        source_names=MappingProxyType(SOURCE_NAMES),
        extra=frozen_mapping(extra),
    )
