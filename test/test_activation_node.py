"""activation_node across processes: a test process streams moments and plant states (OpenSim
subject01), the node's /muscle/activation equals the library's estimate of the same paired stream;
bad, mismatched and unpaired messages are logged with topic and field, counted, and do not stop the
node."""

import pathlib

import numpy as np
import pytest
from conftest import DATA, SUBJECT01_IK
from ros_processes import ProbeNode, ros_environment, start_node_module

from fes_gait.activation import estimate_series, make_estimator
from fes_gait.activation.walks import opensim_moment_stream
from fes_gait.model.joints import JOINTS

REPO = pathlib.Path(__file__).resolve().parents[1]
CONFIG = REPO / "config" / "activation.yaml"
STEP_NS = 1_000_000  # 1 kHz


class Probe(ProbeNode):
    """Test-side node: publishes /gait/state and /control/moments, records the output."""

    def __init__(self, env):
        from fes_gait_interfaces.msg import ControlMoments, MuscleActivation, PlantState
        from node_common.qos import RELIABLE

        super().__init__(env, "activation_probe")
        reliable = RELIABLE
        self.received = []
        self.node.create_subscription(
            MuscleActivation, "/muscle/activation", self.received.append, reliable
        )
        self.states = self.node.create_publisher(PlantState, "/gait/state", reliable)
        self.moments = self.node.create_publisher(ControlMoments, "/control/moments", reliable)
        self.ControlMoments, self.PlantState = ControlMoments, PlantState

    def wait_for_node(self):
        self.spin_until(
            lambda: (
                self.states.get_subscription_count() > 0
                and self.moments.get_subscription_count() > 0
                and self.node.count_publishers("/muscle/activation") > 0
            ),
            30.0,
            "activation_node",
        )

    def state(self, stamp_ns, angles, names=JOINTS):
        self.states.publish(state_message(self.PlantState, stamp_ns, angles, names))

    def control(self, stamp_ns, moments, names=JOINTS):
        self.moments.publish(control_message(self.ControlMoments, stamp_ns, moments, names))


def state_message(message_type, stamp_ns, angles, names=JOINTS):
    """A PlantState carrying what activation_node reads: joint angles (velocities zero)."""
    message = message_type()
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    message.joint_names, message.joint_angles = list(names), [float(a) for a in angles]
    message.joint_velocities = [0.0] * len(angles)
    return message


def control_message(message_type, stamp_ns, moments, names=JOINTS):
    """A ControlMoments carrying joint moments."""
    message = message_type()
    message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    message.joint_names, message.moments = list(names), [float(m) for m in moments]
    return message


@pytest.fixture
def probe(ros_processes):
    probe = Probe(ros_processes.env)
    yield probe
    probe.close()


def start_node(ros_processes, *overrides):
    return start_node_module(ros_processes, "activation_node.node", CONFIG, *overrides, cwd=REPO)


