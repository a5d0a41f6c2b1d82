"""activation_node: estimated muscle stimulation (thesis 7.4), outside the control loop.

Subscribes /control/moments (ControlMoments) and /gait/state (PlantState), pairs them by header
stamp (the moments answer the state of the same stamp), and publishes /muscle/activation
(MuscleActivation) stamped with the state's time: per muscle the filtered activation and the
excitation that produces it, per group the mean activation, per joint the reserve moment. The
state's joint angles set the muscle geometry. All logic is in fes_gait.activation; parameters are
in config/activation.yaml and docs/activation.md. A bad, stale or unpaired message is logged with
its topic and field and counted; an internal error is logged with its traceback and counted as a
callback failure (never blamed on the message); both counts go out on /diagnostics and in the last
log line. The node keeps running. A /gait/state stamp earlier than the last estimate (a plant
reset) restarts the estimator. A message identical to one already held for its stamp (the plant's
start-up handshake re-offers its initial state until the controller answers, and the controller
answers each offer) is a repeat: counted ("identical repeats ignored"), not rejected.
"""

from rclpy.node import Node

from fes_gait.activation import (
    estimate_step,
    groups_from_mapping,
    initial_estimator_state,
    make_estimator,
)
from fes_gait.activation.groups import load_groups
from fes_gait.activation.pairing import MessageError, StampPairer, values_by_name
from fes_gait.model.joints import JOINTS
from fes_gait.model.muscles import load_muscle_model
from fes_gait.parameters import keyword_defaults, table
from fes_gait_interfaces.msg import ControlMoments, MuscleActivation, PlantState
from node_common.diagnostics import InputHealth
from node_common.parameters import declare_parameters, use_wall_clock
from node_common.runtime import run_node
from fes_gait.topics import ACTIVATION_TOPIC, MOMENTS_TOPIC, STATE_TOPIC
from node_common.qos import DEEP_INPUT, DEEP_OUTPUT

ESTIMATOR_NAMES = {"cutoff_hz": "filter_cutoff_hz", "moment_cutoff_hz": "moment_filter_cutoff_hz"}
PARAMETERS = table(
    {  # defaults: make_estimator's and load_muscle_model's
        **{
            ESTIMATOR_NAMES.get(name, name): default
            for name, default in keyword_defaults(
                make_estimator, exclude=("muscle_model", "groups")
            ).items()
        },
        "muscle_config": "",
        **keyword_defaults(load_muscle_model, exclude=("path", "rigid_tendon_below_ratio")),
        "max_pending": 200,
    },
    {
        "strategy": "thesis (7.4.2, group signals) or static_optimisation (every unit)",
        "moments_include_passive": "true: /control/moments are net (passive muscle moments are "
        "subtracted); false: they are the active part only",
        "fibre_state": "equilibrium (at the last filtered activation) or rigid_tendon",
        "reserve_optimal_moment": "[N m] static optimisation reserve actuators (OpenSim's)",
        "filter_cutoff_hz": "[Hz] causal Butterworth on activations (thesis 3.3.5); 0: off",
        "filter_order": "order of both filters",
        "moment_filter_cutoff_hz": "[Hz] causal Butterworth on the moments first; 0: off",
        "muscle_config": 'muscle parameter file ("": config/muscles_lister2004.yaml)',
        "height_scale": "subject height / 1.75 m (thesis 5.4.3)",
        "force_scale": "multiplies every f_max",
        "max_pending": "unpaired messages kept per topic while waiting for the partner",
    },
)


def _stamp_ns(header):
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


