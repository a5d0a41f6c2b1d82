"""The chapter-5 pipeline: cycle cutting, both legs, segment angles, derivatives, repetition."""

import dataclasses

import numpy as np
import pytest

from fes_gait.model.joints import JOINT_INDEX, SEGMENT_INDEX, joint_angles, segment_angles
from fes_gait.reference import (
    ReferenceDataError,
    build_reference,
    load_reference,
    read_gait_data,
    sample_at,
)
from fes_gait.reference.events import STANCE_RAMP, TOE_RETURN, heel_strikes
from fes_gait.reference.events import assign_to_feet
from fes_gait.reference.gait_data import GroundReaction
from fes_gait.reference.periodic import THESIS_FILTER_TAU, blend_seam, fit_cycle
from fes_gait.reference.readers import with_companion_files
from test_readers import ID, IK, cga_gcd_text


@pytest.fixture(scope="module")
def subject01():
    return load_reference(IK)  # finds subject01_walk1_grf.mot beside it


@pytest.fixture(scope="module")
def subject01_data():
    return with_companion_files(read_gait_data(IK))


def thesis_filter_magnitude(frequency_hz):
    """|H(j w)| of the thesis's 1 / (0.0004 s^2 + 0.04 s + 1), straight from the polynomial."""
    s = 2j * np.pi * frequency_hz
    return abs(1.0 / np.polyval([0.0004, 0.04, 1.0], s))


def write_cycle_csv(tmp_path, joints, stride_time, samples=50, extra="", pelvis=None):
    """A cycle_pct CSV (0..100 % inclusive) of joint angle functions of phase (radians)."""
    phase = np.linspace(0.0, 1.0, samples + 1)
    pelvis = pelvis if pelvis is not None else (lambda p: 0.05 * np.sin(2 * np.pi * p))
    names = ["pelvis_rad"] + [f"{name}_rad" for name in joints]
    rows = [",".join(["cycle_pct"] + names)]
    for p in phase:
        rows.append(
            ",".join(
                f"{value:.17g}" for value in [100 * p, pelvis(p)] + [f(p) for f in joints.values()]
            )
        )
    path = tmp_path / "cycle.csv"
    path.write_text(
        f"# stride_time_s: {stride_time}\n# stride_length_m: 1.3\n{extra}" + "\n".join(rows) + "\n"
    )
    return path


LEG = {
    "hip": lambda p: 0.4 * np.cos(2 * np.pi * p) + 0.1 * np.sin(4 * np.pi * p),
    "knee": lambda p: 0.5 - 0.45 * np.cos(2 * np.pi * p + 0.3),
    "ankle": lambda p: 0.15 * np.sin(2 * np.pi * p) - 0.05 * np.cos(6 * np.pi * p),
}


def both_legs():
    joints = {f"r_{name}": f for name, f in LEG.items()}
    joints.update({f"l_{name}": (lambda f: lambda p: f(p + 0.5))(f) for name, f in LEG.items()})
    joints["lumbar"] = lambda p: 0.2 + 0.03 * np.cos(4 * np.pi * p)
    return joints


# --- subject01 (OpenSim IK + GRF) ------------------------------------------------------------


def test_subject01_heel_strikes_stride_and_mass(subject01, subject01_data):
    right = next(r for r in subject01_data.ground_reactions if r.name == "ground")
    np.testing.assert_allclose(
        heel_strikes(right.base, right.vertical, 20.0), [0.618, 1.853, 3.078], atol=0.003
    )
    assert subject01.stride_time == pytest.approx(1.853 - 0.618, abs=0.003)
    assert subject01.mass == pytest.approx(72.6, abs=0.5)  # 5.3.1: mean total vertical force / g
    assert subject01.cycles == 3 and subject01.rate_hz == 1000.0
    assert subject01.segment_angles.shape == (len(subject01.t), 10)
    assert subject01.joint_angles.shape == (len(subject01.t), 9)
    assert subject01.pelvis_motion == "measured"
    assert any("treadmill" in note for note in subject01.assumptions)


