"""Cross-process ROS tests: record two 1 kHz topics losslessly, replay byte-identically,
stop on SIGINT without loss, record our custom messages and decode them without their package.

Processes run through test/ros_processes.py (own ROS_DOMAIN_ID, localhost discovery, temporary
ROS_LOG_DIR, every process group killed at the end, also on failure). The recording is 10 s, as
issue 6 asks; FES_GAIT_BAG_SECONDS shortens it for quick local runs.
"""

import dataclasses
import importlib.util
import os
import pathlib
import select
import signal
import struct
import time

import pytest

from fes_gait.bag.reader import BagReader
from ros_processes import ProcessGroup, ros_environment

pytestmark = [
    pytest.mark.ros,  # starts ROS 2 (test/conftest.py)
    pytest.mark.skipif(
        importlib.util.find_spec("rclpy") is None,
        reason="rclpy (ROS 2 Jazzy wheels) not installed",
    ),
]
REPO = pathlib.Path(__file__).resolve().parents[1]
SAMPLES_SCRIPT = pathlib.Path(__file__).with_name("message_samples.py")
SECONDS = float(os.environ.get("FES_GAIT_BAG_SECONDS", "10"))
RATE_HZ = 1000.0
N = int(SECONDS * RATE_HZ)
TOPIC_TAGS = {"/a": 0, "/b": 1}

# Publishes message i as /a (sensor_msgs/JointState, 12 joints at position i) and /b
# (std_msgs/UInt64 i) at RATE_HZ each, once both topics have a subscriber.
PUBLISHER = r"""
import sys, time
import rclpy
from rclpy.duration import Duration
from node_common.qos import RELIABLE as qos
from sensor_msgs.msg import JointState
from std_msgs.msg import UInt64
count, rate = int(sys.argv[1]), float(sys.argv[2])
rclpy.init()
node = rclpy.create_node("bag_test_publisher")
pubs = [node.create_publisher(JointState, "/a", qos), node.create_publisher(UInt64, "/b", qos)]
deadline = time.monotonic() + 30
while any(p.get_subscription_count() < 1 for p in pubs):
    if time.monotonic() > deadline:
        sys.exit("no subscriber")
    time.sleep(0.01)
joint_state = JointState()
joint_state.name = [f"joint_{k}" for k in range(12)]
print("started", flush=True)
start = time.monotonic()
for i in range(count):
    delay = start + i / rate - time.monotonic()
    if delay > 0:
        time.sleep(delay)
    joint_state.header.stamp.sec, joint_state.header.stamp.nanosec = divmod(time.time_ns(), 10**9)
    joint_state.position = [float(i)] * 12
    pubs[0].publish(joint_state)
    pubs[1].publish(UInt64(data=i))
for pub in pubs:
    pub.wait_for_all_acked(Duration(seconds=10))
print("done", flush=True)
"""

# Raw subscriber on /a and /b; logs (tag, receive time, bytes) until SIGTERM.
SUBSCRIBER = r"""
import signal, struct, sys, time
import rclpy
from rclpy.experimental import EventsExecutor
from node_common.qos import COMMAND_QOS
from sensor_msgs.msg import JointState
from std_msgs.msg import UInt64
log = open(sys.argv[1], "wb")
rclpy.init()
node = rclpy.create_node("bag_test_subscriber")
qos = COMMAND_QOS  # reliable, KEEP_ALL: never drop, whatever the load
def logger(tag):
    def callback(data):
        log.write(struct.pack("<BQI", tag, time.monotonic_ns(), len(data)) + data)
    return callback
node.create_subscription(JointState, "/a", logger(0), qos, raw=True)
node.create_subscription(UInt64, "/b", logger(1), qos, raw=True)
stop = []
signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
executor = EventsExecutor()
executor.add_node(node)
print("ready", flush=True)
while not stop:
    executor.spin_once(timeout_sec=0.05)
log.close()
"""


def _wait_for_line(child, text, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        ready, _, _ = select.select([child.stdout], [], [], 0.1)
        if ready:
            line = child.stdout.readline()
            if line.strip() == text:
                return
            if not line and child.poll() is not None:
                break
    raise AssertionError(f"no {text!r} from {child.args} within {timeout} s")


def _read_log(path):
    """{tag: [bytes]} and {tag: [receive time ns]} from the subscriber's binary log."""
    data, at, out, times = path.read_bytes(), 0, {0: [], 1: []}, {0: [], 1: []}
    head = struct.Struct("<BQI")
    while at < len(data):
        tag, received_ns, length = head.unpack_from(data, at)
        at += head.size
        out[tag].append(data[at : at + length])
        times[tag].append(received_ns)
        at += length
    return out, times


def _script(group, path, source, *args):
    path.write_text(source)
    return group.python(str(path), *args)


def _record_command(group, bag, *topics):
    return group.python("-m", "fes_gait.bag", "record", *topics, "-o", str(bag), cwd=REPO)


def _bag_bytes(bag):
    reader = BagReader(bag)
    return {tag: [m.data for m in reader.messages([topic])] for topic, tag in TOPIC_TAGS.items()}


def _record_two_topics(group, tmp_path, bag):
    recorder = _record_command(group, bag, "/a", "/b")
    publisher = _script(group, tmp_path / "publisher.py", PUBLISHER, str(N), str(RATE_HZ))
    _wait_for_line(publisher, "started", timeout=30)
    return recorder, publisher


def _stop(group, process):
    """SIGINT, wait, and return the process's log (stderr); fail if it did not exit cleanly."""
    code, _, err = group.stop(process, sig=signal.SIGINT, timeout=30)
    assert code == 0, err
    return err


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """A bag of N messages on each of /a and /b, recorded across processes at 1 kHz."""
    tmp_path = tmp_path_factory.mktemp("record")
    group = ProcessGroup(ros_environment(tmp_path / "ros_log"))
    try:
        bag = tmp_path / "two_topics"
        recorder, publisher = _record_two_topics(group, tmp_path, bag)
        _wait_for_line(publisher, "done", timeout=SECONDS + 30)
        yield bag, _stop(group, recorder)
    finally:
        group.stop_all()


def test_two_1khz_topics_are_recorded_without_loss(recorded):
    bag, recorder_log = recorded
    reader = BagReader(bag)
    joint_states = [reader.decode(m) for m in reader.messages(["/a"])]
    assert [reader.decode(m).data for m in reader.messages(["/b"])] == list(range(N))
    assert [list(m.position) for m in joint_states] == [[float(i)] * 12 for i in range(N)]
    assert all(list(m.name) == [f"joint_{k}" for k in range(12)] for m in joint_states)
    assert reader.complete
    meta = reader.content_metadata()
    assert meta.topic_message_counts == {"/a": N, "/b": N}
    assert reader.topics["/a"].type_description_hash.startswith("RIHS01_")
    assert reader.topics["/a"].offered_qos_profiles[0].reliability == "reliable"
    assert [m.sequence for m in reader.messages(["/b"])] == list(range(1, N + 1))
    assert "publication sequence gaps none" in recorder_log
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in joint_states]
    log_times = [m.log_time_ns for m in reader.messages(["/a"])]
    assert stamps == sorted(stamps) and log_times == sorted(log_times)
    assert all(stamp <= log_time for stamp, log_time in zip(stamps, log_times))


