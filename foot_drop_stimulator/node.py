"""foot_drop_stimulator: the foot-switch drop-foot stimulator (fes_gait.fes.foot_drop) on ROS 2.

Subscribes /gait/events (GaitEvents: the heel switch of the stimulated foot); on every reading
publishes /fes/stimulation (StimulationCommand, stamped with the reading's stamp) with its one
channel, once per reading (the plant's start-up handshake may offer its first reading again: the
repeat is not answered, so the stimulator takes one command per control step). Parameters: the
fields of FootDropSettings (config/foot_drop_stimulator.yaml lists them with their sources). A
malformed or foot-less /gait/events message is counted and logged, and the channel keeps its last
level (the stimulator's watchdog stops it if readings stop).
"""

import sys

from fes_gait_interfaces.msg import GaitEvents, StimulationCommand
from rclpy.node import Node

from fes_gait.fes.foot_drop import FootDropSettings, FootDropState, foot_drop_step
from fes_gait.parameters import dataclass_defaults, table
from node_common.gait_events import readings_from_message
from node_common.parameters import declare_parameters
from node_common.messages import nanoseconds_from_stamp
from node_common.runtime import run_node
from node_common.stimulation import command_message
from fes_gait.topics import COMMAND_TOPIC, GAIT_EVENTS_TOPIC
from node_common.qos import RELIABLE

PARAMETERS = table(
    dataclass_defaults(FootDropSettings),
    {  # defaults: FootDropSettings
        "foot": "the shoe with the heel switch (a GaitEvents foot name)",
        "channel": "stimulator channel (from 1; the stimulator's channel map names its muscle)",
        "muscle": "the stimulated muscle (common peroneal nerve: tibialis anterior)",
        "current_ma": "[mA] current held while stimulating (set by the clinician)",
        "pulse_width_us": "[us] pulse width at full output level",
        "frequency_hz": "[Hz] pulse rate",
        "ramp_up_s": "[s] rising ramp after heel rise",
        "ramp_down_s": "[s] falling ramp after the extension",
        "extension_s": "[s] stimulation kept on after heel strike (foot lowering)",
        "max_stimulation_s": "[s] a stimulation that no heel strike ends stops after this",
    },
)


class FootDropStimulator(Node):
    """The heel-switch foot-drop stimulator: gait events in, one channel's commands out (the
    timing rules are fes_gait.fes.foot_drop's)."""

    def __init__(self, **kwargs):
        super().__init__("foot_drop_stimulator", **kwargs)
        self.settings = FootDropSettings(**declare_parameters(self, PARAMETERS))
        self.state = FootDropState()
        self.bad_readings = 0
        self.answered_ns = None  # the stamp of the last reading answered
        self.publisher = self.create_publisher(StimulationCommand, COMMAND_TOPIC, RELIABLE)
        self.create_subscription(GaitEvents, GAIT_EVENTS_TOPIC, self._on_events, RELIABLE)
        self.get_logger().info(
            f"drop-foot stimulator on {self.settings.foot}: channel {self.settings.channel} "
            f"({self.settings.muscle}), {self.settings.current_ma:g} mA, "
            f"{self.settings.pulse_width_us:g} us, {self.settings.frequency_hz:g} Hz"
        )

    def _on_events(self, message):
        stamp_ns = nanoseconds_from_stamp(message.header.stamp)
        if stamp_ns == self.answered_ns:
            return
        try:
            reading = readings_from_message(message)[self.settings.foot]
        except (ValueError, KeyError) as error:
            self.bad_readings += 1
            self.get_logger().warning(
                f"{GAIT_EVENTS_TOPIC} reading #{self.bad_readings} not used: {error!r}",
                throttle_duration_sec=1.0,
            )
            return
        t = message.header.stamp.sec + message.header.stamp.nanosec * 1e-9
        self.state, command = foot_drop_step(self.settings, self.state, t, reading.heel_closed)
        self.answered_ns = stamp_ns
        self.publisher.publish(command_message(message.header.stamp, (command,)))


NODE_CLASS = FootDropStimulator


def main(argv=None):
    return run_node(FootDropStimulator, argv)


if __name__ == "__main__":
    sys.exit(main())