def test_subject01_reference_follows_the_measured_angles(subject01, subject01_data):
    """Mid-cycle (away from the blended seam) the reference is the IK data, resampled."""
    kinematics = subject01_data.kinematics
    start = 0.6182
    for joint in ("r_hip", "r_knee", "r_ankle", "l_hip", "l_knee", "lumbar"):
        for offset in (0.2, 0.5, 0.9):
            measured = np.interp(start + offset, kinematics.base, kinematics.values[joint])
            ours = sample_at(subject01, offset).joint_angles[JOINT_INDEX[joint]]
            assert ours == pytest.approx(measured, abs=np.radians(0.3)), (joint, offset)
    pelvis = sample_at(subject01, 0.5).segment_angles[SEGMENT_INDEX["pelvis"]]
    assert pelvis == pytest.approx(
        np.interp(start + 0.5, kinematics.base, kinematics.values["pelvis"]), abs=1e-3
    )


def test_subject01_ground_reactions_go_to_the_correct_foot(subject01, subject01_data):
    """The unprefixed plate is the right foot (the 100 N rule finds it); and physically the
    right thigh swings back while the right foot alone carries load."""
    loaded_right = subject01.ground_reactions["right"].force[:, 1] > 100.0
    loaded_left = subject01.ground_reactions["left"].force[:, 1] > 100.0
    by_name = {r.name: r for r in subject01_data.ground_reactions}
    start = 0.6182
    for side, name in (("right", "ground"), ("left", "l_ground")):
        for t in (0.1, 0.4, 0.8, 1.1):
            measured = np.interp(start + t, by_name[name].base, by_name[name].vertical)
            assert sample_at(subject01, t).ground_reactions[side].force[1] == pytest.approx(
                measured, abs=2.0
            )
    thigh_velocity = subject01.segment_velocities[
        :, [SEGMENT_INDEX["r_thigh"], SEGMENT_INDEX["l_thigh"]]
    ]
    single_right = loaded_right & ~loaded_left
    single_left = loaded_left & ~loaded_right
    # The stance thigh swings back (clockwise, negative) while the other swings forward.
    assert (
        np.mean(thigh_velocity[single_right, 0]) < 0.0 < np.mean(thigh_velocity[single_right, 1])
    )
    assert np.mean(thigh_velocity[single_left, 1]) < 0.0 < np.mean(thigh_velocity[single_left, 0])


def test_hundred_newton_rule_puts_an_unlabelled_plate_under_the_leading_foot(subject01_data):
    """Both subject01 channels with their side erased: every contact whose onset is seen goes
    back to its own foot (the left contact in progress at 0.4 s goes to neither)."""
    erased = dataclasses.replace(
        subject01_data,
        ground_reactions=tuple(
            GroundReaction.build(r.name, None, r.base, r.force, r.moment_z, r.cop_x)
            for r in subject01_data.ground_reactions
        ),
    )
    feet = assign_to_feet(erased.ground_reactions, erased.kinematics, erased.source)
    assert [r.name for r in feet["right"]] == ["ground->right"]
    assert [r.name for r in feet["left"]] == ["l_ground->left"]
    kept = feet["left"][0].vertical
    original = next(r for r in subject01_data.ground_reactions if r.name == "l_ground").vertical
    within = (1.2 <= feet["left"][0].base) & (feet["left"][0].base <= erased.kinematics.base[-1])
    np.testing.assert_array_equal(
        kept[within & (original > 20.0)], original[within & (original > 20.0)]
    )


def test_subject01_events(subject01):
    stride = subject01.stride_time
    assert subject01.events.left_heel_strike == pytest.approx(
        (1.2452 - 0.6182) / stride, abs=0.003
    )
    assert subject01.events.right_toe_off == pytest.approx((1.4083 - 0.6182) / stride, abs=0.003)
    assert 0.05 < subject01.events.left_toe_off < 0.25