@pytest.mark.parametrize("rate", [1.0, 3.0])
def test_replay_republishes_the_same_bytes_in_order(recorded, ros_processes, tmp_path, rate):
    bag, _ = recorded
    received_log = tmp_path / "received.bin"
    subscriber = _script(ros_processes, tmp_path / "subscriber.py", SUBSCRIBER, str(received_log))
    _wait_for_line(subscriber, "ready", timeout=30)
    player = ros_processes.python(
        "-m",
        "fes_gait.bag",
        "play",
        str(bag),
        "--rate",
        str(rate),
        "--wait-for-subscribers",
        "1",
        cwd=REPO,
    )
    _, err = player.communicate(timeout=SECONDS / rate + 40)
    assert player.returncode == 0, err
    code, _, err = ros_processes.stop(subscriber, sig=signal.SIGTERM)
    assert code == 0, err
    received, times = _read_log(received_log)
    assert received == _bag_bytes(bag)
    reader = BagReader(bag)
    bag_times = [m.log_time_ns for m in reader.messages(["/b"])]
    played_span = times[1][-1] - times[1][0]
    # paced by the bag's timing (as fast as possible would take a fraction of this); the
    # margin absorbs a late first delivery
    assert played_span >= 0.8 * (bag_times[-1] - bag_times[0]) / rate


def test_sigint_while_messages_flow_loses_nothing_received(ros_processes, tmp_path):
    bag = tmp_path / "interrupted"
    recorder, _ = _record_two_topics(ros_processes, tmp_path, bag)
    time.sleep(SECONDS / 2)
    log = _stop(ros_processes, recorder)
    reader = BagReader(bag)
    assert reader.complete  # summary and final metadata written
    kept = {topic: [reader.decode(m) for m in reader.messages([topic])] for topic in TOPIC_TAGS}
    values_b = [m.data for m in kept["/b"]]
    values_a = [int(m.position[0]) for m in kept["/a"]]
    for values in (values_a, values_b):
        assert values == list(range(len(values)))  # gapless from the first message
        assert 0.2 * N < len(values) < N  # stopped while the publisher was still going
    assert f"{len(values_a) + len(values_b)} messages received before stop" in log
    assert "publication sequence gaps none" in log
    assert reader.content_metadata().message_count == len(values_a) + len(values_b)


def test_custom_messages_decode_from_the_bag_alone(ros_processes, tmp_path):
    """fes_gait_interfaces samples, recorded live, decode with rosbags from the embedded text."""
    from message_samples import MESSAGE_TYPES, as_plain, sample

    bag = tmp_path / "samples"
    ros_processes.python(str(SAMPLES_SCRIPT), "publish")
    recorder = _record_command(ros_processes, bag, "/sample/*")
    topics = {f"/sample/{name}": name for name in MESSAGE_TYPES}
    deadline = time.monotonic() + 40
    while time.monotonic() < deadline:  # the bag is readable while it is being written
        time.sleep(0.5)
        if bag.is_dir() and (bag / "samples_0.mcap").is_file():
            counts = BagReader(bag).content_metadata().topic_message_counts
            if all(counts.get(topic) == 1 for topic in topics):
                break
    _stop(ros_processes, recorder)
    reader = BagReader(bag)
    assert set(reader.topics) == set(topics)
    for message in reader.messages():
        name = topics[message.topic]
        assert reader.topics[message.topic].type == f"fes_gait_interfaces/msg/{name}"
        assert _plain(reader.decode(message)) == as_plain(sample(name)), name


def _plain(value):
    """A rosbags message as message_samples.as_plain lays out an rclpy one."""
    if dataclasses.is_dataclass(value):  # constants and __msgtype__ are annotated ClassVar
        return {
            f.name: _plain(getattr(value, f.name))
            for f in dataclasses.fields(value)
            if not str(value.__annotations__.get(f.name, "")).startswith("ClassVar")
        }
    if isinstance(value, (list, tuple)) or type(value).__name__ == "ndarray":
        return [_plain(v) for v in value]
    return value.item() if hasattr(value, "item") else value
