"""Residual reduction (what OpenSim users know as RRA) for references with measured ground
reactions.

    reduced = reduce_residuals("data/opensim_subject01_walk1_ik.mot", out_dir="rra_out",
                               ground="measured")
    reduced.result            # the TrackingResult on the adjusted model
    reduced.model_file        # the adjusted skeleton YAML (config/model_lister2004.yaml's format)

Why: with measured ground reactions the root residuals are what the model cannot explain of the
data; the data cannot know the subject's mass distribution, so, as RRA does, the means over the
analysed cycle of a tracking run give
* a total-mass correction, -mean(Fy) / g (a body too heavy needs a mean upward residual),
  distributed over all segments in proportion (inertias alike), bounded to MAX_MASS_FRACTION;
* a shift of the trunk ("body" segment) centre of mass along the trunk's x axis, -mean(Mz) /
  (m_body g) (the gravity moment m_body g dx about the root cancels the mean residual moment; the
  trunk is within a few degrees of upright, so its x axis is taken as horizontal), bounded to
  MAX_COM_SHIFT_M.
* a kinematic correction of the root path (RRA's adjustment of the pelvis translations): the
  periodic displacement whose acceleration times the subject's mass cancels the 20 Hz residual
  force less its mean, (d/dt)^2 dr = -(F - mean F) / m, integrated over the cycle in the frequency
  domain (zero mean, periodic), scaled down as a whole to MAX_ROOT_SHIFT_M if larger. Shifting
  every segment by dr changes the residual force by m dr'' (the ground reactions stay where they
  are measured), so the residual's time course is what the kinematics cannot explain;
* a kinematic correction of the trunk ("body") and pelvis angles (RRA's lumbar and pelvis-tilt
  adjustments): the periodic angle changes, harmonics up to MAX_ANGLE_FREQUENCY_HZ only (smooth by
  construction), that best cancel the 20 Hz residual moment in least squares while leaving the
  residual force as it is (the root path's part), from the residuals' per-sample linear response to
  each angle, its velocity and acceleration (finite differences of the controller's own step at
  zero tracking error along the tracked trajectory, with the measured ground reactions); the total
  is scaled down to MAX_ANGLE_RMS_DEG RMS and MAX_ANGLE_PEAK_DEG peak per angle and for the lumbar
  joint (trunk less pelvis);
* a constant root height change (residual_parts.floor_height_shift, bounded to
  MAX_ROOT_HEIGHT_SHIFT_M) that stands the loaded feet on the floor where the loads were measured.
Tracking is re-run on the adjusted model (plant and controller: it is the model of this subject)
and root path a fixed ITERATIONS times, the corrections accumulating (the bounds hold on the
totals).
"""

import dataclasses
import pathlib

import numpy as np
import yaml

from fes_gait.control.adjusted_model import write_adjusted_model, write_kinematics
from fes_gait.control.metrics import analysed_cycle, lowpass_periodic
from fes_gait.model.joints import ROOT_DOFS, SEGMENT_INDEX
from fes_gait.model.params import DEFAULT_MODEL_FILE

MAX_MASS_FRACTION = 0.10  # of the subject's mass
MAX_COM_SHIFT_M = 0.05  # trunk centre of mass shift
MAX_ROOT_SHIFT_M = 0.02  # root path correction, largest displacement
MAX_ROOT_HEIGHT_SHIFT_M = 0.10  # constant root height change standing the loaded feet on the floor
# segment angles the kinematic correction may change (trunk, pelvis)
ANGLE_SEGMENTS = ("body", "pelvis")
MAX_ANGLE_RMS_DEG = 2.5  # per corrected angle, over the cycle
MAX_ANGLE_PEAK_DEG = 5.0  # per corrected angle
MAX_ANGLE_FREQUENCY_HZ = 6.0  # highest harmonic of the angle correction
MOMENT_SCALE_NM = 30.0  # the moment target and a force of 5 % body weight weigh alike
FORCE_SCALE_FRACTION = 0.05
RESPONSE_EVERY = 2  # control instants between the response samples (500 Hz, well above 20 Hz)
FINITE_STEPS = (1e-4, 1e-3, 1e-2)  # rad, rad/s, rad/s^2: angle, velocity, acceleration steps
ITERATIONS = 8  # adjusted re-runs after the first tracking run


