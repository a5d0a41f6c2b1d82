"""What one message of the lockstep loop costs in rclpy: CPU per publish (fill the message, convert
it to C, serialise, hand it to the middleware) and per take (the executor takes it, converts it
back into a Python message and calls the subscriber), for each message type the demo graph sends
every control step, at the sizes it sends them (12 coordinates, 9 joints, 2 feet, the 94+ muscles
of config/muscles_lister2004.yaml).

One process, one node, a reliable subscription per topic on rclpy's EventsExecutor (as the
nodes run, node_common.runtime); publish N messages, then take them all. CPU time
(time.process_time), so the figures stand on a loaded machine (they are larger there than on a
quiet one: caches are shared). `fresh`: a new message per publish, as the nodes built them
before; `reused`: one message refilled (what gait_sim_node, sliding_mode_node and activation_node
do now). Figures only; nothing is asserted.

    python benchmarks/ros_messages.py [--count N]
"""

import argparse
import os
import time

import inputs  # noqa: F401  (first: it puts the checkout first on sys.path)
import numpy as np
import rclpy
from fes_gait_interfaces.msg import ControlMoments, GaitReference, MuscleActivation, PlantState
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from fes_gait.model.joints import COORDINATES, JOINTS, RESIDUALS  # noqa: E402
from fes_gait.model.muscles import load_muscle_model  # noqa: E402
from fes_gait.model.session import FEET  # noqa: E402

N_COORD, N_JOINT = len(COORDINATES), len(JOINTS)
MUSCLES = list(load_muscle_model().names)


N_GROUPS = 22  # config/muscle_groups: 10 per leg, 2 lumbar
# per message: its names (set once) and the length of each float64[] field it fills per step
MESSAGES = (  # the loop's per-step messages; the player builds each reference once
    (
        "PlantState (/gait/state)",
        PlantState,
        {"coordinate_names": COORDINATES, "joint_names": JOINTS, "foot_names": FEET}
        | {"foot_contact": (True, False)},
        {"position": N_COORD, "velocity": N_COORD, "joint_angles": N_JOINT}
        | {"joint_velocities": N_JOINT, "joint_position_x": N_JOINT, "joint_position_y": N_JOINT}
        | {"grf_force_x": 2, "grf_force_y": 2, "grf_cop_x": 2},
    ),
    (
        "ControlMoments (/control/moments)",
        ControlMoments,
        {"joint_names": JOINTS, "residual_names": RESIDUALS, "coordinate_names": COORDINATES},
        {"moments": N_JOINT, "residuals": 3, "position_error": N_COORD}
        | {"velocity_error": N_COORD, "sliding_variable": N_COORD},
    ),
    (
        "MuscleActivation (/muscle/activation)",
        MuscleActivation,
        {"muscle_names": MUSCLES, "muscle_groups": ["group"] * len(MUSCLES)}
        | {"group_names": [f"group{i}" for i in range(N_GROUPS)], "joint_names": JOINTS},
        {"activation": len(MUSCLES), "excitation": len(MUSCLES)}
        | {"group_activation": N_GROUPS, "reserve_moments": N_JOINT},
    ),
    (
        "GaitReference (/gait/reference)",
        GaitReference,
        {"coordinate_names": COORDINATES, "joint_names": JOINTS, "foot_names": FEET},
        {"position": N_COORD, "velocity": N_COORD, "acceleration": N_COORD}
        | {"joint_angles": N_JOINT, "grf_force_x": 2, "grf_force_y": 2, "grf_cop_x": 2}
        | {"grf_free_moment": 2},
    ),
)


def fill(message, values):
    for name, value in values.items():
        setattr(message, name, value)
    return message


def measure(node, executor, kind, names, lengths, count, reuse):
    """(publish, take) CPU microseconds per message."""
    rng = np.random.default_rng(0)
    qos = QoSProfile(
        depth=count, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST
    )
    topic = f"/bench_{kind.__name__.lower()}_{'reused' if reuse else 'fresh'}"
    publisher = node.create_publisher(kind, topic, qos)
    received = []
    subscription = node.create_subscription(kind, topic, received.append, qos)
    contents = [{f: rng.random(n).tolist() for f, n in lengths.items()} for _ in range(count)]
    while publisher.get_subscription_count() < 1:  # matched (in this process: at once)
        executor.spin_once(timeout_sec=0.01)
    message = kind(**{name: list(values) for name, values in names.items()})
    start = time.process_time()
    for content in contents:
        if not reuse:
            message = kind(**{name: list(values) for name, values in names.items()})
        publisher.publish(fill(message, content))
    published = time.process_time() - start
    start = time.process_time()
    deadline = time.monotonic() + 60.0
    while len(received) < count and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.1)
    taken = time.process_time() - start
    if len(received) != count:
        raise SystemExit(f"{topic}: {len(received)} of {count} messages arrived")
    node.destroy_subscription(subscription)
    node.destroy_publisher(publisher)
    return 1e6 * published / count, 1e6 * taken / count


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=2000)
    args = parser.parse_args(argv)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rclpy.init()
    node = Node("ros_message_benchmark")
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        for label, kind, names, lengths in MESSAGES:
            for reuse in (False, True):
                publish, take = measure(node, executor, kind, names, lengths, args.count, reuse)
                print(
                    f"{label}, {'reused' if reuse else 'fresh'} message: "
                    f"publish {publish:.0f} us, take {take:.0f} us CPU per message"
                )
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    print(f"load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
