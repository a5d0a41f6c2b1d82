"""The FES controller nodes across processes, on scripted /gait/events: foot_drop_stimulator and
the example controller (examples/minimal_fes_controller.py) keep the /fes/stimulation contract.

A probe publishes a right-foot heel-switch sequence (stance 0.3 s, swing 0.4 s, stance), one
reading per 10 ms of simulated time, and records the commands each node answers with. The
foot-drop stimulator must be off before heel rise, at full pulse width after its ramp, still on
within the extension after heel strike and off after the falling ramp; the example must stimulate
exactly while the events say the right foot swings. Each command is stamped with its reading.
"""

import pathlib

import pytest
from ros_processes import ProbeNode, start_node_module

REPO = pathlib.Path(__file__).resolve().parents[1]
STEP_S = 0.01
HEEL = [True] * 30 + [False] * 40 + [True] * 50  # rise at 0.30 s, strike at 0.70 s


class EventsProbe(ProbeNode):
    def __init__(self, env):
        from fes_gait_interfaces.msg import GaitEvents, PlantState, StimulationCommand
        from node_common.qos import DEEP_INPUT

        super().__init__(env, "fes_events_probe")
        reliable = DEEP_INPUT  # a probe keeps every message it is sent
        self.commands = []
        self.node.create_subscription(
            StimulationCommand, "/fes/stimulation", self.commands.append, reliable
        )
        self.events = self.node.create_publisher(GaitEvents, "/gait/events", reliable)
        self.states = self.node.create_publisher(PlantState, "/gait/state", reliable)

    def play(self, heel):
        """Publish the sequence once a subscriber listens; wait for one answer per reading."""
        import numpy as np

        from fes_gait.fes.gait_events import FootSwitchConfig, GaitEventsState, update
        from fes_gait_interfaces.msg import PlantState
        from node_common.gait_events import gait_events_message
        from node_common.messages import stamp_from_seconds

        self.spin_until(
            lambda: self.events.get_subscription_count() > 0, 30.0, "the controller node"
        )
        self.spin_for(1.0)
        config, state = FootSwitchConfig(debounce_s=0.0), GaitEventsState()
        phases = []
        for k, closed in enumerate(heel):
            loads = np.array(
                [[300.0 if closed else 0.0, 300.0 if closed else 0.0], [300.0, 300.0]]
            )
            state, readings = update(config, state, k * STEP_S, loads)
            phases.append(readings[0].phase)
            stamp = stamp_from_seconds(k * STEP_S)
            plant = PlantState(joint_names=["r_ankle"], joint_angles=[-0.1])
            plant.header.stamp = stamp
            self.states.publish(plant)
            self.spin_for(0.005)
            self.events.publish(gait_events_message(stamp, readings))
            self.spin_for(0.005)
        self.spin_until(lambda: len(self.commands) >= len(heel), 30.0, "one command per reading")
        return phases


@pytest.fixture
def probe(ros_processes):
    probe = EventsProbe(ros_processes.env)
    yield probe
    probe.close()


def by_time(commands):
    return {
        round(c.header.stamp.sec + c.header.stamp.nanosec * 1e-9, 3): c.channels[0]
        for c in commands
    }


def test_foot_drop_stimulator_node_follows_the_heel_switch(ros_processes, probe):
    start_node_module(
        ros_processes,
        "foot_drop_stimulator.node",
        REPO / "config" / "foot_drop_stimulator.yaml",
        cwd=REPO,
    )
    probe.play(HEEL)
    channels = by_time(probe.commands)
    assert len(channels) == len(HEEL)
    assert channels[0.29].pulse_width_us == 0.0
    assert channels[0.5].pulse_width_us == 300.0 and channels[0.5].current_ma == 60.0
    assert channels[0.5].muscle == "r_tibialis_anterior" and channels[0.5].frequency_hz == 40.0
    assert channels[0.75].pulse_width_us == 300.0  # extension (0.1 s) after heel strike at 0.70 s
    assert 0.0 < channels[0.9].pulse_width_us < 300.0  # falling ramp (0.80-1.00 s)
    assert channels[1.1].pulse_width_us == 0.0


def test_the_example_controller_stimulates_through_the_swing(ros_processes, probe):
    from fes_gait.fes.gait_events import SWING

    ros_processes.python(str(REPO / "examples" / "minimal_fes_controller.py"), cwd=str(REPO))
    phases = probe.play(HEEL)
    channels = by_time(probe.commands)
    for k, phase in enumerate(phases):
        channel = channels[round(k * STEP_S, 3)]
        if phase == SWING:
            assert channel.current_ma == pytest.approx(30.0 + 3.0 * 5.7296, abs=0.01), (
                k
            )  # 0.1 rad plantarflexed
        else:
            assert channel.current_ma == 0.0, k
