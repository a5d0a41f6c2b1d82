"""Residual reduction (fes_gait.control.residual_reduction) on subject01 with measured ground
reactions, the shipped defaults (full passive plant, continuous sliding mode).

The rule is checked on a planted error: the subject's trunk 8 % heavier and its centre of mass 3 cm
forward; the correction found on that model, less the one found on the unplanted model, must give
the planted change back (mass within 0.5 kg of -8 % of the trunk, centre of mass within 5 mm of -3
cm).
"""

import numpy as np
import pytest
import yaml

from conftest import SUBJECT01_IK
from fes_gait.control.metrics import tracking_metrics
from fes_gait.control.residual_parts import floor_height_shift
from fes_gait.control.adjusted_model import adjusted_model_data, write_adjusted_model
from fes_gait.control.residual_reduction import (
    ANGLE_COLUMNS,
    MAX_ANGLE_PEAK_DEG,
    MAX_ANGLE_RMS_DEG,
    MAX_COM_SHIFT_M,
    MAX_MASS_FRACTION,
    MAX_ROOT_HEIGHT_SHIFT_M,
    MAX_ROOT_SHIFT_M,
    Correction,
    bounded_angles,
    corrected,
    kinematic_change,
    mean_cycle_residuals,
    perfect_tracking_residuals,
    periodic_double_integral,
    reduce_residuals,
    residual_response,
    shifted_trajectory,
)
from fes_gait.control.tracking import prepare_tracking, track
from fes_gait.model.session import GroundReactionBuffer
from fes_gait.model.params import DEFAULT_MODEL_FILE, load_skeleton_model
from fes_gait.reference.coordinates import CoordinateTrajectory

PLANTED_MASS_FRACTION, PLANTED_COM_SHIFT_M = 0.08, 0.03


def coordinate_trajectory(t, q, qd, qdd):
    return CoordinateTrajectory(
        t=t,
        q=q,
        qd=qd,
        qdd=qdd,
        root_source="pelvis",
        forward_speed=0.0,
        data_speed=None,
        notes=(),
        contact_loads=None,
        adaptation=None,
    )


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    return reduce_residuals(
        SUBJECT01_IK, out_dir=tmp_path_factory.mktemp("rra"), ground="measured"
    )


def test_adjusted_model_file_loads_with_the_corrected_mass_and_trunk_centre_of_mass(tmp_path):
    path = write_adjusted_model(
        tmp_path / "m.yaml", DEFAULT_MODEL_FILE, 72.0, Correction(-2.0, 0.01)
    )
    model, default = load_skeleton_model(path), load_skeleton_model(mass=70.0)
    assert model.total_mass == pytest.approx(70.0)
    np.testing.assert_allclose(model.segment_masses, default.segment_masses, rtol=1e-9)
    np.testing.assert_allclose(model.segment_inertias, default.segment_inertias, rtol=1e-9)
    assert model.segment_coms[0, 0] == pytest.approx(default.segment_coms[0, 0] + 0.01)
    np.testing.assert_allclose(model.segment_coms[1:], default.segment_coms[1:])


def test_the_corrections_are_bounded():
    skeleton = load_skeleton_model(mass=70.0)
    huge = corrected(Correction(), np.array([0.0, 1e5, -1e5]), skeleton, 70.0)
    assert huge.mass_change_kg == pytest.approx(-MAX_MASS_FRACTION * 70.0)
    assert huge.trunk_com_shift_m == pytest.approx(MAX_COM_SHIFT_M)


def test_the_root_path_is_the_periodic_double_integral_and_reaches_every_cycle():
    period, n = 1.2, 600
    phase = np.arange(n) * period / n
    omega = 2.0 * np.pi / period
    acceleration = np.column_stack([3.0 + np.sin(omega * phase), np.cos(2 * omega * phase)])
    shift = periodic_double_integral(acceleration, period)
    np.testing.assert_allclose(shift[:, 0], -np.sin(omega * phase) / omega**2, atol=1e-12)
    np.testing.assert_allclose(
        shift[:, 1], -np.cos(2 * omega * phase) / (2 * omega) ** 2, atol=1e-12
    )

    t = np.arange(3 * n) * period / n
    zeros = np.zeros((3 * n, 12))
    trajectory = coordinate_trajectory(t, zeros, zeros, zeros)
    shifted = shifted_trajectory(
        trajectory, Correction(root_shift=shift, root_phase=phase), period, start=period
    )
    for cycle in range(3):
        rows = slice(cycle * n, (cycle + 1) * n)
        np.testing.assert_allclose(shifted.q[rows, :2], shift, atol=1e-12)
        np.testing.assert_allclose(shifted.qdd[rows, 0], np.sin(omega * phase), atol=1e-9)
        np.testing.assert_allclose(shifted.qd[rows, 0], -np.cos(omega * phase) / omega, atol=1e-9)
    assert MAX_ROOT_SHIFT_M == 0.02