@dataclasses.dataclass(frozen=True)
class Correction:
    """Total changes relative to the unadjusted subject model."""

    mass_change_kg: float = 0.0
    trunk_com_shift_m: float = 0.0
    # (n, 2) root x, y displacement [m] over the analysed cycle's phase, or None
    root_shift: object = None
    root_phase: object = None  # (n,) its phase times [s] from the cycle start
    # (n, len(ANGLE_SEGMENTS)) segment angle changes [rad] at root_phase, or None
    angle_shift: object = None
    root_height_shift_m: float = 0.0  # constant, residual_parts.floor_height_shift


def periodic_double_integral(accelerations, period):
    """The zero-mean periodic displacement (n, k) whose second derivative is `accelerations` less
    their mean."""
    n = len(accelerations)
    spectrum = np.fft.rfft(accelerations, axis=0)
    omega = 2.0 * np.pi * np.fft.rfftfreq(n, d=period / n)
    spectrum[0] = 0.0
    spectrum[1:] /= -(omega[1:, None] ** 2)
    return np.fft.irfft(spectrum, n=n, axis=0)


def root_path_shift(result, previous=None):
    """Total root displacement (n, 2) cancelling the run's 20 Hz residual force less its mean, plus
    the `previous` total, scaled down as a whole to MAX_ROOT_SHIFT_M; and the phase times (n,)."""
    cycle = analysed_cycle(result.run, result.reference.stride_time, result.reference.cycles)
    rate = 1.0 / result.controller.period
    force = lowpass_periodic(result.run.residuals[cycle, :2], rate)
    phase = result.run.t[cycle] - result.run.t[cycle][0]
    mass = float(result.plant_model.skeleton.total_mass)
    shift = periodic_double_integral(-force / mass, result.reference.stride_time)
    if previous is not None:
        shift = shift + previous
    largest = float(np.max(np.hypot(shift[:, 0], shift[:, 1])))
    return (shift * min(1.0, MAX_ROOT_SHIFT_M / largest) if largest > 0 else shift), phase


ANGLE_COLUMNS = tuple(ROOT_DOFS + SEGMENT_INDEX[name] for name in ANGLE_SEGMENTS)


def shifted_trajectory(trajectory, correction, stride_time, start):
    """The CoordinateTrajectory with the correction's periodic root displacement and angle changes
    added (q, q', q''), and its constant root height change."""
    shifts = [
        (columns, shift)
        for columns, shift in (
            ((0, 1), correction.root_shift),
            (ANGLE_COLUMNS, correction.angle_shift),
        )
        if shift is not None
    ]
    q, qd, qdd = trajectory.q.copy(), trajectory.qd.copy(), trajectory.qdd.copy()
    q[:, 1] += correction.root_height_shift_m
    if not shifts:
        return dataclasses.replace(trajectory, q=q)
    period = stride_time
    n = len(correction.root_phase)
    omega = 2.0 * np.pi * np.fft.rfftfreq(n, d=period / n)
    phase = np.mod(trajectory.t - start, period)
    basis = np.exp(1j * np.outer(phase, omega))  # (N, n/2+1) harmonics at the trajectory's times
    weights = np.full(len(omega), 2.0 / n)
    weights[0] = 1.0 / n
    if n % 2 == 0:
        weights[-1] = 1.0 / n
    for columns, shift in shifts:
        spectrum = np.fft.rfft(shift, axis=0)
        for array, factor in ((q, 1.0), (qd, 1j * omega), (qdd, -(omega**2))):
            array[:, list(columns)] += np.real(basis @ (spectrum * (weights * factor)[:, None]))
    return dataclasses.replace(trajectory, q=q, qd=qd, qdd=qdd)


