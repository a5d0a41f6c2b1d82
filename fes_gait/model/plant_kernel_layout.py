"""The compiled plant's array layout, stated once: what `plant_kernel.simulate_kernel` takes and
writes. `pack_model` writes the model vectors, `unpack_model` and `split_outputs` read them; the
entries of the options vector and the columns of the hold table are named here too.

* model floats: the parts FLOAT_PARTS in that order, each raveled: segment offsets (S, 2),
  centres of mass (S, 2), masses (S), inertias (S), gravity (2), options (N_OPTIONS; the entries
  DAMPING_ON ... FALL_HEIGHT), range-of-motion table (9, passive.N_STOP_COLUMNS;
  passive.range_of_motion_table), hold table (9, 3; HOLD_TARGET, HOLD_STIFFNESS, HOLD_DAMPING),
  contact element points (E, 2), contact law (contact.N_LAW), muscle joint table (9, 6), muscle
  point floats (P, 5), muscle table (M, muscle_curves.N_TABLE), contraction constants
  (muscle_curves.N_CONSTANTS);
* model ints: the counts S, E, M, P; the start of every float part (len(FLOAT_PARTS) + 1 entries)
  and of every int part (len(INT_PARTS) + 1); then the parts INT_PARTS: segment parents (S),
  element index (E, 2: segment, foot 0 right / 1 left), muscle path start (M + 1), muscle point
  ints (P, MUSCLE_INT_COLUMNS);
* outputs (one vector the caller allocates, output_bounds): q (12), qd (12), foot reactions (2, 3:
  F_x, F_y, CoP x), muscle state at t + dt (3, M), muscle forces at t (M), muscle joint moments
  (9).

Its own module, beside `plant_kernel` (the arithmetic that reads it) and `compiled_plant` (the
object that packs a PlantModel into it), so that the one statement of the layout sits with the
code that writes and reads it and nothing else.
"""

import numpy as np
from numba import njit

from fes_gait.model import muscle_curves, muscle_geometry, passive
from fes_gait.model.joints import N_COORDINATES, N_JOINTS

# entries of the options vector (flags are 0.0 / 1.0)
(
    DAMPING_ON,
    LIGAMENTS_ON,
    CONTACT_ON,
    MEASURED_GROUND_ON,
    MUSCLES_ON,
    ACTIVE_MUSCLE_FORCES_ONLY,
    JOINT_DAMPING,
    MAX_LINEAR_SPEED,
    MAX_ANGULAR_SPEED,
    FALL_HEIGHT,
) = range(10)
N_OPTIONS = 10
MUSCLE_INT_COLUMNS = (
    muscle_geometry.MOVED_BY + muscle_geometry.MAX_CHAIN
)  # muscle_geometry point int table
# columns of the hold table (9, 3)
HOLD_TARGET, HOLD_STIFFNESS, HOLD_DAMPING = range(3)
# the parts of the model vectors, in their order
FLOAT_PARTS = (
    "segment_offsets",
    "segment_coms",
    "segment_masses",
    "segment_inertias",
    "gravity",
    "options",
    "ligament_table",
    "hold",
    "element_points",
    "contact_law",
    "muscle_joints",
    "muscle_floats",
    "muscle_table",
    "muscle_constants",
)
INT_PARTS = ("segment_parents", "element_index", "muscle_path_start", "muscle_ints")
N_COUNTS = 4
FLOAT_STARTS = N_COUNTS
INT_STARTS = FLOAT_STARTS + len(FLOAT_PARTS) + 1
HEADER = INT_STARTS + len(INT_PARTS) + 1


def pack_model(
    parents,
    offsets,
    coms,
    masses,
    inertias,
    gravity,
    options,
    ligament_table,
    hold,
    element_index,
    element_points,
    law,
    muscle_joints,
    muscle_floats,
    muscle_ints,
    muscle_path_start,
    muscle_table,
    muscle_constants,
):
    """The model arrays (step_core's argument order) as the float and int vectors of the layout
    (module docstring): 2 kernel arguments instead of 18, about 1 us less numba dispatch a step."""
    float_parts = [
        np.ravel(a)
        for a in (
            offsets,
            coms,
            masses,
            inertias,
            gravity,
            options,
            ligament_table,
            hold,
            element_points,
            law,
            muscle_joints,
            muscle_floats,
            muscle_table,
            muscle_constants,
        )
    ]
    int_parts = [np.ravel(a) for a in (parents, element_index, muscle_path_start, muscle_ints)]
    float_starts = np.cumsum([0] + [a.size for a in float_parts])
    int_starts = HEADER + np.cumsum([0] + [a.size for a in int_parts])
    counts = [
        parents.shape[0],
        element_index.shape[0],
        muscle_table.shape[0],
        muscle_floats.shape[0],
    ]
    floats = np.concatenate(float_parts).astype(np.float64)
    ints = np.concatenate([counts, float_starts, int_starts, *int_parts]).astype(np.int64)
    return floats, ints


