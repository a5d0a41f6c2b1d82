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


def state_names():
    return {
        "coordinate_names": list(COORDINATES),
        "joint_names": list(JOINTS),
        "foot_names": list(FEET),
    }


def state_values(rng):
    return {
        "position": rng.random(N_COORD).tolist(),
        "velocity": rng.random(N_COORD).tolist(),
        "joint_angles": rng.random(N_JOINT).tolist(),
        "joint_velocities": rng.random(N_JOINT).tolist(),
        "joint_position_x": rng.random(N_JOINT).tolist(),
        "joint_position_y": rng.random(N_JOINT).tolist(),
        "grf_force_x": rng.random(2).tolist(),
        "grf_force_y": rng.random(2).tolist(),
        "grf_cop_x": rng.random(2).tolist(),
        "foot_contact": [True, False],
    }


def moments_names():
    return {
        "joint_names": list(JOINTS),
        "residual_names": list(RESIDUALS),
        "coordinate_names": list(COORDINATES),
    }


def moments_values(rng):
    return {
        "moments": rng.random(N_JOINT).tolist(),
        "residuals": rng.random(3).tolist(),
        "position_error": rng.random(N_COORD).tolist(),
        "velocity_error": rng.random(N_COORD).tolist(),
        "sliding_variable": rng.random(N_COORD).tolist(),
    }


def activation_names():
    return {
        "strategy": "thesis",
        "muscle_names": MUSCLES,
        "muscle_groups": ["group"] * len(MUSCLES),
        "group_names": [f"group{i}" for i in range(22)],
        "joint_names": list(JOINTS),
    }


def activation_values(rng):
    return {
        "activation": rng.random(len(MUSCLES)).tolist(),
        "excitation": rng.random(len(MUSCLES)).tolist(),
        "group_activation": rng.random(22).tolist(),
        "reserve_moments": rng.random(N_JOINT).tolist(),
    }


def reference_names():
    return {
        "coordinate_names": list(COORDINATES),
        "joint_names": list(JOINTS),
        "foot_names": list(FEET),
    }


def reference_values(rng):
    return {
        "position": rng.random(N_COORD).tolist(),
        "velocity": rng.random(N_COORD).tolist(),
        "acceleration": rng.random(N_COORD).tolist(),
        "joint_angles": rng.random(N_JOINT).tolist(),
        "grf_force_x": rng.random(2).tolist(),
        "grf_force_y": rng.random(2).tolist(),
        "grf_cop_x": rng.random(2).tolist(),
        "grf_free_moment": rng.random(2).tolist(),
    }


MESSAGES = (  # the loop's per-step messages; the reference is built once by the player
    ("PlantState (/gait/state)", PlantState, state_names, state_values),
    ("ControlMoments (/control/moments)", ControlMoments, moments_names, moments_values),
    (
        "MuscleActivation (/muscle/activation)",
        MuscleActivation,
        activation_names,
        activation_values,
    ),
    ("GaitReference (/gait/reference)", GaitReference, reference_names, reference_values),
)


def fill(message, values):
    for name, value in values.items():
        setattr(message, name, value)
    return message


def measure(node, executor, kind, names, values, count, reuse):
    """(publish, take) CPU microseconds per message."""
    rng = np.random.default_rng(0)
    qos = QoSProfile(
        depth=count, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST
    )
    topic = f"/bench_{kind.__name__.lower()}_{'reused' if reuse else 'fresh'}"
    publisher = node.create_publisher(kind, topic, qos)
    received = []
    subscription = node.create_subscription(kind, topic, received.append, qos)
    contents = [values(rng) for _ in range(count)]
    while publisher.get_subscription_count() < 1:  # matched (in this process: at once)
        executor.spin_once(timeout_sec=0.01)
    message = kind(**names())
    start = time.process_time()
    for content in contents:
        if not reuse:
            message = kind(**names())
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
        for label, kind, names, values in MESSAGES:
            for reuse in (False, True):
                publish, take = measure(node, executor, kind, names, values, args.count, reuse)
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
