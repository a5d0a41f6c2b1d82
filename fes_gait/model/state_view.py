"""What a running plant shows of itself: `StateView`, the joint angles, contacts and muscle
values of one PlantSession state as the plant node publishes them, and `stick_figure_lines`, the
segments of the stick figure in the world frame.

Split from `session` (inputs, fallbacks, advancing) because reading a state out is separate from
driving the plant.
"""

import functools

import numpy as np

from fes_gait.model import muscles, skeleton
from fes_gait.model.joints import COORDINATES, JOINTS, ROOT_DOFS, SEGMENT_INDEX, joint_angles

FEET = ("r_foot", "l_foot")  # the order of a state's ground reactions (and of the buffer's)
# (segment, from point, to point) in the segment frame is computed from joint offsets
STICK_FIGURE = (
    ("body", "lumbar"),
    ("pelvis", "r_hip"),
    ("pelvis", "l_hip"),
    ("r_thigh", "r_knee"),
    ("r_shank", "r_ankle"),
    ("r_foot", "r_toe"),
    ("l_thigh", "l_knee"),
    ("l_shank", "l_ankle"),
    ("l_foot", "l_toe"),
)


class StateView:
    """What the plant publishes about its current state. q, qd, grf and the commanded joint_moments
    are taken when the view is made; the derived values (joint angles and centres, the muscles'
    activation, lengths and forces) are computed on first use, so that a reader that needs q and qd
    only (the library loop) does not pay for the muscle geometry."""

    coordinate_names = COORDINATES
    joint_names = JOINTS
    foot_names = FEET

    def __init__(self, model, state, grf, joint_moments):
        self._model, self._state = model, state
        self.q, self.qd, self.grf, self.joint_moments = state.q, state.qd, grf, joint_moments

    @functools.cached_property
    def joint_angles(self):
        return joint_angles(self.q[ROOT_DOFS:])

    @functools.cached_property
    def joint_velocities(self):
        return joint_angles(self.qd[ROOT_DOFS:])

    @functools.cached_property
    def joint_positions(self):
        """(9, 2) joint centres in the world [m]."""
        return skeleton.joint_positions(self._model.skeleton, self.q)

    @functools.cached_property
    def foot_contact(self):
        return np.abs(self.grf[:, 1]) > 0.0

    @property
    def _has_muscles(self):
        return self._model.muscle_model is not None and self._state.muscle_state is not None

    @property
    def muscle_names(self):
        return tuple(self._model.muscle_model.names) if self._has_muscles else ()

    @property
    def muscle_activation(self):
        return np.asarray(self._state.muscle_state.activation) if self._has_muscles else None

    @functools.cached_property
    def muscle_length(self):
        if not self._has_muscles:
            return None
        return muscles.musculotendon_geometry(self._model.muscle_model, self.joint_angles)[0]

    @functools.cached_property
    def muscle_force(self):
        if not self._has_muscles:
            return None
        forces = self._state.muscle_forces
        return forces if forces is not None else np.zeros(len(self._model.muscle_model.names))


def stick_figure_lines(session):
    """Segment lines [(start (2,), end (2,)), ...] in the thesis frame for the current pose."""
    model = session.model.skeleton
    q = session.state.q
    origins = skeleton.segment_origins(model, q)
    joints = skeleton.joint_positions(model, q)
    lines = []
    for segment, joint in STICK_FIGURE:
        lines.append((origins[SEGMENT_INDEX[segment]], joints[JOINTS.index(joint)]))
    for toe in (
        "r_toe",
        "l_toe",
    ):  # toe segment: from the toe joint to its farthest contact element
        points = model.contact.element_points[model.contact.element_segments == SEGMENT_INDEX[toe]]
        tip = points[np.argmax(points[:, 0])]
        lines.append((origins[SEGMENT_INDEX[toe]], skeleton.point_position(model, q, toe, tip)))
    return lines
