"""The QoS profiles of the graph's topics, defined once (DESIGN.md 6: reliable everywhere).

The loop's topics are reliable with a history the lockstep loop never fills; the reference stream
and its summary are transient-local so that a late subscriber still gets them; stimulation
commands are kept in full (KEEP_ALL) until the stimulator takes them.
"""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
# /clock, /joint_states, markers, status: the newest matters
SHALLOW = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
# deep input queues: estimating a step can take longer than the lockstep loop needs for one, and
# a keep-last queue that overflows would drop states and moments without a word
DEEP_INPUT = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
# a publisher whose every message a recorder must get (the loop's state, commands, gait events and
# patient reports; activation_node, which answers in bursts after falling behind): a keep-last
# writer history of 100 dropped messages a recorder starved of CPU had not yet acknowledged (a
# publication-sequence gap of 10-11 states and commands in a composed run at load 22-25)
DEEP_OUTPUT = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
# Reliable and KEEP_ALL: the reader keeps every command until it is taken (DESIGN.md 6).
COMMAND_QOS = QoSProfile(
    depth=1000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_ALL
)


def transient_local(depth):
    """Reliable, transient-local: a later subscriber still gets the last ``depth`` messages."""
    return QoSProfile(
        depth=depth,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
        reliability=ReliabilityPolicy.RELIABLE,
    )


LATCHED = transient_local(1)  # the reference summary
REFERENCE_QOS = transient_local(1000)  # the reference stream, as its subscribers request it
# a stimulator's status and applied activation: a node that starts later (the plant) still hears
# the state it is in, and a status per command leaves room for a reader's lag
STATUS_QOS = transient_local(100)