def test_subject01_pelvis_translation_and_belt_speed(subject01, subject01_data):
    kinematics = subject01_data.kinematics
    start = 0.6182
    for t in (0.3, 0.6, 0.9):
        x, y = sample_at(subject01, t).pelvis_position
        assert x == pytest.approx(
            np.interp(start + t, kinematics.base, kinematics.values["pelvis_x"]), abs=1e-3
        )
        assert y == pytest.approx(
            np.interp(start + t, kinematics.base, kinematics.values["pelvis_y"]), abs=1e-3
        )
    moving = build_reference(subject01_data, belt_speed=1.2)
    np.testing.assert_allclose(
        moving.pelvis_position[:, 0] - subject01.pelvis_position[:, 0],
        1.2 * subject01.t,
        atol=1e-12,
    )
    np.testing.assert_allclose(
        moving.pelvis_velocity[:, 0] - subject01.pelvis_velocity[:, 0], 1.2, atol=1e-12
    )
    np.testing.assert_allclose(
        moving.ground_reactions["right"].cop_x - subject01.ground_reactions["right"].cop_x,
        1.2 * subject01.t,
        atol=1e-12,
    )


def test_moments_not_covering_the_cycle_are_dropped_with_a_note():
    reference = load_reference(IK, moments_path=ID)
    assert reference.joint_moments is None
    assert any("joint moments cover" in note for note in reference.assumptions)


def test_leg_right_mirrors_the_left_leg_and_foot(subject01_data):
    reference = build_reference(subject01_data, leg="right", cycles=2)
    t = np.arange(0.0, reference.stride_time, 0.01)
    now, later = sample_at(reference, t), sample_at(reference, t + 0.5 * reference.stride_time)
    np.testing.assert_allclose(
        now.joint_angles[:, JOINT_INDEX["l_knee"]],
        later.joint_angles[:, JOINT_INDEX["r_knee"]],
        atol=1e-3,
    )
    np.testing.assert_allclose(
        now.ground_reactions["left"].force, later.ground_reactions["right"].force, atol=15.0
    )
    assert any("left leg = right leg" in note for note in reference.assumptions)


def test_leg_left_keeps_phase_zero_at_a_right_heel_strike(subject01_data):
    reference = build_reference(subject01_data, leg="left", cycles=2)
    assert reference.stride_time == pytest.approx(2.4588 - 1.2452, abs=0.003)
    # The right leg is the left one half a cycle later, so at phase 0 the right hip is the
    # left hip at the left cycle's middle: near its maximum flexion (a heel strike).
    right_hip = reference.joint_angles[:, JOINT_INDEX["r_hip"]]
    first_cycle = reference.cycle_index == 0
    peak_phase = reference.phase[first_cycle][np.argmax(right_hip[first_cycle])]
    assert min(peak_phase, 1.0 - peak_phase) < 0.15


# --- GCD -------------------------------------------------------------------------------------


def test_gcd_loads_with_duration_from_cadence(vicon_gcd):
    reference = load_reference(vicon_gcd, cycles=3, rate_hz=1000.0)
    stride = 1.0 / 0.851
    assert reference.stride_time == pytest.approx(stride)
    assert len(reference.t) == int(np.ceil(3 * stride * 1000.0))
    assert reference.t[-1] < 3 * stride <= reference.t[-1] + 1e-3
    assert reference.height == 1.70 and reference.mass is None and reference.joint_moments is None
    assert reference.pelvis_motion == "assumed"
    np.testing.assert_allclose(
        reference.pelvis_velocity, [[1.388074 * 0.851, 0.0]] * len(reference.t), rtol=1e-9
    )
    np.testing.assert_array_equal(reference.pelvis_acceleration, 0.0)


