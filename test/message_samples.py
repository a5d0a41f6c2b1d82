"""Deterministic, field-filled samples of every fes_gait_interfaces message (for round-trip tests).

Run as a script: `publish TYPE...` publishes one sample of each type on /sample/<Type>;
`receive TYPE...` waits for them and prints, per type, whether every field matched.
"""

import array
import sys

MESSAGE_TYPES = (
    "GaitReference",
    "PlantState",
    "ControlMoments",
    "MuscleActivation",
    "StimulationChannel",
    "StimulationCommand",
    "StimulatorStatus",
    "ReferenceSummary",
    "GaitEvents",
    "PatientReport",
)


def message_class(name):
    import fes_gait_interfaces.msg as msgs

    return getattr(msgs, name)


def _value(field_type, seed):
    """A value of a rosidl field type, different for every (field, seed)."""
    base = field_type.split("<")[0]
    if base.startswith("sequence"):
        inner = field_type[len("sequence<") : -1].split(",")[0]
        return [_value(inner, seed + k) for k in range(3)]
    if base in ("double", "float"):
        return seed * 0.25 + 0.125
    if base in ("uint8", "uint16", "uint32", "uint64", "int32", "int64", "octet"):
        return (seed * 3 + 1) % 200
    if base == "boolean":
        return seed % 2 == 0
    if base == "string":
        return f"value_{seed}"
    if base == "std_msgs/Header":
        from std_msgs.msg import Header

        header = Header(frame_id=f"frame_{seed}")
        header.stamp.sec, header.stamp.nanosec = seed, seed * 1000
        return header
    if base.startswith("fes_gait_interfaces/"):
        return sample(base.split("/")[-1], seed)
    raise ValueError(f"no sample value for field type {field_type}")


def sample(name, seed=1):
    cls = message_class(name)
    message = cls()
    for k, (field, field_type) in enumerate(cls.get_fields_and_field_types().items()):
        setattr(message, field, _value(field_type, seed * 31 + k))
    return message


def as_plain(value):
    """Messages and arrays as plain Python data, for field-by-field comparison."""
    if hasattr(value, "get_fields_and_field_types"):
        return {
            field: as_plain(getattr(value, field)) for field in value.get_fields_and_field_types()
        }
    if isinstance(value, (list, tuple, array.array)) or type(value).__name__ == "ndarray":
        return [as_plain(v) for v in value]
    return value


def _publish(names):
    import rclpy
    from node_common.qos import LATCHED as latched

    rclpy.init()
    node = rclpy.create_node("sample_publisher")
    publishers = [node.create_publisher(message_class(n), f"/sample/{n}", latched) for n in names]
    for publisher, name in zip(publishers, names):
        publisher.publish(sample(name))
    print("published", flush=True)
    try:
        rclpy.spin(node)
    except KeyboardInterrupt:
        pass


def _receive(names):
    import rclpy
    from node_common.qos import LATCHED as latched

    rclpy.init()
    node = rclpy.create_node("sample_receiver")
    received = {}
    for name in names:
        node.create_subscription(
            message_class(name),
            f"/sample/{name}",
            lambda m, n=name: received.setdefault(n, m),
            latched,
        )
    while len(received) < len(names):
        rclpy.spin_once(node, timeout_sec=0.1)
    for name in names:
        status = "match" if as_plain(received[name]) == as_plain(sample(name)) else "MISMATCH"
        print(name, status, flush=True)


if __name__ == "__main__":
    {"publish": _publish, "receive": _receive}[sys.argv[1]](sys.argv[2:] or list(MESSAGE_TYPES))
