"""stimulator_node composed in one process with activation_node (node_common.composed): it follows
the composed activation node, and every way the shared runtime ends (SIGINT, another node failing)
sets every channel to zero and publishes a final status first; bad parameters exit 2 naming the
node. Also, in process: a failing stimulator callback is logged and the node goes on, and a failing
watchdog latches an e-stop."""

import shlex
import signal

import numpy as np
import pytest
from conftest import DATA, SUBJECT01_IK
from ros_processes import unique_domain_id
from test_activation_node import control_message, state_message
from test_stimulator_node import CONFIG, REPO, Probe, channel, command

from fes_gait.activation.walks import opensim_moment_stream

pytestmark = pytest.mark.ros  # starts ROS 2 (test/conftest.py)

ACTIVATION_CONFIG = REPO / "config" / "activation.yaml"
STEP_NS = 1_000_000


class ComposedProbe(Probe):
    """The stimulator probe plus the activation node's inputs (/gait/state, /control/moments)."""

    def __init__(self, env):
        from node_common.qos import RELIABLE

        from fes_gait_interfaces.msg import ControlMoments, PlantState

        super().__init__(env)
        reliable = RELIABLE
        self.states = self.node.create_publisher(PlantState, "/gait/state", reliable)
        self.moments = self.node.create_publisher(ControlMoments, "/control/moments", reliable)
        self.ControlMoments, self.PlantState = ControlMoments, PlantState

    def step(self, stamp_ns, angles, moments):
        self.states.publish(state_message(self.PlantState, stamp_ns, angles))
        self.moments.publish(control_message(self.ControlMoments, stamp_ns, moments))


@pytest.fixture
def probe(ros_processes):
    probe = ComposedProbe(ros_processes.env)
    yield probe
    probe.close()


def start_composed(ros_processes, stimulator_overrides=(), activation_overrides=()):
    def ros_args(params_file, overrides):
        return shlex.join(
            [
                "--ros-args",
                "--params-file",
                str(params_file),
                *[a for o in overrides for a in ("-p", o)],
            ]
        )

    ros_processes.env["PYTHONPATH"] = str(REPO)
    return ros_processes.python(
        "-m",
        "node_common.composed",
        "--node",
        "stimulator_node",
        ros_args(CONFIG, stimulator_overrides),
        "--node",
        "activation_node",
        ros_args(ACTIVATION_CONFIG, activation_overrides),
        cwd=str(REPO),
    )


def test_composed_stimulator_follows_activation_and_stops_stimulation_on_sigint(
    ros_processes, probe
):
    from fes_gait_interfaces.msg import StimulatorStatus

    process = start_composed(ros_processes, ["follow_activation:=true", "watchdog_timeout:=5.0"])
    probe.wait_for_node(probe.muscle_activation)
    probe.spin_until(
        lambda: (
            probe.states.get_subscription_count() > 0
            and probe.moments.get_subscription_count() > 0
        ),
        30.0,
        "activation_node",
    )

    # stance of subject01 (ankle plantarflexion, knee extension moments): activation_node's
    # /muscle/activation drives the stimulator in the same process
    walk = opensim_moment_stream(SUBJECT01_IK, DATA / "opensim_std_subject01_InverseDynamics.sto")
    moments, angles = np.nan_to_num(walk.moments), walk.joint_angles
    for k in range(100, 400, 5):
        probe.step(500_000_000 + STEP_NS * k, angles[k], moments[k])
        probe.spin_for(0.005)
    stimulating = probe.status_where(
        lambda s: (
            s.state == StimulatorStatus.STATE_STIMULATING
            and any(c.current_ma > 0 for c in s.applied)
        ),
        "stimulation from the composed activation node",
        since=0,
    )
    assert stimulating.commands_received > 0 and stimulating.commands_rejected == 0

    returncode, out, err = ros_processes.stop(process, sig=signal.SIGINT)
    assert returncode == 0, err
    final = probe.status_where(
        lambda s: s.state == StimulatorStatus.STATE_IDLE, "final idle status", timeout=5.0
    )
    assert len(final.applied) == 8 and all(c.current_ma == 0.0 for c in final.applied)
    assert "SIGINT: stimulation stopped" in out + err


def test_another_node_failing_ends_the_process_after_stimulation_is_stopped(ros_processes):
    process = start_composed(ros_processes, activation_overrides=["strategy:=linear_programming"])
    out, err = process.communicate(timeout=60)
    assert process.returncode == 1, err
    assert "bad parameter: strategy must be one of" in err
    assert "failed: stimulation stopped" in err


def test_bad_stimulator_parameters_exit_2_naming_the_node_when_composed(ros_processes):
    process = start_composed(ros_processes, ["device:=rehastim9"])
    out, err = process.communicate(timeout=60)
    assert process.returncode == 2
    assert (
        "stimulator_node: bad parameters:" in err
        and "unknown stimulator device 'rehastim9'" in err
    )
    assert "Traceback" not in err


def test_a_failing_callback_is_logged_and_the_stimulator_goes_on(tmp_path, monkeypatch, capfd):
    import rclpy
    from rclpy.context import Context
    from std_srvs.srv import Trigger

    import node_common.stimulation as stimulator
    from stimulator_node.node import StimulatorNode

    monkeypatch.setenv("ROS_LOG_DIR", str(tmp_path / "ros_log"))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")

    def broken(*args, **kwargs):
        raise RuntimeError("broken transition")

    context = Context()
    rclpy.init(context=context, domain_id=unique_domain_id())
    node = StimulatorNode(context=context, cli_args=["--ros-args", "--params-file", str(CONFIG)])
    monkeypatch.setattr(
        stimulator.stim, "arm", broken
    )  # looked up at each call: after start-up arms
    try:
        arm = next(s for s in node.services if s.srv_name == "/fes/arm")
        response = arm.callback(Trigger.Request(), Trigger.Response())
        assert (
            not response.success
            and "internal error RuntimeError('broken transition')" in response.message
        )
        assert node.state.mode == stimulator.stim.Mode.ARMED  # a failing service changes nothing
        node._on_command(command(channel(1, 20.0)))
        assert node.state.delivering
        monkeypatch.setattr(stimulator.stim, "tick", broken)
        watchdog = list(node.timers)[0]  # the first timer made
        watchdog.callback()  # does not raise, but the stimulator can no longer guard itself
        assert node.state.mode == stimulator.stim.Mode.ESTOP
        assert not node.state.delivering  # every channel off
        assert "watchdog failed (RuntimeError('broken transition'))" in node.state.last_error
        assert (
            node.callback_failures == 2
        )  # the service's and the watchdog's, counted in the status
        monkeypatch.undo()
        reset = next(s for s in node.services if s.srv_name == "/fes/reset")
        assert reset.callback(Trigger.Request(), Trigger.Response()).success
        watchdog.callback()  # the node works again once the fault is gone and the e-stop is reset
        assert node.state.mode == stimulator.stim.Mode.IDLE
    finally:
        node.destroy_node()
        context.try_shutdown()
    err = capfd.readouterr().err
    assert "_on_watchdog failed: RuntimeError('broken transition')" in err and "Traceback" in err
    assert "/fes/arm failed: RuntimeError('broken transition')" in err