def test_gcd_left_leg_is_the_right_half_a_cycle_later(vicon_gcd):
    reference = load_reference(
        vicon_gcd, stride_time=1.0, rate_hz=1000.0, cycles=2
    )  # 500 samples per half
    for joint in (
        "hip",
        "knee",
        "ankle",
    ):  # the flat toe follows the absolute foot angle: not symmetric
        right = reference.joint_angles[:, JOINT_INDEX[f"r_{joint}"]]
        left = reference.joint_angles[:, JOINT_INDEX[f"l_{joint}"]]
        np.testing.assert_allclose(left[:1500], right[500:2000], atol=1e-12)
    # Phase 0 of the left leg is row 26 (50 %) of the file: HipFlexExt -7.752 deg, untouched by the
    # blend.
    assert reference.joint_angles[0, JOINT_INDEX["l_hip"]] == pytest.approx(
        np.radians(-7.752), abs=1e-9
    )
    assert (
        reference.events.left_heel_strike == 0.5
        and reference.events.right_toe_off == pytest.approx(0.65481)
    )
    assert reference.events.left_toe_off == pytest.approx(0.15481)


def test_gcd_body_follows_pelvis(vicon_gcd):
    reference = load_reference(vicon_gcd, stride_time=1.0)
    angles = reference.segment_angles
    np.testing.assert_array_equal(
        angles[:, SEGMENT_INDEX["body"]], angles[:, SEGMENT_INDEX["pelvis"]]
    )
    # Pelvis segment angle = -PelvicTilt (thesis 5.3.2), at mid-cycle away from the seam.
    middle = 500  # phase 0.5 exactly
    assert angles[middle, SEGMENT_INDEX["pelvis"]] == pytest.approx(-np.radians(10.858), abs=1e-9)


def test_gcd_moments_scaled_by_a_given_mass(vicon_gcd):
    reference = load_reference(vicon_gcd, mass=72.6, stride_time=1.0, cycles=1)
    hip = reference.joint_moments[:, JOINT_INDEX["r_hip"]]
    assert hip[0] == pytest.approx(-0.491 * 72.6)
    np.testing.assert_allclose(
        reference.joint_moments[:500, JOINT_INDEX["l_knee"]],
        reference.joint_moments[500:1000, JOINT_INDEX["r_knee"]],
        atol=1e-12,
    )
    assert np.isnan(reference.joint_moments[:, JOINT_INDEX["lumbar"]]).all()
    assert reference.joint_moment_sd[0, JOINT_INDEX["r_hip"]] == pytest.approx(0.098 * 72.6)


def test_cga_gcd_ground_reactions_mass_and_feet(tmp_path):
    text, curves = cga_gcd_text()
    path = tmp_path / "cga.gcd"
    path.write_text(text, newline="")
    reference = load_reference(path, stride_time=1.0, rate_hz=1000.0, cycles=1)
    phase = np.linspace(0.0, 1.0, 51)
    vertical = np.where(phase < 0.6, 700.0 * np.sin(np.pi * phase / 0.6) ** 2, 0.0)
    expected_mass = 2.0 * np.mean(vertical[:50]) / 9.81  # thesis: sum(GR_z) * 2 / (9.81 * frames)
    assert reference.mass == pytest.approx(expected_mass, rel=2e-3)
    right, left = reference.ground_reactions["right"], reference.ground_reactions["left"]
    np.testing.assert_allclose(left.force[:500], right.force[500:1000], atol=1e-9)
    assert right.force[300, 1] == pytest.approx(700.0, rel=1e-3)  # peak at 30 % of the cycle
    assert right.moment_point == "ankle" and right.cop_x is None
    # Ankle moment of the ground reaction = +DorsiPlanFlexMoment x mass (5.3.1): peak 1.2 N m/kg at
    # 50 %.
    assert right.moment_z[500] == pytest.approx(1.2 * expected_mass, rel=3e-3)


# --- the transformations themselves ------------------------------------------------------------


