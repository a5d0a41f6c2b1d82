"""Recorder node: raw subscriptions to chosen (or all discovered) topics into a BagWriter.

- Discovery runs every discovery_period_s; a topic is subscribed once it has a publisher (its
  type and offered QoS are then known). Requested QoS: fes_gait.bag.rules.recording_qos
  (reliable when every publisher is, keep_last with the configured depth, 1000 by default:
  1 s of a 1 kHz topic queued in DDS while the writer is busy; 0 = keep_all).
- Messages are taken in batches: every BATCH_PERIOD_S the recorder empties every queue (an
  executor wake-up per message cost more CPU than the writing, CPU a 1 kHz loop on the same
  cores needs). Timestamps do not move: log_time is the middleware's receive time. The raw
  subscriptions belong to a second node that no executor spins (only the batches take from
  them), so the recorder's own node (timers, services) runs on rclpy's EventsExecutor: a
  Python executor rebuilt its wait set at every batch, which cost more than the batch.
- Each message is stored as received (raw=True, no deserialisation): log_time = the rmw
  receive timestamp, publish_time = the publisher's source timestamp, MCAP sequence = the
  publication sequence number (mod 2**32), so gaps from a publisher are visible afterwards.
- The type hash stored is the one the publisher announces (what rosbag2 stores).
- SIGINT/SIGTERM at time T: stop discovery, keep taking messages and write every one that rmw
  received before T (queues are FIFO, so the backlog is emptied), drop those received after T,
  and close the bag (summary + final metadata.yaml) once nothing before T has come for
  DRAIN_QUIET_S. Publication sequence gaps (messages a publisher sent that never arrived) are
  counted per topic and logged at close.
"""

from __future__ import annotations

import functools
import signal
import sys
import time

import rclpy
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from fes_gait.bag import msgdefs
from fes_gait.bag.cli import RecordOptions, main as cli_main
from fes_gait.bag.rules import SequenceGaps, recording_qos, topic_matches
from fes_gait.bag.writer import BagWriter

from .ros_types import discover_topics, message_class, qos_from_rclpy, qos_to_rclpy

DRAIN_QUIET_S = 0.3  # after a stop signal, spin until nothing from before it came for this long
BATCH_PERIOD_S = 0.02  # queues are emptied this often: one wake-up per batch, not per message