@pytest.mark.parametrize("strategy", ["thesis", "static_optimisation"])
def test_node_output_equals_the_library_and_survives_bad_messages(ros_processes, probe, strategy):
    walk = opensim_moment_stream(SUBJECT01_IK, DATA / "opensim_std_subject01_InverseDynamics.sto")
    moments = np.nan_to_num(walk.moments[:240])  # the node is given every joint: toe moments 0
    angles = walk.joint_angles[:240]
    stamps = 500_000_000 + STEP_NS * np.arange(angles.shape[0])
    process = start_node(ros_processes, f"strategy:={strategy}")
    probe.wait_for_node()

    bad_moments = {
        40: "nan",
        41: "short",
    }  # steps whose control moments are bad: their states never pair
    bad_state = {80: "missing joint"}  # a state without l_toe: its moments never pair
    good = []
    for k, stamp in enumerate(stamps):
        stamp = int(stamp)
        if k in bad_state:
            probe.state(stamp, angles[k][:-1], names=JOINTS[:-1])
        else:
            probe.state(stamp, angles[k])
        if bad_moments.get(k) == "nan":
            probe.control(stamp, np.where(np.arange(9) == 3, np.nan, moments[k]))
        elif bad_moments.get(k) == "short":
            probe.control(stamp, moments[k][:8], names=JOINTS[:8])
        else:
            probe.control(stamp, moments[k])
        if k == 120:
            probe.control(stamp + STEP_NS // 2, moments[k])  # a stamp no state has: unpaired
        if k not in bad_moments and k not in bad_state:
            good.append(k)
        if k % 20 == 19:  # keep within the reliable queues
            probe.spin_until(
                lambda: len(probe.received) >= len(good) - 5, 20.0, f"outputs up to step {k}"
            )
    probe.spin_until(lambda: len(probe.received) >= len(good), 20.0, "all outputs")

    received = probe.received
    times = [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in received]
    assert times == [
        int(stamps[k]) for k in good
    ]  # stamped with the state's time, bad steps left out
    estimator = make_estimator(strategy=strategy)
    expected = estimate_series(estimator, stamps[good] * 1e-9, angles[good], moments[good])
    first = received[0]
    assert first.strategy == strategy and list(first.muscle_names) == list(
        estimator.muscle_model.names
    )
    assert list(first.group_names) == list(estimator.groups.names) and list(
        first.joint_names
    ) == list(JOINTS)
    assert list(first.muscle_groups) == list(estimator.groups.muscle_group_names())
    np.testing.assert_allclose([m.activation for m in received], expected.activation, atol=1e-12)
    np.testing.assert_allclose([m.excitation for m in received], expected.excitation, atol=1e-12)
    np.testing.assert_allclose(
        [m.group_activation for m in received], expected.group_activation, atol=1e-12
    )
    np.testing.assert_allclose(
        [m.reserve_moments for m in received], expected.reserve_moments, atol=1e-9
    )

    assert process.poll() is None  # still running after the bad messages
    _, _, err = ros_processes.stop(process)
    assert process.returncode == 0
    assert "/control/moments: moments[3]: (r_ankle) must be a finite number, got nan" in err
    assert "/control/moments: joint_names: missing ['l_toe']" in err
    assert "/gait/state: joint_names: missing ['l_toe']" in err
    assert "/gait/state: header.stamp: 0.540000000 s: no partner with this stamp" in err
    assert "/control/moments: header.stamp: 0.580000000 s: no partner with this stamp" in err
    assert "/control/moments: header.stamp: 0.620500000 s: no partner with this stamp" in err


def test_bad_parameters_stop_the_node_with_a_clear_error(ros_processes):
    process = start_node(ros_processes, "strategy:=linear_programming")
    assert process.wait(timeout=60) == 1
    assert (
        "bad parameter: strategy must be one of ('thesis', 'static_optimisation')"
        in process.stderr.read()
    )
    process = start_node(ros_processes, "stratgy:=thesis")
    assert process.wait(timeout=60) == 1
    assert "unknown parameters ['stratgy']" in process.stderr.read()


@pytest.mark.ros  # starts the graph's nodes (test/conftest.py)
def test_a_graph_run_ends_with_zero_rejections_and_zero_callback_failures(tmp_path):
    """Issue 13: a clean run of the shipped graph (shortened to 0.3 s) must end with
    activation_node reporting nothing rejected and no callback failure, counted (its last log line,
    /diagnostics), not hidden behind a throttled warning. The plant's start-up handshake re-offers
    the t = 0 state until the controller answers (and the controller answers each offer): those
    identical repeats are counted as such, not rejected."""
    import subprocess
    import sys

    import yaml

    repo = pathlib.Path(__file__).resolve().parents[1]
    graph = yaml.safe_load((repo / "config" / "graph_subject01.yaml").read_text())
    for node in graph["nodes"]:
        node["params_files"] = [str(repo / "config" / f) for f in node.get("params_files", [])]
        if node["name"] == "gait_sim_node":
            node["parameters"]["duration"] = 0.3
    graph["record"]["output"] = str(tmp_path / "bag")
    path = tmp_path / "graph.yaml"
    path.write_text(yaml.safe_dump(graph))
    env = dict(ros_environment(tmp_path / "log"), FES_GAIT_DATA=str(DATA))
    run = subprocess.run(
        [sys.executable, "-m", "fes_gait.cli", "run", str(path)],
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
        cwd=str(repo),
    )
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    for name in (
        "activation_node",
        "sliding_mode_node",
        "gait_sim_node",
    ):  # every node counting its inputs
        log = (tmp_path / "logs" / f"{name}.log").read_text()
        assert ": 0 messages rejected, 0 callback failures" in log, f"{name}: {log[-3000:]}"
