"""A node for test/test_node_runtime.py: a 1 kHz wall timer (events flowing as in the lockstep
loop) that, after 200 ticks, sets `finished`, sets `failed` or raises, as argv[1] says (`spin`:
none of them; the test sends SIGINT). Its stop hook prints the reason and the tick count."""

import sys

from rclpy.node import Node

from node_common.runtime import spin_nodes

ENDING = sys.argv[1]


class TickingNode(Node):
    def __init__(self):
        super().__init__("ticking_node")
        self.finished = self.failed = False
        self.ticks = 0
        self.create_timer(0.001, self.tick)

    def tick(self):
        self.ticks += 1
        if self.ticks == 200:
            print("ticked 200", flush=True)
            if ENDING == "finish":
                self.finished = True
            elif ENDING == "fail":
                self.failed = True
            elif ENDING == "raise":
                raise RuntimeError("tick 200 raised")

    def on_stop(self, reason):
        print(f"stopped: {reason} after {self.ticks} ticks", flush=True)


if __name__ == "__main__":
    sys.exit(spin_nodes([("ticking_node", TickingNode)]))