def test_a_root_height_change_alone_lowers_the_root_and_nothing_else():
    trajectory = coordinate_trajectory(
        np.linspace(0.0, 1.0, 11),
        np.ones((11, 12)),
        np.full((11, 12), 2.0),
        np.full((11, 12), 3.0),
    )
    shifted = shifted_trajectory(trajectory, Correction(root_height_shift_m=-0.05), 1.0, 0.0)
    expected = np.ones((11, 12))
    expected[:, 1] -= 0.05
    np.testing.assert_allclose(shifted.q, expected)
    np.testing.assert_array_equal(shifted.qd, trajectory.qd)
    np.testing.assert_array_equal(shifted.qdd, trajectory.qdd)


def test_subject01_loaded_feet_stand_on_the_floor_after_the_root_height_change(reduced):
    buffer = GroundReactionBuffer()
    buffer.add_stream(prepare_tracking(SUBJECT01_IK, ground="measured").stream)
    # before: the measured pelvis height stands the model's loaded feet well above the floor
    # (75 mm measured, docs/residual_reduction.md)
    assert floor_height_shift(reduced.first, buffer) < -0.03
    height = reduced.correction.root_height_shift_m
    assert -MAX_ROOT_HEIGHT_SHIFT_M <= height < -0.03
    assert floor_height_shift(reduced.result, buffer) == pytest.approx(0.0, abs=0.005)


def test_angle_changes_are_scaled_to_their_rms_and_peak_limits():
    phase = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    shift = np.column_stack([np.radians(20.0) * np.sin(phase), np.radians(1.0) * np.sin(phase)])
    bounded = bounded_angles(shift)
    assert np.degrees(np.abs(bounded[:, 0]).max()) == pytest.approx(
        min(MAX_ANGLE_PEAK_DEG, MAX_ANGLE_RMS_DEG * 2**0.5)
    )
    np.testing.assert_allclose(bounded[:, 1], shift[:, 1])  # within both limits: unchanged
    opposite = np.column_stack([np.radians(3.0) * np.sin(phase), -np.radians(3.0) * np.sin(phase)])
    lumbar = bounded_angles(
        opposite
    )  # each within its limits, the lumbar joint (trunk less pelvis) not
    assert np.degrees(np.sqrt(np.mean((lumbar[:, 0] - lumbar[:, 1]) ** 2))) == pytest.approx(
        MAX_ANGLE_RMS_DEG
    )
    np.testing.assert_allclose(lumbar[:, 0], -lumbar[:, 1])
    assert (
        MAX_ANGLE_RMS_DEG <= 3.0 and MAX_ANGLE_PEAK_DEG <= 5.0
    )  # "small": the stated limits


def test_the_angle_response_predicts_the_residual_change_of_a_smooth_angle_path():
    setup = prepare_tracking(SUBJECT01_IK, ground="measured")
    buffer = GroundReactionBuffer()
    buffer.add_stream(setup.stream)
    trajectory, rows = setup.trajectory, np.arange(200, 1200, 10)
    t, q, qd, qdd = (
        trajectory.t[rows],
        trajectory.q[rows],
        trajectory.qd[rows],
        trajectory.qdd[rows],
    )
    response = residual_response(setup.controller, buffer, t, q, qd, qdd)
    change = np.zeros(
        (len(rows), len(ANGLE_COLUMNS), 3)
    )  # angle, velocity, acceleration per corrected angle
    for a, (amplitude_deg, hz) in enumerate(((1.0, 3.0), (0.5, 2.0))):
        w, amplitude = 2.0 * np.pi * hz, np.radians(amplitude_deg)
        change[:, a] = amplitude * np.column_stack(
            [np.sin(w * t), w * np.cos(w * t), -(w**2) * np.sin(w * t)]
        )
    changed = [array.copy() for array in (q, qd, qdd)]
    for order in range(3):
        changed[order][:, list(ANGLE_COLUMNS)] += change[:, :, order]
    actual = perfect_tracking_residuals(
        setup.controller, buffer, t, *changed
    ) - perfect_tracking_residuals(setup.controller, buffer, t, q, qd, qdd)
    predicted = np.einsum("kiao,kao->ki", response, change)
    assert np.abs(actual[:, 2]).max() > 5.0  # the change matters (N m)
    for i in range(
        3
    ):  # first order: the velocity-squared terms stay (5.5 % of the peak in Fx measured)
        assert (
            np.abs(predicted[:, i] - actual[:, i]).max() < 0.1 * np.abs(actual[:, i]).max() + 1e-6
        )


