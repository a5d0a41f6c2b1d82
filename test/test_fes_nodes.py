"""The FES controller nodes across processes, on scripted /gait/events and /gait/state:
foot_drop_stimulator (heel-switch and tilt triggers) and the example controller
(examples/minimal_fes_controller.py) keep the /fes/stimulation contract.

A probe publishes a right-foot heel-switch sequence (stance 0.3 s, swing 0.4 s, stance), one
reading per 10 ms of simulated time, with states whose right shank tilts forward through the
stance and swings back through the swing, and records the commands each node answers with. The
foot-drop stimulator must be off before its swing trigger (heel rise; the shank's forward tilt),
at full pulse width after its ramp, still on within the extension after its stance trigger and
off after the falling ramp; the example must stimulate exactly while the events say the right foot
swings. Each command is stamped with its reading.
"""

import pathlib

import numpy as np
import pytest
from ros_processes import ProbeNode, start_node_module

from fes_gait.fes.foot_drop import FootDropSettings
from fes_gait.model.joints import COORDINATES, N_COORDINATES, ROOT_DOFS, SEGMENT_INDEX

REPO = pathlib.Path(__file__).resolve().parents[1]
STEP_S = 0.01
HEEL = [True] * 30 + [False] * 40 + [True] * 50  # rise at 0.30 s, strike at 0.70 s
SHANK = ROOT_DOFS + SEGMENT_INDEX["r_shank"]
STANCE_RATE, SWING_RATE = (
    -2.0,
    3.0,
)  # [rad/s] the shank's rotation: forward in stance, back in swing
WIDTH = FootDropSettings().pulse_width_us  # config/foot_drop_stimulator.yaml's


def shank_state(k, heel):
    """(q, qd) at reading k: the right shank from -0.2 rad (knee ahead) rotating forward while the
    heel switch is closed, backward while it is open (tilt trigger: 25 deg forward at 0.12 s, the
    backward turn at 0.70 s, tilted back by 23 deg)."""
    q, qd, angle = np.zeros(N_COORDINATES), np.zeros(N_COORDINATES), -0.2
    for closed in heel[:k]:
        angle += (STANCE_RATE if closed else SWING_RATE) * STEP_S
    q[SHANK], qd[SHANK] = angle, STANCE_RATE if heel[k] else SWING_RATE
    return q, qd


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

    def play(self, heel, listener="events"):
        """Publish the sequence once a subscriber listens (to the `listener` publisher: "events"
        or "states"); wait for one answer per reading."""
        import numpy as np

        from fes_gait.fes.gait_events import FootSwitchConfig, GaitEventsState, update
        from fes_gait_interfaces.msg import PlantState
        from node_common.gait_events import gait_events_message
        from node_common.messages import stamp_from_seconds

        publisher = getattr(self, listener)
        self.spin_until(
            lambda: publisher.get_subscription_count() > 0, 30.0, "the controller node"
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
            plant.coordinate_names = list(COORDINATES)
            plant.position, plant.velocity = (v.tolist() for v in shank_state(k, heel))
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
        "trigger:=heel_switch",
        cwd=REPO,
    )
    probe.play(HEEL)
    channels = by_time(probe.commands)
    assert len(channels) == len(HEEL)
    assert channels[0.29].pulse_width_us == 0.0
    assert channels[0.5].pulse_width_us == WIDTH and channels[0.5].current_ma == 60.0
    assert channels[0.5].muscle == "r_tibialis_anterior" and channels[0.5].frequency_hz == 40.0
    assert channels[0.75].pulse_width_us == WIDTH  # extension (0.1 s) after heel strike at 0.70 s
    assert 0.0 < channels[0.9].pulse_width_us < WIDTH  # falling ramp (0.80-1.00 s)
    assert channels[1.1].pulse_width_us == 0.0


def test_foot_drop_stimulator_node_follows_the_shank_tilt(ros_processes, probe):
    start_node_module(
        ros_processes,
        "foot_drop_stimulator.node",
        REPO / "config" / "foot_drop_stimulator.yaml",
        "trigger:=tilt",
        cwd=REPO,
    )
    probe.play(HEEL, listener="states")
    channels = by_time(probe.commands)
    assert len(channels) == len(HEEL)
    # the shank is tilted forward by 25 deg (0.436 rad) from 0.12 s: the ramp starts there
    assert channels[0.12].pulse_width_us == 0.0 and channels[0.14].pulse_width_us > 0.0
    assert channels[0.25].pulse_width_us == WIDTH  # after the 0.1 s ramp
    assert channels[0.75].pulse_width_us == WIDTH  # extension after the backward turn at 0.70 s
    assert 0.0 < channels[0.9].pulse_width_us < WIDTH and channels[1.1].pulse_width_us == 0.0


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
