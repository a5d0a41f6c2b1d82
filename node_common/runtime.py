"""How every fes_gait node process runs: one executor, until the primary node is done or fails.

A node may set `finished = True` (its work is done: the plant at the end of the reference) or
`failed = True` (it stopped with an error it has logged); the process then exits 0 or 1.
SIGINT and SIGTERM end it cleanly (exit 0).

The executor is rclpy's EventsExecutor: it dispatches each callback from C++ without rebuilding
a Python wait set per wake-up, which in the 1 kHz lockstep loop cost more than the physics. It
cannot call subscription callbacks that take MessageInfo, so nodes run here must not use them
(the bag recorder, which needs receive timestamps, keeps its own executor).
"""
import signal
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.experimental.events_executor import EventsExecutor


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def spin_nodes(factories, args=None):
    """Create the nodes (factories are called after rclpy.init) and spin; return the exit status."""
    rclpy.init(args=args)
    signal.signal(signal.SIGTERM, _raise_interrupt)
    executor = EventsExecutor()
    nodes = []
    try:
        for factory in factories:
            node = factory()
            nodes.append(node)
            executor.add_node(node)
        primary = nodes[0]
        while rclpy.ok() and not getattr(primary, "finished", False) and not any(_failed(nodes)):
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    failed = any(_failed(nodes))
    for node in nodes:
        node.destroy_node()
    if rclpy.ok():
        rclpy.shutdown()
    return 1 if failed else 0


def _failed(nodes):
    return (getattr(node, "failed", False) for node in nodes)


def run_node(node_class, argv=None):
    """A node executable's main(): `<exe> --ros-args ...` runs node_class until done."""
    argv = sys.argv if argv is None else argv
    return spin_nodes([lambda: node_class()], args=argv)
