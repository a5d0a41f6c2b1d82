"""The lockstep ROS graph (player, controller, plant as processes / composed) gives the library's metrics."""
import json
import os
import subprocess
import sys

import pytest

from conftest import REPO, SHARED, SUBJECT01_IK

TIMING = {"real_time_factor", "wall_time_s"}


def metrics(tmp_path, name, *extra, env=None, reference=SUBJECT01_IK, ground="measured"):
    out = tmp_path / f"{name}.json"
    run = subprocess.run(
        [sys.executable, "-m", "fes_gait.cli", "track", str(reference), "--cycles", "1", "--ground", ground,
         "--plant-params", str(REPO / "config" / "plant_moment_analysis.yaml"), "--metrics", str(out), *extra],
        capture_output=True, text=True, timeout=600, env=env)
    assert run.returncode == 0, run.stdout + run.stderr
    return json.loads(out.read_text())


def without_timing(mapping):
    return {k: (without_timing(v) if isinstance(v, dict) else v) for k, v in mapping.items() if k not in TIMING}


@pytest.mark.parametrize("mode", ["processes", "composed"])
def test_lockstep_ros_run_gives_the_library_metrics(tmp_path, mode):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_LOG_DIR=str(tmp_path / "log"))
    library = metrics(tmp_path, "library")
    ros = metrics(tmp_path, mode, "--ros", "--work-dir", str(tmp_path / mode),
                  *(["--composed"] if mode == "composed" else []), env=env)
    assert without_timing(ros) == without_timing(library)
    assert library["max_abs_error_deg"] < 0.25  # and it is a real tracking run, not an empty one


def test_lockstep_ros_run_on_the_contact_model_gives_the_library_metrics(tmp_path):
    """vicon_normal.gcd on the contact model: the player streams the contact model's loads along the
    reference (GaitReference contact_*), and the controller node takes them as the library loop does."""
    vicon = SHARED / "data" / "vicon_normal.gcd"
    if not vicon.is_file():
        pytest.skip("vicon_normal.gcd (../shared/data) is not present")
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_LOG_DIR=str(tmp_path / "log"))
    library = metrics(tmp_path, "library", reference=vicon, ground="model")
    ros = metrics(tmp_path, "processes", "--ros", "--work-dir", str(tmp_path / "processes"), env=env,
                  reference=vicon, ground="model")
    assert without_timing(ros) == without_timing(library)
    assert library["parameters"]["controller"]["contact_loads"] == "predicted"