def test_segment_angles_round_trip_to_joint_angles():
    rng = np.random.default_rng(4)
    joints, pelvis = rng.uniform(-1.5, 1.5, (1000, 9)), rng.uniform(-0.5, 0.5, 1000)
    np.testing.assert_allclose(
        joint_angles(segment_angles(pelvis, joints)), joints, atol=1e-12, rtol=0
    )


def test_pipeline_reproduces_band_limited_joint_angles_exactly(tmp_path):
    """Reader -> cycle -> segments -> 1 kHz -> joints: exact for band-limited cycles."""
    joints = both_legs()
    path = write_cycle_csv(tmp_path, joints, stride_time=1.0)
    reference = load_reference(path, cycles=2, rate_hz=1000.0, filter_tau=0.0, blend=False)
    for name, f in joints.items():
        np.testing.assert_allclose(
            reference.joint_angles[:, JOINT_INDEX[name]], f(reference.phase), atol=1e-12
        )
    np.testing.assert_allclose(
        reference.segment_angles[:, SEGMENT_INDEX["pelvis"]],
        0.05 * np.sin(2 * np.pi * reference.phase),
        atol=1e-12,
    )


@pytest.mark.parametrize("frequency", [1.0, 2.0, 3.0])
@pytest.mark.parametrize("rate", [60, 120])
def test_sinusoid_derivatives_within_the_filter_error(frequency, rate):
    """Velocity = exact x |H|, acceleration = exact x |H|^2, zero phase (periodic.py)."""
    period = 1.0
    phase = np.arange(rate) / rate
    cycle = fit_cycle(np.sin(2 * np.pi * frequency * phase)[:, None], period)
    dense = np.linspace(0.0, 1.0, 997, endpoint=False)
    angle, velocity, acceleration = cycle.evaluate(dense, orders=(0, 1, 2), tau=THESIS_FILTER_TAU)
    omega = 2 * np.pi * frequency
    gain = thesis_filter_magnitude(frequency)
    np.testing.assert_allclose(angle[:, 0], np.sin(omega * dense), atol=1e-12)
    np.testing.assert_allclose(
        velocity[:, 0], gain * omega * np.cos(omega * dense), atol=1e-9 * omega
    )
    np.testing.assert_allclose(
        acceleration[:, 0], -(gain**2) * omega**2 * np.sin(omega * dense), atol=1e-9 * omega**2
    )
    documented = {1.0: (0.0155, 0.0309), 2.0: (0.0594, 0.115), 3.0: (0.124, 0.233)}[frequency]
    assert 1.0 - gain == pytest.approx(documented[0], abs=6e-4)
    assert 1.0 - gain**2 == pytest.approx(documented[1], abs=6e-4)
    _, exact_velocity, exact_acceleration = cycle.evaluate(dense, orders=(0, 1, 2), tau=0.0)
    np.testing.assert_allclose(
        exact_velocity[:, 0], omega * np.cos(omega * dense), atol=1e-9 * omega
    )
    np.testing.assert_allclose(
        exact_acceleration[:, 0], -(omega**2) * np.sin(omega * dense), atol=1e-9 * omega**2
    )


def test_sinusoid_through_the_whole_pipeline(tmp_path):
    """A 2 Hz knee wave in a 1 s cycle at 60 samples: the 1 kHz reference obeys the error model."""
    joints = {
        "r_hip": lambda p: 0 * p,
        "r_knee": lambda p: 0.5 * np.sin(4 * np.pi * p),
        "r_ankle": lambda p: 0 * p,
    }
    path = write_cycle_csv(tmp_path, joints, stride_time=1.0, samples=60)
    reference = load_reference(path, cycles=1, rate_hz=1000.0, blend=False)
    omega, gain = 4 * np.pi, thesis_filter_magnitude(2.0)
    shank = SEGMENT_INDEX["r_shank"]  # shank = thigh - knee, thigh = pelvis + hip
    pelvis_velocity = (
        0.05 * 2 * np.pi * np.cos(2 * np.pi * reference.t) * thesis_filter_magnitude(1.0)
    )
    expected = pelvis_velocity - gain * 0.5 * omega * np.cos(omega * reference.t)
    np.testing.assert_allclose(reference.segment_velocities[:, shank], expected, atol=1e-9)


