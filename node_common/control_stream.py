"""The reference side of a node that answers /gait/state from the streamed /gait/reference
(sliding_mode_node, fes_controller_node): one mapping of message fields for
fes_gait.control.stream_controller.StreamController, and one rule for what arrives early."""

import numpy as np
from fes_gait_interfaces.msg import GaitReference, PlantState, ReferenceSummary

from fes_gait.control.stream_controller import ReferenceNotYet, StreamInputError
from fes_gait.topics import REFERENCE_SUMMARY_TOPIC, REFERENCE_TOPIC, STATE_TOPIC
from node_common.messages import nanoseconds_from_stamp
from node_common.qos import LATCHED, REFERENCE_QOS, RELIABLE


def reference_fields(message):
    """The arguments of StreamController.take_reference for a GaitReference message."""
    grf = None
    if message.foot_names:
        grf = (
            list(message.foot_names),
            message.grf_force_x,
            message.grf_force_y,
            message.grf_cop_x,
            message.grf_free_moment,
        )
    contact_loads = (
        list(message.contact_segment_names),
        message.contact_force_x,
        message.contact_force_y,
        message.contact_moment,
    )
    return (
        nanoseconds_from_stamp(message.header.stamp),
        message.coordinate_names,
        message.position,
        message.velocity,
        message.acceleration,
        grf,
        contact_loads,
    )


def state_fields(message):
    """The arguments of StreamController.inputs / answer for a PlantState message (grf NaN if it
    has none)."""
    grf = (
        np.column_stack([message.grf_force_x, message.grf_force_y, message.grf_cop_x])
        if len(message.grf_force_x) == 2
        else np.full((2, 3), np.nan)
    )
    return (
        nanoseconds_from_stamp(message.header.stamp),
        message.coordinate_names,
        message.position,
        message.velocity,
        message.joint_names,
        message.joint_position_x,
        message.joint_position_y,
        grf,
    )


class ReferenceInbox:
    """Reference samples held until the summary gives the StreamController (`start`), and a state
    ahead of the stream held until the stream reaches it, then handed to `answer(message)` again.
    reject(topic, error) counts and logs what cannot be used."""

    def __init__(self, answer, reject):
        self.answer, self.reject = answer, reject
        self.stream = None
        self.pending = []
        self.waiting = None

    def start(self, stream):
        self.stream = stream
        pending, self.pending = self.pending, []
        for message in pending:
            self.take_reference(message)

    def take_reference(self, message):
        if self.stream is None:
            self.pending.append(message)  # the summary (and so the model) comes first or soon
            return
        try:
            self.stream.take_reference(*reference_fields(message))
        except StreamInputError as error:
            self.reject(REFERENCE_TOPIC, error)
            return
        if self.waiting is not None and self.stream.covers(
            nanoseconds_from_stamp(self.waiting.header.stamp)
        ):
            waiting, self.waiting = self.waiting, None
            self.answer(waiting)

    def state_inputs(self, message):
        """The StateInputs of a /gait/state, or None: refused (counted), or held for the
        reference."""
        if self.stream is None:
            self.reject(STATE_TOPIC, "no /gait/reference/summary yet: the controller has no model")
            return None
        try:
            return self.stream.inputs(*state_fields(message))
        except ReferenceNotYet:
            self.waiting = message  # answered as soon as the player's stream reaches it
        except (StreamInputError, ValueError) as error:
            self.reject(STATE_TOPIC, error)
        return None


def subscribe_reference_stream(node, inbox, on_summary):
    """Subscribe `node` to what a stream-answering node reads: the latched reference summary
    (`on_summary` builds its controller), the streamed reference (into `inbox`) and the plant
    state (answered through the inbox's `answer`)."""
    node.create_subscription(ReferenceSummary, REFERENCE_SUMMARY_TOPIC, on_summary, LATCHED)
    node.create_subscription(GaitReference, REFERENCE_TOPIC, inbox.take_reference, REFERENCE_QOS)
    node.create_subscription(PlantState, STATE_TOPIC, inbox.answer, RELIABLE)


def subject_scaling(summary):
    """The subject a ReferenceSummary names, as the controller loaders' keyword arguments (a 0
    mass or height: not given, the model's own)."""
    return {
        "subject_mass": summary.model_mass or None,
        "subject_height": summary.model_height or None,
    }