def perfect_tracking_residuals(controller, buffer, t, q, qd, qdd):
    """Root residuals (K, 3) of the controller's step at zero tracking error along (q, q', q'') at
    times t (K,), with the measured ground reactions of `buffer` (a
    model.session.GroundReactionBuffer)."""
    from fes_gait.control.controller import TrackingTarget
    from fes_gait.control.loop import answer_state
    from fes_gait.control.sliding_mode import SwitchingState
    from fes_gait.model import skeleton

    residuals = []
    for k in range(len(t)):
        target = TrackingTarget(q[k], qd[k], qdd[k], None)
        output, _ = answer_state(
            controller,
            SwitchingState(),
            t[k],
            q[k],
            qd[k],
            np.zeros((2, 3)),
            skeleton.joint_positions(controller.skeleton, q[k]),
            target,
            "measured",
            buffer.at(int(round(t[k] * 1e9))),
        )
        residuals.append(output.residuals)
    return np.array(residuals)


def residual_response(controller, buffer, t, q, qd, qdd):
    """The residuals' per-sample linear response (K, 3, a, 3) along the trajectory samples to each
    ANGLE_SEGMENTS angle (a) and its velocity and acceleration (last axis), by forward
    differences."""
    base = perfect_tracking_residuals(controller, buffer, t, q, qd, qdd)
    response = np.zeros((len(t), 3, len(ANGLE_COLUMNS), 3))
    for a, column in enumerate(ANGLE_COLUMNS):
        for order, step in enumerate(FINITE_STEPS):
            arrays = [q.copy(), qd.copy(), qdd.copy()]
            arrays[order][:, column] += step
            response[:, :, a, order] = (
                perfect_tracking_residuals(controller, buffer, t, *arrays) - base
            ) / step
    return response


def bounded_angles(shift):
    """The angle changes (n, a) scaled down to MAX_ANGLE_RMS_DEG RMS and MAX_ANGLE_PEAK_DEG peak:
    each angle as a whole, then both together should the lumbar joint's change (trunk less pelvis)
    exceed them."""

    def scale(change):
        rms, peak = np.sqrt(np.mean(change**2, axis=0)), np.max(np.abs(change), axis=0)
        return np.minimum(
            1.0,
            np.minimum(
                np.radians(MAX_ANGLE_RMS_DEG) / np.maximum(rms, 1e-300),
                np.radians(MAX_ANGLE_PEAK_DEG) / np.maximum(peak, 1e-300),
            ),
        )

    shift = shift * scale(shift)
    return shift * scale(shift[:, 0] - shift[:, 1])


