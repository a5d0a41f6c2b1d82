"""gait_sim_node on the wall clock (mode realtime) records its loop timing (fes_gait.loop_timing).

Not a speed test (nothing bounds how late a command is): the plant must start its wall clock only
once the initial state is answered, never step ahead of the wall clock, account for every period
it ran (on its command or held), and write the file at stop."""

import numpy as np

from fes_gait.loop_timing import NEVER, read_csv, summarise
from fes_gait.model.plant_config import PlantOptions
from test_gait_sim_node import start_pose

ZERO_CONTROLLER = """
import rclpy, time
from fes_gait_interfaces.msg import ControlMoments, PlantState
from node_common.qos import RELIABLE as qos
rclpy.init(); node = rclpy.create_node('zero_controller')
pub = node.create_publisher(ControlMoments, '/control/moments', qos)
def answer(m):
    pub.publish(ControlMoments(header=m.header, joint_names=list(m.joint_names),
                               moments=[0.0] * 9))
node.create_subscription(PlantState, '/gait/state', answer, qos)
end = time.monotonic() + 60
while time.monotonic() < end: rclpy.spin_once(node, timeout_sec=0.1)
"""


def test_realtime_plant_records_latency_and_every_period(ros_processes, tmp_path):
    timing = tmp_path / "timing.csv"
    q0 = start_pose(
        PlantOptions(muscles=False, ground="none")
    )  # standing: it falls freely for 0.3 s
    controller = ros_processes.python("-c", ZERO_CONTROLLER)
    node = ros_processes.python(
        "-m",
        "gait_sim_node.node",
        "--ros-args",
        "-p",
        "mode:=realtime",
        "-p",
        "initial_state:=parameters",
        "-p",
        f"initial_position:={q0.tolist()}",
        "-p",
        "muscles:=false",
        "-p",
        "ground:=none",
        "-p",
        "control_rate_hz:=200.0",
        "-p",
        "duration:=0.3",
        "-p",
        "startup_timeout_s:=30.0",
        "-p",
        f"timing_file:={timing}",
    )
    try:
        rc = node.wait(timeout=90)
    finally:
        ros_processes.stop(controller)
    rc, out, err = ros_processes.stop(node)
    assert rc == 0, err[-2000:]
    rows = read_csv(timing)
    stamps = rows[:, 0]
    assert list(stamps) == [
        k * 5_000_000 for k in range(61)
    ]  # every 5 ms state to t = 0.3 s, once each
    assert (
        rows[0, 2] != NEVER and rows[0, 3] == 0
    )  # the initial state was answered before the clock ran
    # never published ahead of the wall clock (1 ms slack), from the first state the clock stepped
    # to (the
    # state after the start ran on the answer: the clock's origin is taken just after it)
    assert np.all(rows[2:, 1] >= stamps[2:] - 1_000_000)
    assert (
        set(rows[:-1, 3]) <= {0, 1} and rows[-1, 3] == NEVER
    )  # every period ran, on its command or held
    summary = summarise(rows)
    assert summary.periods == 60 and 0 <= summary.missed <= 60
    answered = rows[:, 2] != NEVER
    assert np.all(
        rows[answered, 2] > rows[answered, 1]
    )  # a command arrives after the state it answers
