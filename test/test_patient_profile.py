"""Patient profiles (config/patients/*.yaml): every shipped one loads, bad files name file and
field."""

import math

import numpy as np
import pytest
import yaml

from fes_gait.model.joints import JOINTS
from fes_gait.model.muscles import load_muscle_model
from fes_gait.patient import PatientFileError, load_patient, shipped_patients

NAMES = load_muscle_model().names
REQUIRED_PROFILES = ("healthy", "drop_foot_right", "sci_complete_t12", "sci_incomplete")


def test_the_issue_profiles_are_shipped():
    assert set(REQUIRED_PROFILES) <= set(shipped_patients())


@pytest.mark.parametrize("name", REQUIRED_PROFILES)
def test_shipped_profile_loads_with_sources_and_assumptions(name):
    profile = load_patient(name, NAMES)
    assert profile.name == name
    assert profile.sources, "every profile names its sources"
    assert profile.assumptions, "every profile names its assumptions"
    assert all(f > 0 for f in profile.strength.values())


def test_healthy_limits_nothing():
    profile = load_patient("healthy", NAMES)
    assert not profile.has_limits
    assert not profile.spasticity and not profile.stimulable


def test_drop_foot_weak_right_dorsiflexion_only():
    profile = load_patient("drop_foot_right", NAMES)
    lower, upper = profile.capacity_Nm(75.0)
    ankle, left_ankle = JOINTS.index("r_ankle"), JOINTS.index("l_ankle")
    assert upper[ankle] < 0.05 * 75.0  # dorsiflexion: below 0.05 N m/kg (healthy about 0.5)
    assert math.isinf(upper[left_ankle]) and math.isinf(lower[left_ankle])
    assert "r_tibialis_anterior" in profile.stimulable
    assert {"r_soleus", "r_gastrocnemius_medial"} <= set(profile.spasticity)


def test_sci_complete_no_voluntary_moment_below_the_hips():
    profile = load_patient("sci_complete_t12", NAMES)
    lower, upper = profile.capacity_Nm(70.0)
    for joint in ("r_knee", "l_knee", "r_ankle", "l_ankle", "r_toe", "l_toe"):
        j = JOINTS.index(joint)
        assert lower[j] == 0.0 and upper[j] == 0.0
    assert 0 < profile.support_pct_bw <= 100


def _write(tmp_path, data):
    path = tmp_path / "patient.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


BASE = {"name": "x", "description": "test"}


@pytest.mark.parametrize(
    "data, field",
    [
        ({**BASE, "strength": {"r_nonexistent": 0.5}}, "strength.r_nonexistent"),
        ({**BASE, "strength": {"r_soleus": -1.0}}, "strength.r_soleus"),
        (
            {**BASE, "voluntary_capacity_Nm_per_kg": {"r_elbow": {"flexion": 1.0}}},
            "voluntary_capacity_Nm_per_kg.r_elbow",
        ),
        (
            {**BASE, "voluntary_capacity_Nm_per_kg": {"r_knee": {"flexion": "weak"}}},
            "voluntary_capacity_Nm_per_kg.r_knee.flexion",
        ),
        (
            {**BASE, "voluntary_capacity_Nm_per_kg": {"r_knee": {"bending": 1.0}}},
            "voluntary_capacity_Nm_per_kg.r_knee",
        ),
        ({**BASE, "spasticity": {"r_soleus": {"tonic": 2.0}}}, "spasticity.r_soleus.tonic"),
        ({**BASE, "stimulable": ["r_soleus", "brain"]}, "stimulable[1]"),
        ({**BASE, "support_pct_bw": float("nan")}, "support_pct_bw"),
        ({**BASE, "voluntary_drive": {"r_soleus": 1.5}}, "voluntary_drive.r_soleus"),
        ({**BASE, "walker": True}, "walker"),
        ({"description": "no name"}, "name"),
    ],
)
def test_bad_profile_names_file_and_field(tmp_path, data, field):
    path = _write(tmp_path, data)
    with pytest.raises(PatientFileError) as error:
        load_patient(path, NAMES)
    assert str(path) in str(error.value) and f"'{field}'" in str(error.value)


def test_missing_profile_names_the_shipped_ones():
    with pytest.raises(PatientFileError, match="drop_foot_right"):
        load_patient("no_such_patient", NAMES)


def test_capacity_and_null_support(tmp_path):
    path = _write(
        tmp_path,
        {
            **BASE,
            "voluntary_capacity_Nm_per_kg": {"r_knee": {"flexion": 0.5, "extension": None}},
            "support_pct_bw": None,
        },
    )
    profile = load_patient(path, NAMES)
    lower, upper = profile.capacity_Nm(80.0)
    knee = JOINTS.index("r_knee")
    assert upper[knee] == pytest.approx(40.0) and lower[knee] == -np.inf
    assert math.isinf(profile.support_pct_bw) and profile.has_limits


def test_orthosis_joint_elements(tmp_path):
    path = _write(
        tmp_path,
        {
            **BASE,
            "orthosis": {
                "device": "knee-ankle-foot orthosis, right",
                "joints": {
                    "r_knee": {"min_deg": 0.0, "max_deg": 0.0},
                    "r_ankle": {"min_deg": -10.0, "stiffness_Nm_per_deg": 0.5},
                },
            },
        },
    )
    orthosis = load_patient(path, NAMES).orthosis
    knee, ankle = JOINTS.index("r_knee"), JOINTS.index("r_ankle")
    assert orthosis.lower[knee] == orthosis.upper[knee] == 0.0
    assert orthosis.lower[ankle] == pytest.approx(math.radians(-10.0))
    assert math.isinf(orthosis.upper[ankle]) and math.isinf(orthosis.lower[JOINTS.index("l_knee")])
    assert orthosis.stiffness[ankle] == pytest.approx(0.5 * 180.0 / math.pi)
    assert orthosis.stop_stiffness == pytest.approx(20.0 * 180.0 / math.pi)  # the default
    assert orthosis.joints == ("r_knee", "r_ankle")
    assert load_patient(path, NAMES).has_limits


@pytest.mark.parametrize(
    "orthosis, field",
    [
        ({"joints": {"r_knee": {"min_deg": 0.0}}}, "orthosis.device"),
        ({"device": "x", "joints": {"r_elbow": {"min_deg": 0.0}}}, "orthosis.joints.r_elbow"),
        ({"device": "x", "joints": {"r_knee": {"lock": True}}}, "orthosis.joints.r_knee"),
        (
            {"device": "x", "joints": {"r_knee": {"min_deg": 10.0, "max_deg": 0.0}}},
            "orthosis.joints.r_knee",
        ),
        (
            {"device": "x", "joints": {"r_knee": {"stiffness_Nm_per_deg": -1.0}}},
            "orthosis.joints.r_knee.stiffness_Nm_per_deg",
        ),
        ({"device": "x", "joints": {}}, "orthosis.joints"),
        ({"device": "x", "joints": {"r_knee": {}}, "brace": 1}, "orthosis"),
    ],
)
def test_bad_orthosis_names_file_and_field(tmp_path, orthosis, field):
    path = _write(tmp_path, {**BASE, "orthosis": orthosis})
    with pytest.raises(PatientFileError) as error:
        load_patient(path, NAMES)
    assert str(path) in str(error.value) and f"'{field}'" in str(error.value)
