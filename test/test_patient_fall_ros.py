"""A patient who falls ends a ROS run as the library run ends (issue 11): `fes-gait track --ros`
on a patient who cannot stand exits 0, its metrics say when the patient fell and equal the library
loop's (metrics up to the fall), and every node of the graph stops cleanly (the graph's status 0).

The patient: no voluntary moment anywhere and no walker (support cap 0), so the body folds and the
upper body's centre of mass drops below the plant's fall height within the first cycle.
Tolerance: none (lockstep, the library's functions on the same inputs; test_ros_tracking). On the
thesis's moment-analysis plant, as test_fes_graph's runs.
"""

import pytest
import yaml
from conftest import SHARED
from ros_processes import ros_environment
from test_fes_graph import comparable, track

from fes_gait.model.joints import JOINTS

pytestmark = pytest.mark.ros  # starts ROS 2 (test/conftest.py)

VICON = SHARED / "data" / "vicon_normal.gcd"


def limp_patient(folder):
    path = folder / "limp.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "limp",
                "description": "test: no voluntary moment, no support (falls at once)",
                "voluntary_capacity_Nm_per_kg": {
                    joint: {"flexion": 0.0, "extension": 0.0} for joint in JOINTS
                },
                "support_pct_bw": 0.0,
                "stimulable": ["r_tibialis_anterior"],
            }
        )
    )
    return path


def test_a_fall_ends_the_ros_run_as_the_library_run(tmp_path):
    if not VICON.is_file():
        pytest.skip("vicon_normal.gcd (../shared/data) is not present")
    patient = limp_patient(tmp_path)
    library = track(tmp_path, None, patient=patient)
    fall = library["patient"]["fall_time_s"]
    assert fall is not None and 0.0 < fall < library["reference"]["stride_time_s"]
    env = ros_environment(tmp_path / "log")
    ros = track(
        tmp_path, None, "--ros", "--work-dir", str(tmp_path / "ros"), env=env, patient=patient
    )
    logs = (tmp_path / "ros" / "logs").rglob("*")
    assert any(
        "the patient fell at t" in path.read_text(errors="replace")
        for path in logs
        if path.is_file()
    )
    assert ros["patient"]["fall_time_s"] == fall
    assert comparable(ros) == comparable(library)
