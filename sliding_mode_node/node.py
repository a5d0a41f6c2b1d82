"""sliding_mode_node: the thesis 7.3 sliding-mode law through inverse dynamics, event-driven.

It has no timer of its own: each /gait/state is answered with /control/moments stamped with that
state's stamp, the reference looked up (interpolated) at that stamp from the streamed
/gait/reference samples; a state ahead of the stream is answered when the stream reaches it. Its
own model scales to the reference's subject (ReferenceSummary model_mass / model_height) unless its
parameters fix mass and height. A message that cannot be used is logged with its topic and field
and counted; it never ends the node.
"""

from fes_gait_interfaces.msg import ControlMoments
from rclpy.node import Node

from fes_gait.control import config
from fes_gait.control.stream_controller import StreamController
from fes_gait.model.joints import COORDINATES, JOINTS, RESIDUALS
from fes_gait.parameters import UNSET, Parameter, table
from node_common.control_stream import (
    ReferenceInbox,
    subject_scaling,
    subscribe_reference_stream,
)
from node_common.parameters import declare_parameters, use_wall_clock
from node_common.diagnostics import InputHealth
from node_common.runtime import run_node
from fes_gait.topics import MOMENTS_TOPIC, STATE_TOPIC
from node_common.qos import DEEP_OUTPUT

DESCRIPTIONS = {  # defaults: control.config.CONTROLLER_DEFAULTS; the law: config/controller.yaml
    "model_params": 'the controller\'s skeleton YAML ("": config/model_lister2004.yaml)',
    "mass": "[kg] subject scaling of the controller's model (0: the reference's subject)",
    "height": "[m] subject scaling of the controller's model (0: the reference's subject)",
    "mass_factor": "then x segment masses (plant-model mismatch)",
    "length_factor": "then x segment lengths",
    "lam": "[1/s] sliding surface s = lam e + e' (thesis 7.3)",
    "rho": "[rad/s^2] (m/s^2 on the root) switching gain",
    "phi": "[1/s] error dynamics gain",
    "switching": "saturation, sign (the thesis's) or super_twisting",
    "boundary_layer": "[rad/s] (m/s on the root) width of the saturation",
    "rate_hz": "[Hz] control rate (the plant holds each output)",
    "moment_limit_joints": 'joints with a moment limit ([""]: none)',
    "moment_limits": "[N m] the limits, parallel to moment_limit_joints",
    "passive_damping": "subtract the model's joint damping in the inverse dynamics",
    "passive_ligaments": "subtract the model's ligaments in the inverse dynamics",
    "contact_loads": "predicted (the contact loads along the reference) or sensed (the plant's)",
    "ground": "model (the plant's contact model: loads from contact_loads), measured or none",
}
PER_COORDINATE = [
    name for name, default in config.CONTROLLER_DEFAULTS.items() if isinstance(default, dict)
]
PARAMETERS = {
    **table(
        {
            name: default
            for name, default in config.CONTROLLER_DEFAULTS.items()
            if name not in PER_COORDINATE
        }
        | {"ground": "model"},
        DESCRIPTIONS,
    ),
    **{
        # one double per coordinate: ROS parameters have no maps
        f"{name}.{coordinate}": Parameter(
            "double",
            config.CONTROLLER_DEFAULTS[name].get(coordinate, UNSET),
            f"{name.removesuffix('_per_coordinate')} of {coordinate} (unset: the scalar)",
        )
        for name in PER_COORDINATE
        for coordinate in COORDINATES
    },
}


def per_coordinate(values, name):
    """{coordinate: value} of the per-coordinate gains that are set
    (`rho_per_coordinate.root_x`)."""
    return {
        coordinate: values[f"{name}.{coordinate}"]
        for coordinate in COORDINATES
        if f"{name}.{coordinate}" in values
    }


class SlidingModeNode(Node):
    def __init__(self, **kwargs):
        super().__init__("sliding_mode_node", **kwargs)
        use_wall_clock(self)  # it never reads a clock: its answers carry the state's stamp
        values = declare_parameters(self, PARAMETERS)
        self.ground = values.pop("ground")
        self.values = {
            name: per_coordinate(values, name) if name in PER_COORDINATE else values[name]
            for name in config.CONTROLLER_DEFAULTS
        }
        self.failed = False
        self.controller = None
        self.health = InputHealth(
            self
        )  # rejected messages, counted: /diagnostics and the last log line
        self.inbox = ReferenceInbox(self._on_state, self._reject)
        self.publisher = self.create_publisher(ControlMoments, MOMENTS_TOPIC, DEEP_OUTPUT)
        # one message, its names set once, refilled for every answer (publish serialises it at
        # once): building a message per step cost as much as filling it (docs/ros_timing.md)
        self.command = ControlMoments(
            joint_names=list(JOINTS),
            residual_names=list(RESIDUALS),
            coordinate_names=list(COORDINATES),
        )
        subscribe_reference_stream(self, self.inbox, self._on_summary)

    def _on_summary(self, summary):
        if self.controller is not None:
            return
        try:
            model = config.controller_from_parameters(
                self.values,
                "sliding_mode_node parameters",
                **subject_scaling(summary),
            )
            self.controller = StreamController(model, self.ground)
        except ValueError as error:
            self.get_logger().error(f"cannot build the controller: {error}")
            self.failed = True
            return
        self.get_logger().info(
            f"controller ready: ground {self.ground}, model {model.skeleton.source}"
        )
        self.inbox.start(self.controller)

    def _on_state(self, message):
        inputs = self.inbox.state_inputs(message)
        if inputs is None:
            return
        try:
            output = self.controller.answer_inputs(inputs)
        except ValueError as error:
            self._reject(STATE_TOPIC, error)
            return
        command = self.command
        command.header = message.header
        command.moments = output.joint_moments.tolist()
        command.residuals = output.residuals.tolist()
        command.position_error = output.error.tolist()
        command.velocity_error = output.error_rate.tolist()
        command.sliding_variable = output.sliding.tolist()
        self.publisher.publish(command)

    def _reject(self, topic, error):
        self.health.reject(topic, "content", str(error))

    def on_stop(self, reason):
        self.health.report_stop(reason)


NODE_CLASS = SlidingModeNode


def main(argv=None):
    return run_node(SlidingModeNode, argv)


if __name__ == "__main__":
    import sys

    sys.exit(main())
