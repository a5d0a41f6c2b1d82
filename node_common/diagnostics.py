"""Counts of what a node refused or failed at, published on /diagnostics
(diagnostic_msgs/DiagnosticArray).

A node that catches errors in its callbacks so that one bad message cannot end it must still say
how many there were: rejected messages (bad input, named by topic and field) and callback failures
(a bug or an internal error: logged with the traceback, never blamed on a field of the message).
The counts go out once a second and at the node's stop, and `summary()` is the last log line.
"""

import math
import time
import traceback

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from fes_gait.topics import DIAGNOSTICS_TOPIC
from node_common.qos import SHALLOW

LOG_FIRST = 10  # per key, the first problems are all logged, then at most one a second
LOG_EVERY_S = 1.0


class LogBudget:
    """Which problems of a kind go to the log: the first `first` as they come, then at most one
    every `every_s`. The caller counts every problem; this only keeps a flood of them out of the
    log (each line costs a node far more than the message it names, and a console nobody reads
    blocks it)."""

    def __init__(self, first=LOG_FIRST, every_s=LOG_EVERY_S):
        self.first, self.every_s = first, every_s
        # kind -> [problems seen, when the last was logged, problems held back since]
        self._kinds = {}

    def take(self, kind, now=None):
        """None if this problem is held back, else how many of its kind were held back since the
        last line."""
        now = time.monotonic() if now is None else now
        entry = self._kinds.setdefault(kind, [0, -math.inf, 0])
        entry[0] += 1
        if entry[0] <= self.first or now - entry[1] >= self.every_s:
            held, entry[1], entry[2] = entry[2], now, 0
            return held
        entry[2] += 1
        return None


class InputHealth:
    def __init__(self, node, period_s=1.0):
        self.node = node
        self.rejected = 0
        self.callback_failures = 0
        self.by_key = {}
        # name -> count of something normal but worth knowing (not a problem: level stays OK)
        self.notes = {}
        self._log_budget = LogBudget()
        self.publisher = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, SHALLOW)
        node.create_timer(period_s, self.publish)

    def _count(self, key):
        self.by_key[key] = self.by_key.get(key, 0) + 1
        return self._log_budget.take(key) is not None

    def reject(self, topic, field, reason):
        """A message refused for what it contains; logged with its topic and field."""
        self.rejected += 1
        if self._count((topic, field)):
            self.node.get_logger().warning(
                f"{topic}: {field}: {reason} (rejected: {self.by_key[(topic, field)]} "
                f"for this field, {self.rejected} in all)"
            )

    def failure(self, where, error):
        """A callback that raised (call from its except block): logged with the traceback,
        counted."""
        self.callback_failures += 1
        if self._count(("callback", where)):
            self.node.get_logger().error(
                f"{where} failed (callback failure #{self.callback_failures}): "
                f"{error!r}\n{traceback.format_exc()}"
            )

    def report_stop(self, reason):
        """A node's last words at its stop (the runtime's on_stop hook): the final counts on
        /diagnostics and in the log."""
        self.publish()
        self.node.get_logger().info(f"{reason}: {self.summary()}")

    def summary(self):
        notes = "".join(f", {count} {name}" for name, count in sorted(self.notes.items()))
        return (
            f"{self.rejected} messages rejected, {self.callback_failures} callback failures{notes}"
        )

    def publish(self):
        level = (
            DiagnosticStatus.OK
            if not (self.rejected or self.callback_failures)
            else DiagnosticStatus.WARN
        )
        values = [
            KeyValue(key="rejected", value=str(self.rejected)),
            KeyValue(key="callback_failures", value=str(self.callback_failures)),
        ]
        values += [
            KeyValue(key=" ".join(key), value=str(count))
            for key, count in sorted(self.by_key.items())
        ]
        values += [
            KeyValue(key=name, value=str(count)) for name, count in sorted(self.notes.items())
        ]
        status = DiagnosticStatus(
            level=level,
            name=f"{self.node.get_name()}: inputs",
            message=self.summary(),
            hardware_id=self.node.get_fully_qualified_name(),
            values=values,
        )
        array = DiagnosticArray(status=[status])
        array.header.stamp = self.node.get_clock().now().to_msg()
        self.publisher.publish(array)
