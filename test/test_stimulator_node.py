"""stimulator_node across processes: clamped values and counts in /fes/status, rejections of bad
messages, watchdog, fault, services, applied activation, and a clean stop on SIGINT/SIGTERM."""

import math
import pathlib
import signal

import pytest
from ros_processes import ProbeNode, start_node_module

REPO = pathlib.Path(__file__).resolve().parents[1]
CONFIG = REPO / "config" / "stimulator.yaml"


class Probe(ProbeNode):
    """Test-side node: publishes commands, records status and activations."""

    def __init__(self, env, name="stimulator_probe"):
        from node_common.qos import RELIABLE
        from sensor_msgs.msg import JointState
        from std_srvs.srv import Trigger

        from fes_gait_interfaces.msg import MuscleActivation, StimulationCommand, StimulatorStatus

        super().__init__(env, name)
        reliable = RELIABLE
        self.statuses, self.activations = [], []
        self.node.create_subscription(StimulatorStatus, "/fes/status", self.statuses.append, 100)
        self.node.create_subscription(
            JointState, "/fes/applied_activation", self.activations.append, 100
        )
        self.commands = self.node.create_publisher(
            StimulationCommand, "/fes/stimulation", reliable
        )
        self.muscle_activation = self.node.create_publisher(
            MuscleActivation, "/muscle/activation", reliable
        )
        # clients made early: a client made just before its call can lose the first response
        # while the server's reply writer is still being matched
        self.clients = {
            name: self.node.create_client(Trigger, f"/fes/{name}")
            for name in ("arm", "reset", "estop")
        }

    def status_where(self, predicate, what, timeout=10.0, since=None):
        """The latest status matching predicate among those received from `since` (default: from
        now on)."""
        start = len(self.statuses) if since is None else since
        return self.spin_until(
            lambda: next((s for s in reversed(self.statuses[start:]) if predicate(s)), None),
            timeout,
            what,
        )

    def wait_for_node(self, publisher):
        self.spin_until(
            lambda: (
                self.statuses
                and publisher.get_subscription_count() > 0
                and all(c.service_is_ready() for c in self.clients.values())
            ),
            20.0,
            "stimulator_node",
        )

    def call(self, name):
        from std_srvs.srv import Trigger

        future = self.clients[name].call_async(Trigger.Request())
        self.spin_until(future.done, 10.0, f"/fes/{name} response")
        return future.result()


@pytest.fixture
def probe(ros_processes):
    probe = Probe(ros_processes.env)
    yield probe
    probe.close()


def start_node(ros_processes, *overrides):
    return start_node_module(ros_processes, "stimulator_node.node", CONFIG, *overrides, cwd=REPO)


def channel(number, current, width=300.0, frequency=40.0, muscle=""):
    from fes_gait_interfaces.msg import StimulationChannel

    return StimulationChannel(
        channel=number,
        muscle=muscle,
        current_ma=current,
        pulse_width_us=width,
        frequency_hz=frequency,
        pulse_mode=StimulationChannel.MODE_SINGLE,
    )


def command(*channels):
    from fes_gait_interfaces.msg import StimulationCommand

    return StimulationCommand(channels=list(channels))