class Recorder(Node):
    def __init__(self, options: RecordOptions, writer: BagWriter):
        super().__init__("fes_gait_bag_recorder")
        self.options = options
        self.writer = writer
        self.received = 0
        self.after_stop = 0
        self.stop_ns: int | None = None
        self.last_write = time.monotonic()
        self.gaps = SequenceGaps()
        self._recorded = {}
        self._reported = set()
        # the raw subscriptions' node: never spun (EventsExecutor cannot hand a callback its
        # MessageInfo), take_queued empties its queues
        self.reader = Node("fes_gait_bag_recorder_reader", context=self.context)
        self._discovery = self.create_timer(options.discovery_period_s, self.discover)
        self.create_timer(options.flush_period_s / 2, writer.flush_if_due)
        self.discover()

    def wanted(self, topic: str) -> bool:
        include = None if self.options.all_topics else self.options.topics
        return topic_matches(topic, include, self.options.exclude)

    def discover(self) -> None:
        for topic, type_name, publishers in discover_topics(
            self, self._recorded, self.wanted, self._report
        ):
            try:
                self._subscribe(topic, type_name, publishers)
            except (ImportError, ValueError) as error:  # no class, or a definition that fails
                self._report(topic, f"topic {topic} not recorded: {error}")

    def _subscribe(self, topic, type_name, publishers) -> None:
        cls = message_class(type_name)
        offered = [qos_from_rclpy(p.qos_profile) for p in publishers]
        type_hash = str(publishers[0].topic_type_hash)
        # Subscribe first so a failure leaves no empty topic in the bag; no callback can run
        # before add_topic returns (callbacks run on this executor thread).
        subscription = self.reader.create_subscription(
            cls,
            topic,
            functools.partial(self._on_message, topic),
            qos_to_rclpy(recording_qos(offered, self.options.depth)),
            raw=True,
        )
        try:
            decodable = self.writer.add_topic(
                topic,
                type_name,
                offered_qos_profiles=offered,
                type_description_hash="" if type_hash == "INVALID" else type_hash,
                allow_missing_definition=True,
            )
        except ValueError:
            self.reader.destroy_subscription(subscription)
            raise
        self._recorded[topic] = subscription
        if not decodable:
            self.get_logger().error(
                f"no .msg definition found for {type_name}: {topic} is "
                "recorded but the bag cannot decode it (see --msg-dir)"
            )
        self.get_logger().info(f"recording {topic} ({type_name})")

    def _on_message(self, topic: str, data: bytes, info: dict) -> None:
        received_ns = info["received_timestamp"] or time.time_ns()
        if self.stop_ns is not None and received_ns > self.stop_ns:
            self.after_stop += 1
            return
        self.received += 1
        sequence = info["publication_sequence_number"]
        if self.gaps.observe(topic, sequence):
            self.get_logger().warning(
                f"{topic}: publication sequence gap before {sequence}", throttle_duration_sec=1.0
            )
        self.writer.write(topic, data, received_ns, info["source_timestamp"], sequence % 2**32)
        self.last_write = time.monotonic()

    def take_queued(self) -> None:
        """Write every message waiting on a recorded topic, in queue (FIFO) order."""
        for topic, subscription in self._recorded.items():
            with subscription.handle:
                while (
                    taken := subscription.handle.take_message(subscription.msg_type, True)
                ) is not None:
                    self._on_message(topic, *taken)

    def _report(self, topic: str, text: str) -> None:
        if topic not in self._reported:
            self._reported.add(topic)
            self.get_logger().error(text)

    def stop(self, stop_ns: int) -> None:
        """From now on write only messages received before stop_ns; no new topics."""
        self._discovery.cancel()
        self.stop_ns = stop_ns


def spin_batch(executor, node: Recorder) -> None:
    """A pause of at most BATCH_PERIOD_S that runs a timer falling due (discovery, flush), then
    every queued message."""
    executor.spin_once(timeout_sec=BATCH_PERIOD_S)
    node.take_queued()


def record(options: RecordOptions) -> int:
    """Record until SIGINT/SIGTERM (or options.duration_s); returns the exit status."""
    rclpy.init(
        args=["fes_gait_bag_recorder", *options.ros_args],
        signal_handler_options=SignalHandlerOptions.NO,
    )
    stop = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.append(time.time_ns()))
    writer = BagWriter(
        options.output,
        compression=options.compression,
        flush_period_s=options.flush_period_s,
        chunk_bytes=options.chunk_bytes,
        definition_source=msgdefs.default_source(dict(options.msg_dirs)),
    )
    node = Recorder(options, writer)
    executor = EventsExecutor()
    executor.add_node(node)
    deadline = None if options.duration_s is None else time.monotonic() + options.duration_s
    try:
        while not stop and (deadline is None or time.monotonic() < deadline):
            spin_batch(executor, node)
        node.stop(stop[0] if stop else time.time_ns())
        while time.monotonic() - node.last_write < DRAIN_QUIET_S:
            spin_batch(executor, node)
    finally:
        meta = writer.close()
        node.get_logger().info(
            f"bag {options.output} closed: {node.received} messages received before stop, "
            f"{meta.message_count} written, {node.after_stop} received after stop (not "
            f"written), publication sequence gaps {node.gaps.missing or 'none'}"
        )
        executor.shutdown()
        node.reader.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def main(argv=None) -> int:
    """`ros2 run fes_gait bag_recorder [record options]`."""
    return cli_main(["record", *(sys.argv[1:] if argv is None else argv)])
