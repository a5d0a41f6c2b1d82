"""gait_sim_node with the parameter `patient`: the patient plant in the ROS graph equals the
library's."""

import pathlib

import numpy as np

from fes_gait.model.joints import ROOT_DOFS
from fes_gait.model.plant_config import PlantOptions
from fes_gait.model.session import PlantSession
from fes_gait.model.session_options import SessionOptions
from fes_gait.patient.build import build_patient_plant
from lockstep_controller import holding_moments
from test_gait_sim_node import start_pose

HERE = pathlib.Path(__file__).resolve().parent
STEPS = 300  # plant steps of 0.5 ms
PATIENT = "sci_complete_t12"


def test_lockstep_patient_node_matches_the_library(ros_processes, tmp_path):
    plant = PlantOptions(muscles=True, ground="contact")
    q0 = start_pose(plant)
    options = SessionOptions(plant=plant, initial_state="parameters", duration=STEPS * 0.0005)
    model, patient = build_patient_plant(plant, PATIENT, options.control_period)
    session = PlantSession(options, q0, np.zeros(12), model=model, patient=patient)
    expected, clipped = [session.state.q.copy()], 0.0
    while session.step_index < STEPS:
        view = session.view()
        session.take_moments(
            session.stamp_ns(),
            view.joint_names,
            holding_moments(view.joint_angles, view.joint_velocities),
        )
        session.advance()
        clipped = max(clipped, float(np.abs(session.patient_report.clipped_moments).max()))
        expected.append(session.state.q.copy())
    assert clipped > 0.0  # the profile acted: not a comparison of two healthy plants

    output = tmp_path / "states.npz"
    controller = ros_processes.python(
        str(HERE / "lockstep_controller.py"), str(output), str(STEPS)
    )
    node = ros_processes.python(
        "-m",
        "gait_sim_node.node",
        "--ros-args",
        "-p",
        "initial_state:=parameters",
        "-p",
        f"initial_position:={q0.tolist()}",
        "-p",
        "muscles:=true",
        "-p",
        "ground:=contact",
        "-p",
        f"patient:={PATIENT}",
        "-p",
        f"duration:={STEPS * 0.0005}",
        "-p",
        "command_timeout_s:=20.0",
    )
    controller.communicate(timeout=180)
    rc, out, err = ros_processes.stop(node)
    received = np.load(output)
    assert f"patient {PATIENT}" in err + out
    assert np.array_equal(received["q"], np.array(expected)), "node and library states differ"
    assert np.ptp(received["q"][:, ROOT_DOFS:], axis=0).max() > 1e-3
