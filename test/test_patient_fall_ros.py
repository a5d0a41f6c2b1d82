"""A patient who falls ends a ROS run as the library run ends (issue 11): `fes-gait track --ros`
on a patient who cannot stand exits 0, its metrics say when the patient fell and equal the library
loop's (metrics up to the fall), and every node of the graph stops cleanly (the graph's status 0).

The patient: no voluntary moment anywhere and no walker (support cap 0), so the body folds and the
upper body's centre of mass drops below the plant's fall height within the first cycle.
Tolerance: none (lockstep, the library's functions on the same inputs; test_ros_tracking).
"""

import json
import subprocess
import sys

import pytest
import yaml
from conftest import SHARED
from ros_processes import ros_environment

from fes_gait.model.joints import JOINTS

pytestmark = pytest.mark.ros  # starts ROS 2 (test/conftest.py)

VICON = SHARED / "data" / "vicon_normal.gcd"
TIMING = {"real_time_factor", "wall_time_s"}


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


def track(work, patient, *extra, env=None):
    out = work / f"{'ros' if extra else 'library'}.json"
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "fes_gait.cli",
            "track",
            str(VICON),
            "--cycles",
            "1",
            "--ground",
            "model",
            "--patient",
            str(patient),
            "--metrics",
            str(out),
            *extra,
        ],
        capture_output=True,
        text=True,
        timeout=1500,
        env=env,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    return json.loads(out.read_text()), run.stdout + run.stderr


def comparable(mapping):
    return {
        k: (comparable(v) if isinstance(v, dict) else v)
        for k, v in mapping.items()
        if k not in TIMING
    }


def test_a_fall_ends_the_ros_run_as_the_library_run(tmp_path):
    if not VICON.is_file():
        pytest.skip("vicon_normal.gcd (../shared/data) is not present")
    patient = limp_patient(tmp_path)
    library, _ = track(tmp_path, patient)
    fall = library["patient"]["fall_time_s"]
    assert fall is not None and 0.0 < fall < library["reference"]["stride_time_s"]
    env = ros_environment(tmp_path / "log")
    ros, output = track(tmp_path, patient, "--ros", "--work-dir", str(tmp_path / "ros"), env=env)
    assert "FELL at t" in output
    assert "the patient fell at t" in output + "".join(
        path.read_text(errors="replace") for path in (tmp_path / "ros" / "logs").rglob("*.log")
    )
    assert ros["patient"]["fall_time_s"] == fall
    assert comparable(ros) == comparable(library)