@njit(cache=True)
def unpack_model(floats, ints):
    """Views of pack_model's vectors, in step_core's argument order."""
    n_segments, n_elements, n_muscles, n_points = ints[0], ints[1], ints[2], ints[3]
    f = ints[FLOAT_STARTS:INT_STARTS]
    i = ints[INT_STARTS:HEADER]
    parents = ints[i[0] : i[1]]
    element_index = ints[i[1] : i[2]].reshape((n_elements, 2))
    muscle_path_start = ints[i[2] : i[3]]
    muscle_ints = ints[i[3] : i[4]].reshape((n_points, MUSCLE_INT_COLUMNS))
    return (
        parents,
        floats[f[0] : f[1]].reshape((n_segments, 2)),
        floats[f[1] : f[2]].reshape((n_segments, 2)),
        floats[f[2] : f[3]],
        floats[f[3] : f[4]],
        floats[f[4] : f[5]],
        floats[f[5] : f[6]],
        floats[f[6] : f[7]].reshape((N_JOINTS, passive.N_STOP_COLUMNS)),
        floats[f[7] : f[8]].reshape((N_JOINTS, 3)),
        element_index,
        floats[f[8] : f[9]].reshape((n_elements, 2)),
        floats[f[9] : f[10]],
        floats[f[10] : f[11]].reshape((N_JOINTS, 6)),
        floats[f[11] : f[12]].reshape((n_points, 5)),
        muscle_ints,
        muscle_path_start,
        floats[f[12] : f[13]].reshape((n_muscles, muscle_curves.N_TABLE)),
        floats[f[13] : f[14]],
    )


@njit(cache=True)
def output_bounds(n_muscles):
    """Start and end of each output part (module docstring): q, qd, reactions, muscle state,
    forces, moments."""
    n = N_COORDINATES
    return (
        0,
        n,
        2 * n,
        2 * n + 6,
        2 * n + 6 + 3 * n_muscles,
        2 * n + 6 + 4 * n_muscles,
        2 * n + 6 + 4 * n_muscles + N_JOINTS,
    )


@njit(cache=True)
def split_outputs(out, n_muscles):
    """Views of the output vector in output_bounds' order, shaped."""
    b = output_bounds(n_muscles)
    return (
        out[b[0] : b[1]],
        out[b[1] : b[2]],
        out[b[2] : b[3]].reshape((2, 3)),
        out[b[3] : b[4]].reshape((3, n_muscles)),
        out[b[4] : b[5]],
        out[b[5] : b[6]],
    )


def options_vector(
    *,
    damping,
    ligaments,
    contact_model,
    measured_ground,
    muscles,
    active_muscle_forces_only,
    joint_damping,
    max_linear_speed,
    max_angular_speed,
    fall_height,
):
    """The options vector (N_OPTIONS,): flags as 0.0 / 1.0, the damping coefficient, runaway limits
    and the fall height (-inf: no fall check)."""
    options = np.zeros(N_OPTIONS)
    options[DAMPING_ON], options[LIGAMENTS_ON] = damping, ligaments
    options[CONTACT_ON], options[MEASURED_GROUND_ON] = contact_model, measured_ground
    options[MUSCLES_ON], options[ACTIVE_MUSCLE_FORCES_ONLY] = muscles, active_muscle_forces_only
    options[JOINT_DAMPING] = joint_damping
    options[MAX_LINEAR_SPEED], options[MAX_ANGULAR_SPEED] = max_linear_speed, max_angular_speed
    options[FALL_HEIGHT] = fall_height
    return options


def hold_table(target=None, stiffness=0.0, damping=0.0):
    """The (9, 3) hold table (HOLD_TARGET, HOLD_STIFFNESS, HOLD_DAMPING); zeros: no joint held."""
    hold = np.zeros((N_JOINTS, 3))
    if target is not None:
        hold[:, HOLD_TARGET], hold[:, HOLD_STIFFNESS], hold[:, HOLD_DAMPING] = (
            target,
            stiffness,
            damping,
        )
    return hold