def test_commands_are_clamped_counted_rejected_and_stopped_by_the_watchdog(ros_processes, probe):
    from fes_gait_interfaces.msg import StimulatorStatus

    process = start_node(ros_processes)
    probe.wait_for_node(probe.commands)
    assert (
        probe.statuses[-1].state == StimulatorStatus.STATE_ARMED
        and probe.statuses[-1].device == "rehastim2"
    )

    # channel 1 (r_tibialis_anterior) asks 200 mA: its own 60 mA cap applies; channel 2 asks a
    # 600 us pulse (device and safety allow 500) and 30.4 mA (the RehaStim 2 takes whole mA)
    sent = 0
    for _ in range(20):
        probe.commands.publish(
            command(channel(1, 200.0, muscle="r_tibialis_anterior"), channel(2, 30.4, width=600.0))
        )
        sent += 1
        probe.spin_for(0.02)
    status = probe.status_where(
        lambda s: s.commands_received == sent, f"{sent} commands counted", since=0
    )
    assert status.state == StimulatorStatus.STATE_STIMULATING
    applied = {c.channel: c for c in status.applied}
    assert len(applied) == 8 and applied[1].muscle == "r_tibialis_anterior"
    assert (applied[1].current_ma, applied[1].pulse_width_us, applied[1].frequency_hz) == (
        60.0,
        300.0,
        40.0,
    )
    assert (applied[2].current_ma, applied[2].pulse_width_us) == (30.0, 500.0)
    assert all(applied[k].current_ma == 0.0 for k in range(3, 9))
    assert (
        status.clamp_count == 2 * sent
    )  # two limit corrections per command; 30.4 -> 30 is a quantisation
    assert status.quantised_count >= sent and status.commands_rejected == 0
    activation = probe.activations[-1]
    assert activation.name[0] == "r_tibialis_anterior" and 0.0 < activation.position[0] < 1.0

    # commands stop: the watchdog (0.2 s) zeroes every channel and says so
    stopped = probe.status_where(
        lambda s: s.watchdog_stops == 1, "watchdog stop", timeout=5.0, since=0
    )
    assert stopped.state == StimulatorStatus.STATE_ARMED and "watchdog" in stopped.last_error
    assert all(c.current_ma == 0.0 for c in stopped.applied)
    probe.spin_until(
        lambda: probe.activations and all(p == 0.0 for p in probe.activations[-1].position),
        what="zero applied activation",
    )

    # a NaN is rejected with a reason naming the topic, channel and field; a second bad command
    # faults
    probe.commands.publish(command(channel(1, math.nan)))
    nan = probe.status_where(lambda s: "rejected #1" in s.last_error, "NaN rejection")
    assert (
        "/fes/stimulation: channels[0] (channel 1).current_ma = nan: not finite" in nan.last_error
    )
    assert nan.state == StimulatorStatus.STATE_ARMED and nan.commands_received == sent
    assert nan.commands_rejected == 1
    probe.commands.publish(command(channel(12, 10.0)))
    fault = probe.status_where(lambda s: s.state == StimulatorStatus.STATE_FAULT, "fault")
    assert "channels[0].channel = 12: not a channel of rehastim2" in fault.last_error

    # services: reset leaves the fault, arm re-arms, and stimulation works again
    assert probe.call("reset").success
    assert probe.call("arm").success
    probe.commands.publish(command(channel(3, 20.0)))
    again = probe.status_where(
        lambda s: s.state == StimulatorStatus.STATE_STIMULATING, "stimulating again"
    )
    assert again.applied[2].current_ma == 20.0

    # SIGTERM: stimulation to zero, a last status, exit 0
    probe.commands.publish(command(channel(3, 20.0)))
    returncode, out, err = ros_processes.stop(process, sig=signal.SIGTERM)
    assert returncode == 0, err
    final = probe.status_where(
        lambda s: s.state == StimulatorStatus.STATE_IDLE, "final idle status", timeout=5.0
    )
    assert all(c.current_ma == 0.0 for c in final.applied)
    assert "SIGTERM: stimulation stopped" in out + err