def test_seam_blend_is_the_thesis_snippet():
    """interp1([1:4 9:12], [T(n-5:n-2); T(3:6)], 1:12, 'spline') replaces T(n-1:n) and T(1:2)."""
    rng = np.random.default_rng(1)
    samples = rng.normal(size=(50, 3))
    blended = blend_seam(samples)
    from scipy.interpolate import CubicSpline

    support = np.r_[samples[44:48], samples[2:6]]
    spline = CubicSpline(np.r_[1:5, 9:13], support, axis=0)
    np.testing.assert_allclose(blended[[48, 49, 0, 1]], spline(np.arange(5, 9)), atol=1e-12)
    np.testing.assert_array_equal(blended[2:48], samples[2:48])


def _seam_and_inside_jumps(reference):
    """Largest sample-to-sample acceleration change within 3 % of the seam, and elsewhere."""
    jumps = np.abs(np.diff(reference.segment_accelerations, axis=0))
    phase = reference.phase[1:]
    near = np.minimum(phase, 1.0 - phase) < 0.03
    return jumps[near].max(), jumps[~near].max()


@pytest.mark.parametrize("tau", [THESIS_FILTER_TAU, 0.0])
@pytest.mark.parametrize("leg, cycle", [("both", 0), ("both", 1), ("right", 0), ("left", 0)])
def test_no_acceleration_jump_at_the_seam_of_repeated_cycles(subject01_data, tau, leg, cycle):
    reference = build_reference(subject01_data, cycles=3, filter_tau=tau, leg=leg, cycle=cycle)
    seam, inside = _seam_and_inside_jumps(reference)
    assert seam <= inside


def test_without_the_blend_the_seam_transient_shows(subject01_data):
    """The control for the test above: the end-start mismatch rings (7.5.2) when not blended."""
    _, blended_inside = _seam_and_inside_jumps(
        build_reference(subject01_data, cycles=3, filter_tau=0.0)
    )
    raw_seam, _ = _seam_and_inside_jumps(
        build_reference(subject01_data, cycles=3, filter_tau=0.0, blend=False)
    )
    assert raw_seam > 2.0 * blended_inside


@pytest.mark.parametrize("tau", [THESIS_FILTER_TAU, 0.0])
def test_no_acceleration_jump_at_the_gcd_seam(vicon_gcd, tau):
    seam, inside = _seam_and_inside_jumps(load_reference(vicon_gcd, cycles=3, filter_tau=tau))
    assert seam <= inside


# --- sample_at and options ---------------------------------------------------------------------


def test_sample_at_interpolates_every_channel(subject01):
    reference = subject01
    exact = sample_at(reference, reference.t[123])
    np.testing.assert_array_equal(exact.segment_angles, reference.segment_angles[123])
    middle = sample_at(reference, 0.5 * (reference.t[10] + reference.t[11]))
    np.testing.assert_allclose(
        middle.segment_velocities,
        0.5 * (reference.segment_velocities[10] + reference.segment_velocities[11]),
    )
    np.testing.assert_allclose(
        middle.ground_reactions["left"].force,
        0.5
        * (
            reference.ground_reactions["left"].force[10]
            + reference.ground_reactions["left"].force[11]
        ),
    )
    assert middle.phase == pytest.approx(
        0.5 * (reference.t[10] + reference.t[11]) / reference.stride_time
    )
    many = sample_at(reference, np.array([0.0, 1.0, reference.t[-1]]))
    assert many.segment_angles.shape == (3, 10) and list(many.cycle_index) == [0, 0, 2]
    with pytest.raises(ValueError, match="outside"):
        sample_at(reference, reference.t[-1] + 0.01)


