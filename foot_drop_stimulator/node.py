"""foot_drop_stimulator: the drop-foot stimulator (fes_gait.fes.foot_drop) on ROS 2.

Its sensor is its `trigger`: with "heel_switch" it subscribes /gait/events (GaitEvents: the heel
switch of the stimulated foot), with "tilt" /gait/state (PlantState: the shank's angle and rate,
what a tilt sensor on the shank measures). On every reading it publishes /fes/stimulation
(StimulationCommand, stamped with the reading's stamp) with its one channel, once per reading (the
plant's start-up handshake may offer its first reading again: the repeat is not answered, so the
stimulator takes one command per control step). Parameters: the fields of FootDropSettings
(config/foot_drop_stimulator.yaml lists them with their sources). A malformed reading is counted
and logged with its topic, and the channel keeps its last level (the stimulator's watchdog stops
it if readings stop).
"""

import sys

import numpy as np
from fes_gait_interfaces.msg import GaitEvents, PlantState, StimulationCommand
from rclpy.node import Node

from fes_gait.fes.foot_drop import FootDropSettings, FootDropState, foot_drop_step, trigger_stance
from fes_gait.model.joints import COORDINATES
from fes_gait.parameters import dataclass_defaults, table
from node_common.gait_events import readings_from_message
from node_common.parameters import declare_parameters
from node_common.messages import nanoseconds_from_stamp
from node_common.runtime import run_node
from node_common.stimulation import command_message
from fes_gait.topics import COMMAND_TOPIC, GAIT_EVENTS_TOPIC, STATE_TOPIC
from node_common.qos import RELIABLE

PARAMETERS = table(
    dataclass_defaults(FootDropSettings),
    {  # defaults: FootDropSettings
        "foot": "the stimulated side: the shoe with the heel switch, the shank with the tilt "
        "sensor (r_foot or l_foot)",
        "trigger": "heel_switch (ODFS: /gait/events) or tilt (WalkAide: the shank on /gait/state)",
        "channel": "stimulator channel (from 1; the stimulator's channel map names its muscle)",
        "muscle": "the stimulated muscle (common peroneal nerve: tibialis anterior)",
        "current_ma": "[mA] current held while stimulating (set by the clinician)",
        "pulse_width_us": "[us] pulse width at full output level",
        "frequency_hz": "[Hz] pulse rate",
        "ramp_up_s": "[s] rising ramp after heel rise",
        "ramp_down_s": "[s] falling ramp after the extension",
        "extension_s": "[s] stimulation kept on after heel strike (foot lowering)",
        "max_stimulation_s": "[s] a stimulation that no heel strike ends stops after this",
        "tilt_on_deg": "[deg] tilt: forward shank tilt (knee ahead) that starts stimulation",
        "tilt_on_rate_dps": "[deg/s] tilt: with the shank rotating forward at least this fast",
        "tilt_off_deg": "[deg] tilt: backward tilt after which the forward turn ends swing",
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
        if self.settings.trigger == "tilt":
            self.create_subscription(PlantState, STATE_TOPIC, self._on_state, RELIABLE)
        else:
            self.create_subscription(GaitEvents, GAIT_EVENTS_TOPIC, self._on_events, RELIABLE)
        self.get_logger().info(
            f"drop-foot stimulator on {self.settings.foot} ({self.settings.trigger} trigger): "
            f"channel {self.settings.channel} "
            f"({self.settings.muscle}), {self.settings.current_ma:g} mA, "
            f"{self.settings.pulse_width_us:g} us, {self.settings.frequency_hz:g} Hz"
        )

    def _on_events(self, message):
        try:
            heel = readings_from_message(message)[self.settings.foot].heel_closed
        except (ValueError, KeyError) as error:
            return self._refuse(GAIT_EVENTS_TOPIC, error)
        self._answer(message.header.stamp, heel, None, None)

    def _on_state(self, message):
        try:
            index = [list(message.coordinate_names).index(name) for name in COORDINATES]
            q, qd = (
                np.asarray(values, dtype=float)[index]
                for values in (message.position, message.velocity)
            )
        except (ValueError, IndexError) as error:
            return self._refuse(STATE_TOPIC, error)
        self._answer(message.header.stamp, None, q, qd)

    def _refuse(self, topic, error):
        self.bad_readings += 1
        self.get_logger().warning(
            f"{topic} reading #{self.bad_readings} not used: {error!r}",
            throttle_duration_sec=1.0,
        )

    def _answer(self, stamp, heel, q, qd):
        stamp_ns = nanoseconds_from_stamp(stamp)
        if stamp_ns == self.answered_ns:
            return
        try:
            stance = trigger_stance(self.settings, self.state.stance, heel, q, qd)
        except ValueError as error:
            return self._refuse(STATE_TOPIC, error)
        t = stamp.sec + stamp.nanosec * 1e-9
        self.state, command = foot_drop_step(self.settings, self.state, t, stance)
        self.answered_ns = stamp_ns
        self.publisher.publish(command_message(stamp, (command,)))


NODE_CLASS = FootDropStimulator


def main(argv=None):
    return run_node(FootDropStimulator, argv)


if __name__ == "__main__":
    sys.exit(main())