def angle_path_shift(result, buffer, previous=None):
    """Total ANGLE_SEGMENTS angle changes (n, a) over the analysed cycle's phase: `previous`
    (already in the tracked trajectory) plus the harmonics up to MAX_ANGLE_FREQUENCY_HZ whose
    residual response best cancels the run's 20 Hz residual moment while keeping the residual force
    (least squares, weights MOMENT_SCALE_NM and FORCE_SCALE_FRACTION of body weight), bounded
    (bounded_angles)."""
    run, stride = result.run, result.reference.stride_time
    cycle = np.flatnonzero(analysed_cycle(run, stride, result.reference.cycles))
    moment = lowpass_periodic(run.residuals[cycle, 2], 1.0 / result.controller.period)
    phase = run.t[cycle] - run.t[cycle][0]
    rows = np.arange(0, len(cycle), RESPONSE_EVERY)
    samples = np.searchsorted(result.trajectory.t, run.t[cycle[rows]] - 1e-9)
    trajectory = result.trajectory
    response = residual_response(
        result.controller,
        buffer,
        trajectory.t[samples],
        trajectory.q[samples],
        trajectory.qd[samples],
        trajectory.qdd[samples],
    )
    harmonics = np.arange(1, int(MAX_ANGLE_FREQUENCY_HZ * stride) + 1)
    omega = 2.0 * np.pi * harmonics / stride
    angle = omega[None, :] * phase[:, None]
    derivatives = [
        (np.cos(angle), -omega * np.sin(angle), -(omega**2) * np.cos(angle)),
        (np.sin(angle), omega * np.cos(angle), -(omega**2) * np.sin(angle)),
    ]
    skeleton = result.plant_model.skeleton
    force_scale = FORCE_SCALE_FRACTION * float(skeleton.total_mass * -skeleton.gravity[1])
    weights = np.array([1.0 / force_scale, 1.0 / force_scale, 1.0 / MOMENT_SCALE_NM])
    columns, targets = [], np.concatenate([np.zeros(2 * len(rows)), -moment[rows] * weights[2]])
    for a in range(len(ANGLE_COLUMNS)):
        # cos, then sin: the value, velocity and acceleration of each harmonic
        for wave in derivatives:
            change = sum(
                response[:, :, a, order, None] * wave[order][rows, None, :] for order in range(3)
            )
            columns.append(
                (change * weights[None, :, None]).transpose(1, 0, 2).reshape(3 * len(rows), -1)
            )
    matrix = np.concatenate(columns, axis=1)
    waves = np.concatenate([np.cos(angle), np.sin(angle)], axis=1)  # (n, 2h) per angle
    before = (
        np.zeros(matrix.shape[1])
        if previous is None
        else np.concatenate(np.linalg.lstsq(waves, previous, rcond=None)[0].T)
    )
    normal, right = matrix.T @ matrix, matrix.T @ targets
    scale = np.trace(normal) / matrix.shape[1]

    # least squares with the total's size penalised: the best change within the bounds
    def total(penalty):
        change = np.linalg.solve(
            normal + penalty * scale * np.eye(len(before)), right - penalty * scale * before
        )
        return np.column_stack(
            [waves @ c for c in (before + change).reshape(len(ANGLE_COLUMNS), -1)]
        )

    low, high = -8.0, 4.0  # log10 of the penalty relative to the mean curvature
    if not np.allclose(bounded_angles(total(10.0**low)), total(10.0**low)):
        for _ in range(40):
            middle = 0.5 * (low + high)
            within = np.allclose(bounded_angles(total(10.0**middle)), total(10.0**middle))
            low, high = (low, middle) if within else (middle, high)
        low = high
    return bounded_angles(total(10.0**low))


@dataclasses.dataclass(frozen=True, eq=False)
class ReducedResidual:
    result: object  # TrackingResult of the last (adjusted) run
    first: object  # TrackingResult of the first (unadjusted) run
    correction: Correction
    model_file: pathlib.Path
    kinematics_file: pathlib.Path
    history: tuple  # (Correction, mean residuals (Fx, Fy, Mz)) per run


def kinematic_change(reduced):
    """The angle corrections' size per corrected segment angle (RMS and peak [deg], with their
    limits) and the last run's largest segment-angle error against the original (unadjusted)
    reference [deg]."""
    run, original = reduced.result.run, reduced.first.run
    cycle = analysed_cycle(
        run, reduced.result.reference.stride_time, reduced.result.reference.cycles
    )
    shift = reduced.correction.angle_shift
    zero = np.zeros((1, len(ANGLE_SEGMENTS)))
    shift = np.degrees(zero if shift is None else shift)
    error = np.degrees(np.abs(run.q[cycle, ROOT_DOFS:] - original.q_ref[cycle, ROOT_DOFS:]))

    def size(change):
        return {
            "rms_deg": float(np.sqrt(np.mean(change**2))),
            "peak_deg": float(np.max(np.abs(change))),
        }

    return {
        "limits_deg": {"rms": MAX_ANGLE_RMS_DEG, "peak": MAX_ANGLE_PEAK_DEG},
        "max_frequency_hz": MAX_ANGLE_FREQUENCY_HZ,
        "angles": {f"{name}_angle": size(shift[:, a]) for a, name in enumerate(ANGLE_SEGMENTS)},
        "lumbar_joint": size(shift[:, 0] - shift[:, 1]),  # the trunk relative to the pelvis
        "max_abs_error_vs_original_deg": float(error.max()),
    }


def mean_cycle_residuals(result):
    """Mean root residuals (Fx, Fy [N], Mz [N m]) over the analysed cycle of a TrackingResult
    (raw)."""
    cycle = analysed_cycle(result.run, result.reference.stride_time, result.reference.cycles)
    return np.mean(result.run.residuals[cycle], axis=0)