class ActivationNode(Node):
    def __init__(self, **kwargs):
        super().__init__(
            "activation_node", automatically_declare_parameters_from_overrides=True, **kwargs
        )
        # it reads no clock (its estimates carry the state's stamp): no /clock subscription waking
        # it under use_sim_time
        use_wall_clock(self)
        self.failed = False
        self.health = InputHealth(self)
        try:
            self.parameters = declare_parameters(self, PARAMETERS, prefixes=("groups",))
            self.estimator = self._estimator()
        except (ValueError, TypeError, OSError) as error:
            self.get_logger().error(f"bad parameter: {error}")
            self.failed = True
            return
        self.estimator_state = initial_estimator_state(self.estimator)
        self.pairer = StampPairer(("state", "moments"), self._integer("max_pending", minimum=1))
        # one message, its names set once, refilled for every estimate (publish serialises it at
        # once)
        self.message = MuscleActivation(
            strategy=self.estimator.strategy,
            muscle_names=list(self.estimator.muscle_model.names),
            muscle_groups=list(self.estimator.groups.muscle_group_names()),
            group_names=list(self.estimator.groups.names),
            joint_names=list(JOINTS),
        )
        self.publisher = self.create_publisher(MuscleActivation, ACTIVATION_TOPIC, DEEP_OUTPUT)
        self.create_subscription(ControlMoments, MOMENTS_TOPIC, self._on_moments, DEEP_INPUT)
        self.create_subscription(PlantState, STATE_TOPIC, self._on_state, DEEP_INPUT)
        self.get_logger().info(
            f"strategy {self.estimator.strategy}, {len(self.message.group_names)} groups, "
            f"filter {self.estimator.cutoff_hz:g} Hz, moment pre-filter "
            f"{self.estimator.moment_cutoff_hz:g} Hz, "
            f"moments {'net' if self.estimator.moments_include_passive else 'active'}"
        )

    # --- parameters ---------------------------------------------------------------------------
    def on_stop(self, reason):
        self.health.report_stop(reason)

    def _integer(self, name, minimum):
        value = self.parameters[name]
        if value < minimum:
            raise ValueError(f"{name}: must be >= {minimum}, got {value}")
        return value

    def _estimator(self):
        p = self.parameters
        muscle_model = load_muscle_model(
            p["muscle_config"] or None,
            height_scale=p["height_scale"],
            force_scale=p["force_scale"],
        )
        groups_table = {}
        for name, parameter in self.get_parameters_by_prefix("groups").items():
            group_id, _, field = name.partition(".")
            groups_table.setdefault(group_id, {})[field] = parameter.value
        groups = (
            groups_from_mapping(groups_table, muscle_model.names, source="parameters groups.*")
            if groups_table
            else load_groups(muscle_model.names)
        )
        return make_estimator(
            muscle_model,
            groups,
            p["strategy"],
            moments_include_passive=p["moments_include_passive"],
            fibre_state=p["fibre_state"],
            reserve_optimal_moment=p["reserve_optimal_moment"],
            cutoff_hz=p["filter_cutoff_hz"],
            filter_order=self._integer("filter_order", minimum=1),
            moment_cutoff_hz=p["moment_filter_cutoff_hz"],
        )

    # --- input --------------------------------------------------------------------------------
    def _reject(self, topic, field, reason):
        self.health.reject(topic, field, reason)

    def _on_moments(self, message):
        try:
            moments = values_by_name(
                MOMENTS_TOPIC,
                "joint_names",
                message.joint_names,
                "moments",
                message.moments,
                JOINTS,
            )
        except MessageError as error:
            self._reject(error.topic, error.field, error.reason)
            return
        self._offer("moments", _stamp_ns(message.header), moments)

    def _on_state(self, message):
        try:
            angles = values_by_name(
                STATE_TOPIC,
                "joint_names",
                message.joint_names,
                "joint_angles",
                message.joint_angles,
                JOINTS,
            )
        except MessageError as error:
            self._reject(error.topic, error.field, error.reason)
            return
        stamp = _stamp_ns(message.header)
        if self.pairer.last is not None and stamp < self.pairer.last:
            self.get_logger().warning(
                f"{STATE_TOPIC}: header.stamp went back from {self.pairer.last * 1e-9:.6f} s "
                f"to {stamp * 1e-9:.6f} s: the estimator restarts"
            )
            self.pairer.reset()
            self.estimator_state = initial_estimator_state(self.estimator)
        self._offer("state", stamp, angles)

    def _offer(self, source, stamp, values):
        try:
            pairs, dropped = self.pairer.add(source, stamp, values)
        except Exception as error:  # never let one message end the node: count it instead
            self.health.failure(f"pairing a {source} message", error)
            return
        for dropped_source, dropped_stamp, reason in dropped:
            topic = MOMENTS_TOPIC if dropped_source == "moments" else STATE_TOPIC
            self._reject(topic, "header.stamp", f"{dropped_stamp * 1e-9:.9f} s: {reason}")
        self.health.notes["identical repeats ignored"] = self.pairer.repeats
        for pair_stamp, pair in pairs:
            self._estimate(pair_stamp, pair["state"], pair["moments"])

    # --- output -------------------------------------------------------------------------------
    def _estimate(self, stamp, joint_angles, moments):
        try:
            self.estimator_state, estimate = estimate_step(
                self.estimator, self.estimator_state, stamp * 1e-9, joint_angles, moments
            )
        except Exception as error:  # never let one message end the node: count it instead
            self.health.failure(f"estimate at {stamp * 1e-9:.9f} s", error)
            return
        message = self.message
        message.header.stamp.sec, message.header.stamp.nanosec = divmod(stamp, 1_000_000_000)
        message.activation = estimate.activation.tolist()
        message.excitation = estimate.excitation.tolist()
        message.group_activation = estimate.group_activation.tolist()
        message.reserve_moments = estimate.reserve_moments.tolist()
        self.publisher.publish(message)


NODE_CLASS = ActivationNode


def main(argv=None):
    return run_node(NODE_CLASS, argv)


if __name__ == "__main__":
    raise SystemExit(main())