def test_reference_arrays_are_read_only(subject01):
    with pytest.raises(ValueError):
        subject01.segment_angles[0, 0] = 1.0


@pytest.mark.parametrize(
    "options, message",
    [
        ({"cycles": 0}, "cycles"),
        ({"rate_hz": -1.0}, "rate_hz"),
        ({"leg": "middle"}, "leg"),
        ({"cycle": 5}, "no complete cycle number 5"),
        ({"stride_time": 1.0}, "stride_time"),
    ],
)
def test_bad_options(subject01_data, options, message):
    with pytest.raises((ValueError, ReferenceDataError), match=message):
        build_reference(subject01_data, **options)


def test_gcd_without_cadence_names_the_label(tmp_path):
    text, _ = cga_gcd_text(cadence_line="!Comment\n 1\n")
    text = text.replace("!Stride_Time\r\n 1.10\r\n", "")
    path = tmp_path / "nocadence.gcd"
    path.write_text(text, newline="")
    with pytest.raises(ReferenceDataError, match=r"nocadence.gcd, label !Cadence: no stride time"):
        load_reference(path)


def test_missing_knee_names_the_gcd_label(tmp_path):
    text, _ = cga_gcd_text()
    path = tmp_path / "noknee.gcd"
    path.write_text(text.replace("!KneeFlexExt 51", "!KneeSomething 51"), newline="")
    with pytest.raises(
        ReferenceDataError, match=r"noknee.gcd, !KneeFlexExt: no right-leg joint angles"
    ):
        load_reference(path)


def test_too_coarse_a_cycle_is_refused(tmp_path):
    path = write_cycle_csv(
        tmp_path, {f"r_{name}": f for name, f in LEG.items()}, stride_time=1.0, samples=8
    )
    with pytest.raises(ReferenceDataError, match="cycle.csv: 8 samples per cycle"):
        load_reference(path)


def test_ik_without_ground_reactions_cannot_find_heel_strikes(tmp_path):
    lonely = tmp_path / "walk_ik.mot"
    lonely.write_bytes(IK.read_bytes())
    with pytest.raises(ReferenceDataError, match="no right heel strikes"):
        load_reference(lonely)


def test_gcd_toe_lies_flat_while_the_heel_is_up_and_follows_the_foot_in_swing(vicon_gcd):
    """No toe angle in the GCD: toe = foot (thesis 5.2.2) except flat on the floor from heel rise
    to toe off, returning to the foot's line over TOE_RETURN of the cycle
    (pipeline_kinematics.with_flat_toes)."""
    reference = load_reference(vicon_gcd, rate_hz=1000.0, cycles=1)
    events, phase = reference.events, reference.phase
    for side in ("r", "l"):
        foot = reference.segment_angles[:, SEGMENT_INDEX[f"{side}_foot"]]
        toe = reference.segment_angles[:, SEGMENT_INDEX[f"{side}_toe"]]
        strike = getattr(events, f"{'right' if side == 'r' else 'left'}_heel_strike")
        off = getattr(events, f"{'right' if side == 'r' else 'left'}_toe_off")
        since = np.mod(phase - strike, 1.0)
        heel_up = (
            (since > STANCE_RAMP) & (since < np.mod(off - strike, 1.0)) & (foot < np.radians(-5.0))
        )
        assert heel_up.sum() > 50
        assert np.abs(toe[heel_up]).max() < np.radians(
            0.6
        )  # flat, up to the 1 deg corner smoothing
        assert np.degrees(toe[heel_up] - foot[heel_up]).max() > 40.0  # MTP extension at push-off
        swing = (np.mod(phase - off, 1.0) > TOE_RETURN) & (since > np.mod(off - strike, 1.0))
        assert swing.sum() > 100
        np.testing.assert_allclose(toe[swing], foot[swing], atol=1e-3)
    assert any("lies flat on the floor" in note for note in reference.assumptions)