def corrected(correction, mean_residuals, skeleton, subject_mass):
    """The next total Correction from a run's mean residuals on `skeleton` (the model that ran),
    bounded."""
    _, mean_fy, mean_mz = mean_residuals
    g = -float(skeleton.gravity[1])
    trunk_mass = float(skeleton.segment_masses[0])
    mass = correction.mass_change_kg - mean_fy / g
    shift = correction.trunk_com_shift_m - mean_mz / (trunk_mass * g)
    limit = MAX_MASS_FRACTION * subject_mass
    return dataclasses.replace(
        correction,
        mass_change_kg=float(np.clip(mass, -limit, limit)),
        trunk_com_shift_m=float(np.clip(shift, -MAX_COM_SHIFT_M, MAX_COM_SHIFT_M)),
    )


def reduce_residuals(
    reference,
    *,
    out_dir,
    iterations=ITERATIONS,
    model_params=None,
    kinematics=True,
    patient=None,
    **track_options,
):
    """Track, correct mass and trunk COM from the mean residuals, re-track on the adjusted model
    `iterations` times; the adjusted model is written to out_dir/<reference stem>_rra_model.yaml.
    model_params: the starting skeleton file (None: the plant file's, else the default);
    kinematics: correct the root path and the trunk and pelvis angles too (else mass and trunk
    centre of mass only). The reduction adjusts the subject's model to the subject's data, so its
    runs are the subject's own; with `patient` (a profile), the last run is the patient's on the
    adjusted model and kinematics (a patient who cannot follow the reference would otherwise
    teach the model its deficit)."""
    from fes_gait.control.residual_parts import floor_height_shift
    from fes_gait.control.tracking import prepare_tracking, track
    from fes_gait.model.session import GroundReactionBuffer

    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    model_file = out_dir / f"{pathlib.Path(reference).stem}_rra_model.yaml"
    first = result = track(reference, subject_model=model_params, **track_options)
    source = model_params or result.options.plant.model_params or DEFAULT_MODEL_FILE
    subject_mass = float(result.plant_model.skeleton.total_mass)
    length_factor = float(result.plant_model.skeleton.total_height) / float(
        yaml.safe_load(pathlib.Path(source).read_text())["subject"]["total_height"]
    )
    correction = Correction()
    history = [(correction, mean_cycle_residuals(result))]
    start = (first.reference.cycles - 1) * first.reference.stride_time

    def track_adjusted(correction, **patient_option):
        return track(
            reference,
            subject_model=model_file,
            trajectory_correction=lambda trajectory: shifted_trajectory(
                trajectory, correction, first.reference.stride_time, start
            ),
            **track_options,
            **patient_option,
        )

    # the measured ground reactions, for the floor height and the angles' residual response
    buffer = GroundReactionBuffer()
    if kinematics:
        buffer.add_stream(
            prepare_tracking(reference, subject_model=model_params, **track_options).stream
        )
        height = np.clip(
            floor_height_shift(first, buffer), *(np.array([-1, 1]) * MAX_ROOT_HEIGHT_SHIFT_M)
        )
        correction = Correction(root_height_shift_m=float(height))
    for _ in range(iterations):
        correction = corrected(
            correction, history[-1][1], result.plant_model.skeleton, subject_mass
        )
        if kinematics:
            shift, phase = root_path_shift(result, correction.root_shift)
            correction = dataclasses.replace(
                correction,
                root_shift=shift,
                root_phase=phase,
                angle_shift=angle_path_shift(result, buffer, correction.angle_shift),
            )
        write_adjusted_model(model_file, source, subject_mass, correction, length_factor)
        result = track_adjusted(correction)
        history.append((correction, mean_cycle_residuals(result)))
    if patient is not None:
        result = track_adjusted(correction, patient=patient)
    kinematics_file = write_kinematics(
        out_dir / f"{pathlib.Path(reference).stem}_rra_kinematics.csv", result.trajectory
    )
    return ReducedResidual(result, first, correction, model_file, kinematics_file, tuple(history))