def test_subject01_angle_corrections_stay_within_limits_and_the_residual_moment_falls(reduced):
    shift = reduced.correction.angle_shift
    assert np.degrees(np.sqrt(np.mean(shift**2, axis=0))).max() <= MAX_ANGLE_RMS_DEG + 1e-9
    assert np.degrees(np.abs(shift).max()) <= MAX_ANGLE_PEAK_DEG + 1e-9
    lumbar = shift[:, 0] - shift[:, 1]
    assert np.degrees(np.sqrt(np.mean(lumbar**2))) <= MAX_ANGLE_RMS_DEG + 1e-9
    assert np.degrees(np.abs(lumbar).max()) <= MAX_ANGLE_PEAK_DEG + 1e-9
    assert np.degrees(np.abs(shift).max()) > 0.5  # the correction is made, not left at zero
    # the tracked kinematics differ from the original by the corrections only (the root path aside)
    change = (
        reduced.result.trajectory.q[:, list(ANGLE_COLUMNS)]
        - reduced.first.trajectory.q[:, list(ANGLE_COLUMNS)]
    )
    assert np.degrees(np.abs(change).max()) <= MAX_ANGLE_PEAK_DEG + 1e-6
    others = [c for c in range(2, 12) if c not in ANGLE_COLUMNS]
    np.testing.assert_allclose(
        reduced.result.trajectory.q[:, others], reduced.first.trajectory.q[:, others]
    )
    after = tracking_metrics(reduced.result)
    # measured 44.0 N m (docs/residual_reduction.md) from 99.1 N m; 79.9 N m without the angle
    # corrections
    assert after["residual_peak_moment_Nm"] < 50.0
    summary = kinematic_change(reduced)
    assert summary["max_abs_error_vs_original_deg"] <= MAX_ANGLE_PEAK_DEG + 0.25
    assert summary["lumbar_joint"]["peak_deg"] <= MAX_ANGLE_PEAK_DEG + 1e-9


def test_the_rule_recovers_a_planted_trunk_mass_and_centre_of_mass_error(reduced, tmp_path):
    base = reduced.first
    subject_mass = float(base.plant_model.skeleton.total_mass)
    data = adjusted_model_data(
        yaml.safe_load(DEFAULT_MODEL_FILE.read_text()), subject_mass, Correction()
    )
    trunk = data["segments"]["body"]
    planted_mass = PLANTED_MASS_FRACTION * trunk["mass"]
    trunk["mass"] += planted_mass
    trunk["inertia"] *= 1.0 + PLANTED_MASS_FRACTION
    trunk["com"][0] += PLANTED_COM_SHIFT_M
    data["subject"]["total_mass"] += planted_mass
    planted_file = tmp_path / "planted.yaml"
    planted_file.write_text(yaml.safe_dump(data, sort_keys=False))
    planted = track(SUBJECT01_IK, ground="measured", subject_model=planted_file)

    found_base = corrected(
        Correction(), mean_cycle_residuals(base), base.plant_model.skeleton, subject_mass
    )
    found = corrected(
        Correction(),
        mean_cycle_residuals(planted),
        planted.plant_model.skeleton,
        subject_mass + planted_mass,
    )
    assert found.mass_change_kg - found_base.mass_change_kg == pytest.approx(
        -planted_mass, abs=0.5
    )
    assert found.trunk_com_shift_m - found_base.trunk_com_shift_m == pytest.approx(
        -PLANTED_COM_SHIFT_M, abs=0.005
    )


def test_subject01_residuals_shrink_and_tracking_holds(reduced):
    before, after = tracking_metrics(reduced.first), tracking_metrics(reduced.result)
    mean_before, mean_after = reduced.history[0][1], reduced.history[-1][1]
    assert abs(mean_after[1]) < abs(mean_before[1]) and abs(mean_after[2]) < abs(mean_before[2])
    for key in (
        "residual_peak_force_N",
        "residual_peak_moment_Nm",
        "residual_rms_force_N",
        "residual_rms_moment_Nm",
    ):
        assert after[key] < before[key], key
    weight = (
        reduced.result.plant_model.skeleton.total_mass
        * -reduced.result.plant_model.skeleton.gravity[1]
    )
    assert (
        after["residual_peak_force_N"] < 0.05 * weight
    )  # the 5 % BW (its 30 N m is not met: docs)
    worst = max(
        entry["max_abs_error_deg"]
        for group in ("segment_angles", "joint_angles")
        for entry in after[group].values()
    )
    assert worst < 0.25
    model = load_skeleton_model(reduced.model_file)
    assert model.total_mass == pytest.approx(reduced.result.plant_model.skeleton.total_mass)
    assert reduced.result.controller.skeleton.total_mass == pytest.approx(model.total_mass)


def test_a_patient_runs_on_the_model_the_subject_reduced(tmp_path):
    """The reduction's runs are the subject's own (a patient who cannot follow would teach the
    model its deficit); the patient runs last, on the adjusted model and kinematics."""
    reduced = reduce_residuals(
        SUBJECT01_IK,
        out_dir=tmp_path,
        iterations=1,
        ground="measured",
        cycles=1,
        patient="drop_foot_right",
    )
    assert reduced.first.run.patient is None and len(reduced.history) == 2
    assert reduced.result.run.patient is not None
    subject_mass = reduced.first.plant_model.skeleton.total_mass
    assert reduced.result.plant_model.skeleton.total_mass == pytest.approx(
        subject_mass + reduced.correction.mass_change_kg
    )
    assert reduced.correction.root_height_shift_m != 0.0
