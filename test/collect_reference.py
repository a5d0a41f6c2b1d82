"""Collects /gait/reference samples across processes (a test helper).

Run as a script: `collect_reference.py OUT.npz COUNT [--clock STEP_S]` subscribes to
/gait/reference (and the latched summary) until COUNT samples arrived, optionally publishing /clock
itself in steps of STEP_S, and writes stamps, every numeric field and the raw samples to OUT.npz.
"""

import argparse

import numpy as np


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("output")
    parser.add_argument("count", type=int)
    parser.add_argument("--clock", type=float, default=0.0)
    args = parser.parse_args(argv)

    import rclpy
    from builtin_interfaces.msg import Time
    from fes_gait_interfaces.msg import GaitReference, ReferenceSummary
    from node_common.qos import LATCHED, REFERENCE_QOS
    from rosgraph_msgs.msg import Clock

    rclpy.init()
    node = rclpy.create_node("collect_reference")
    samples, summaries, clock_lead = [], [], []
    qos = REFERENCE_QOS
    now = [0.0]

    def on_sample(message):
        samples.append(message)
        clock_lead.append(message.header.stamp.sec + message.header.stamp.nanosec * 1e-9 - now[0])

    node.create_subscription(GaitReference, "/gait/reference", on_sample, qos)
    raw = []  # the same samples as the bytes on the wire, as a bag recorder stores them
    node.create_subscription(GaitReference, "/gait/reference", raw.append, qos, raw=True)
    node.create_subscription(
        ReferenceSummary,
        "/gait/reference/summary",
        summaries.append,
        LATCHED,
    )
    clock = node.create_publisher(Clock, "/clock", 10)
    while len(samples) < args.count or len(raw) < args.count:
        rclpy.spin_once(node, timeout_sec=0.01)
        if args.clock and samples:
            now[0] += args.clock
            ns = round(now[0] * 1e9)
            clock.publish(Clock(clock=Time(sec=ns // 10**9, nanosec=ns % 10**9)))
    columns = {
        name: np.array([list(getattr(m, name)) for m in samples])
        for name in (
            "position",
            "velocity",
            "acceleration",
            "joint_angles",
            "grf_force_x",
            "grf_force_y",
            "grf_cop_x",
            "grf_free_moment",
        )
    }
    np.savez(
        args.output,
        stamp_ns=[m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in samples],
        phase=[m.gait_phase for m in samples],
        cycle_index=[m.cycle_index for m in samples],
        clock_lead=clock_lead,
        duration=summaries[0].duration if summaries else np.nan,
        initial_position=list(summaries[0].initial_position) if summaries else [],
        raw=np.array([bytes(payload) for payload in raw], dtype=object),
        **columns,
    )
    print("collected", len(samples), flush=True)


if __name__ == "__main__":
    main()