def test_follow_activation_estop_and_bad_activation_messages(ros_processes, probe):
    from fes_gait_interfaces.msg import MuscleActivation, StimulatorStatus

    process = start_node(ros_processes, "follow_activation:=true", "watchdog_timeout:=2.0")
    probe.wait_for_node(probe.muscle_activation)
    probe.muscle_activation.publish(
        MuscleActivation(
            muscle_names=["r_tibialis_anterior", "r_soleus"],
            activation=[0.5, 0.9],
            group_names=["r_gastrocnemius_medial"],
            group_activation=[0.25],
        )
    )
    status = probe.status_where(
        lambda s: s.state == StimulatorStatus.STATE_STIMULATING, "stimulation from activation"
    )
    assert status.applied[0].pulse_width_us == 300.0 and status.applied[0].frequency_hz == 40.0
    activation = probe.spin_until(
        lambda: next(
            (a for a in reversed(probe.activations) if a.position and a.position[0] > 0), None
        ),
        what="applied activation",
    )
    by_name = dict(zip(activation.name, activation.position))
    # the currents are rounded to whole mA (at most 0.5 mA off at 300 us, slope <= 1.5 / 25.5 per
    # uC)
    assert by_name["r_tibialis_anterior"] == pytest.approx(0.5, abs=0.009)
    assert by_name["r_gastrocnemius_medial"] == pytest.approx(0.25, abs=0.009)

    probe.muscle_activation.publish(
        MuscleActivation(muscle_names=["r_tibialis_anterior"], activation=[0.5, 0.2])
    )
    bad = probe.status_where(lambda s: "rejected #1" in s.last_error, "wrong-length rejection")
    assert "/muscle/activation: activation: 2 values for 1 names" in bad.last_error
    assert bad.state == StimulatorStatus.STATE_STIMULATING  # one bad message holds the outputs

    assert probe.call("estop").success
    probe.status_where(lambda s: s.state == StimulatorStatus.STATE_ESTOP, "e-stop")
    refused = probe.call("arm")
    assert not refused.success and "reset" in refused.message
    probe.muscle_activation.publish(
        MuscleActivation(muscle_names=["r_tibialis_anterior"], activation=[0.8])
    )
    held = probe.status_where(lambda s: "not delivered" in s.last_error, "undelivered command")
    assert held.state == StimulatorStatus.STATE_ESTOP and all(
        c.current_ma == 0.0 for c in held.applied
    )

    returncode, out, err = ros_processes.stop(process, sig=signal.SIGINT)
    assert returncode == 0, err


def test_bad_parameters_stop_the_node_with_a_named_error(ros_processes):
    process = start_node(ros_processes, "device:=rehastim9")
    out, err = process.communicate(timeout=30)
    assert process.returncode == 2
    assert "unknown stimulator device 'rehastim9'" in err


def test_a_burst_is_counted_to_the_last_command_received_or_lost(ros_processes, probe):
    """Issue 13: of a 10,000-command burst only 553-3,573 were counted, the rest dropped silently.
    Now the reader keeps every sample, and what a publisher's own depth-10 history overwrites
    before sending arrives as message-lost events: received + lost = sent."""
    from fes_gait_interfaces.msg import StimulationCommand
    from node_common.qos import SHALLOW

    start_node(ros_processes, "watchdog_timeout:=100.0")
    burst = probe.node.create_publisher(
        StimulationCommand,
        "/fes/stimulation",
        SHALLOW,
    )
    probe.wait_for_node(burst)
    # the publisher seeing the reader does not mean the reader has matched the publisher yet: what
    # a
    # burst overwrites before that is never known to the reader (neither received nor lost)
    probe.spin_until(
        lambda: (
            burst.publish(command(channel(1, 10.0)))
            or any(s.commands_received for s in probe.statuses)
        ),
        20.0,
        "the node to take a first command",
    )
    probe.spin_for(
        1.5
    )  # the first commands still in flight arrive, and a periodic status counts them
    before = probe.statuses[-1]
    sent = 3000 + before.commands_received + before.commands_lost
    for k in range(3000):
        burst.publish(command(channel(1, 10.0 + k % 20)))
    status = probe.status_where(
        lambda s: s.commands_received + s.commands_lost >= sent,
        "every command received or lost",
        timeout=120.0,
        since=0,
    )
    assert (
        status.commands_received + status.commands_lost == sent and status.commands_rejected == 0
    )
    assert status.callback_failures == 0
