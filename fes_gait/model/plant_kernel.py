"""Compiled plant step: skeleton, passive structures, joint hold, contact and muscles in one numba
call.

`plant.py` owns the API; this module holds the arithmetic (docs/model.md section 7). The layout
of the arrays it takes is stated once beside it, in `plant_kernel_layout`; `CompiledPlant`
(`compiled_plant`, PlantModel.compiled) is the packed form of a PlantModel that plant.step and the
benchmarks call it with. One step (`step_core`):

1. joint angles and rates from q, qd (joints.JOINT_FROM_SEGMENT, two entries per row);
2. joint damping, ligaments and range-of-motion stops (passive.passive_moments_kernel), the
   JointHold PD springs, the input joint moments;
3. muscles (muscle_dynamics.advance_kernel): 94 forces at t, the muscle state at t + dt, moment
   arms and per-unit tangents dF/dL, dF/d(dL/dt); joint moments r^T F and the joint-space stiffness
   and damping sum_i k_i r_i r_i^T, sum_i c_i r_i r_i^T (muscle_coupling; the geometric term F
   dr/dphi is left explicit);
4. the joint-space moments and matrices mapped to the segment angles (JOINT_FROM_SEGMENT^T);
5. ground: measured reactions (contact.measured_ground_kernel) or the contact model
   (contact.contact_kernel) with its stiffness and damping;
6. the linearly implicit Euler update (M + dt D + dt^2 K)(qd' - qd) = dt (f - h - dt K qd), q' = q
   + dt qd', by a Cholesky factorisation (a second one when the muscle stiffness has to enter,
   muscle_coupling.muscle_implicitness); checks.

Why a single call: numba dispatch costs about 60 ns per argument and boxing a returned array about
0.5 us, so the model arrays are packed once per PlantModel into two vectors (`pack_model`), the
outputs are written into one vector the caller allocates (`output_bounds`), and the muscle kernel
runs inside (no second dispatch). `simulate_kernel` loops `step_core` for one (plant.step) or many
steps with the inputs held.
"""

import math

import numpy as np
from numba import njit

from fes_gait.model import contact, muscle_coupling, muscle_dynamics, passive, skeleton
from fes_gait.model.joints import JOINT_SEGMENTS, JOINT_WEIGHTS, N_JOINTS, ROOT_DOFS
from fes_gait.model.plant_kernel_layout import (
    ACTIVE_MUSCLE_FORCES_ONLY,
    CONTACT_ON,
    DAMPING_ON,
    FALL_HEIGHT,
    HOLD_DAMPING,
    HOLD_STIFFNESS,
    HOLD_TARGET,
    JOINT_DAMPING,
    LIGAMENTS_ON,
    MAX_ANGULAR_SPEED,
    MAX_LINEAR_SPEED,
    MEASURED_GROUND_ON,
    MUSCLES_ON,
    split_outputs,
    unpack_model,
)

# status codes; a status >= 0 is the index into [q, qd] (24) of the first non-finite or runaway
# component
OK = -1
NOT_POSITIVE_DEFINITE = -2
BAD_EXCITATION = -3
BAD_JOINT_MOMENTS = -4
BAD_GENERALISED_FORCES = -5
BAD_MUSCLE_MOMENTS = -6
BAD_GROUND_REACTION = -7
FALLEN = -8


@njit(cache=True)
def step_core(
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
    q,
    qd,
    muscle_state,
    joint_moments,
    tau_applied,
    excitation,
    ground_reaction,
    dt,
    q_out,
    qd_out,
    reactions,
    muscle_out,
    muscle_forces,
    muscle_moments,
    work,
    tangents,
):
    """One step from (q, qd, muscle_state) into the output arrays; returns a status code (OK = -1).

    element_index (n, 2): segment and foot (0 right, 1 left) of each contact element; work: scratch
    of work_size(...) floats; tangents (2, muscles): scratch for the per-unit stiffness and
    damping."""
    n = q.shape[0]
    n_segments = parents.shape[0]
    n_elements = element_index.shape[0]
    for j in range(N_JOINTS):
        if not math.isfinite(joint_moments[j]):
            return BAD_JOINT_MOMENTS
    for i in range(n):
        if not math.isfinite(tau_applied[i]):
            return BAD_GENERALISED_FORCES
    mass, rest = work[: n * n].reshape((n, n)), work[n * n :]
    stiffness_matrix, rest = rest[: n * n].reshape((n, n)), rest[n * n :]
    damping_matrix, rest = rest[: n * n].reshape((n, n)), rest[n * n :]
    system, rest = rest[: n * n].reshape((n, n)), rest[n * n :]
    joint_stiffness, rest = (
        rest[: N_JOINTS * N_JOINTS].reshape((N_JOINTS, N_JOINTS)),
        rest[N_JOINTS * N_JOINTS :],
    )
    joint_damping, rest = (
        rest[: N_JOINTS * N_JOINTS].reshape((N_JOINTS, N_JOINTS)),
        rest[N_JOINTS * N_JOINTS :],
    )
    muscle_stiffness, rest = (
        rest[: N_JOINTS * N_JOINTS].reshape((N_JOINTS, N_JOINTS)),
        rest[N_JOINTS * N_JOINTS :],
    )
    bias, force, rest = rest[:n], rest[n : 2 * n], rest[2 * n :]
    columns, rest = rest[: N_JOINTS * n].reshape((N_JOINTS, n)), rest[N_JOINTS * n :]
    origins, rest = rest[: 2 * n_segments].reshape((n_segments, 2)), rest[2 * n_segments :]
    trig, rest = rest[: 2 * n_segments].reshape((n_segments, 2)), rest[2 * n_segments :]
    element_forces, rest = rest[: 2 * n_elements].reshape((n_elements, 2)), rest[2 * n_elements :]
    angles, rates, moments = (
        rest[:N_JOINTS],
        rest[N_JOINTS : 2 * N_JOINTS],
        rest[2 * N_JOINTS : 3 * N_JOINTS],
    )
    passive_stiffness, passive_damping = (
        rest[3 * N_JOINTS : 4 * N_JOINTS],
        rest[4 * N_JOINTS : 5 * N_JOINTS],
    )
    stiffness_matrix[:, :] = 0.0
    damping_matrix[:, :] = 0.0
    joint_stiffness[:, :] = 0.0
    joint_damping[:, :] = 0.0
    muscle_stiffness[:, :] = 0.0

    skeleton.mass_matrix_and_bias(
        parents, offsets, coms, masses, inertias, gravity, q, qd, origins, trig, mass, bias
    )
    for i in range(n):
        force[i] = tau_applied[i] - bias[i]
    for j in range(N_JOINTS):
        a0 = ROOT_DOFS + JOINT_SEGMENTS[j, 0]
        a1 = ROOT_DOFS + JOINT_SEGMENTS[j, 1]
        angles[j] = JOINT_WEIGHTS[j, 0] * q[a0] + JOINT_WEIGHTS[j, 1] * q[a1]
        rates[j] = JOINT_WEIGHTS[j, 0] * qd[a0] + JOINT_WEIGHTS[j, 1] * qd[a1]
    passive.passive_moments_kernel(
        angles,
        rates,
        options[JOINT_DAMPING],
        ligament_table,
        options[DAMPING_ON] > 0.5,
        options[LIGAMENTS_ON] > 0.5,
        moments,
        passive_stiffness,
        passive_damping,
    )
    for j in range(N_JOINTS):
        k_hold = hold[j, HOLD_STIFFNESS]
        c_hold = hold[j, HOLD_DAMPING]
        moments[j] += (
            joint_moments[j] - k_hold * (angles[j] - hold[j, HOLD_TARGET]) - c_hold * rates[j]
        )
        joint_stiffness[j, j] = passive_stiffness[j] + k_hold
        joint_damping[j, j] = passive_damping[j] + c_hold

    muscles = options[MUSCLES_ON] > 0.5
    if muscles:
        bad, arms = muscle_dynamics.advance_kernel(
            muscle_state,
            angles,
            rates,
            excitation,
            dt,
            muscle_joints,
            muscle_floats,
            muscle_ints,
            muscle_path_start,
            muscle_table,
            muscle_constants,
            options[ACTIVE_MUSCLE_FORCES_ONLY] > 0.5,
            muscle_out,
            muscle_forces,
            tangents[0],
            tangents[1],
        )
        if bad >= 0:
            return BAD_EXCITATION
        muscle_coupling.add_muscle_terms(
            arms, muscle_forces, tangents, muscle_moments, muscle_stiffness, joint_damping
        )
        for j in range(N_JOINTS):
            if not math.isfinite(muscle_moments[j]):
                return BAD_MUSCLE_MOMENTS
            moments[j] += muscle_moments[j]

    for j in range(
        N_JOINTS
    ):  # joint moments -> segment angles by JOINT_FROM_SEGMENT^T (two entries a row)
        for u in range(2):
            force[ROOT_DOFS + JOINT_SEGMENTS[j, u]] += JOINT_WEIGHTS[j, u] * moments[j]
    add_joint_matrix(joint_stiffness, 1.0, stiffness_matrix)
    add_joint_matrix(joint_damping, 1.0, damping_matrix)

    if options[MEASURED_GROUND_ON] > 0.5:
        if not contact.measured_ground_kernel(parents, origins, law[0], ground_reaction, force):
            return BAD_GROUND_REACTION
    if options[CONTACT_ON] > 0.5:
        contact.contact_kernel(
            parents,
            origins,
            trig,
            qd,
            element_index[:, 0],
            element_points,
            element_index[:, 1],
            law,
            force,
            stiffness_matrix,
            damping_matrix,
            element_forces,
            reactions,
        )
    else:
        reactions[:, :] = 0.0

    # Muscle stiffness: implicit only as far as explicit coupling would not be stable with a margin
    # (muscle_implicitness); the rest of K and all of D (muscle damping included) are always
    # implicit.
    fill_system(mass, damping_matrix, stiffness_matrix, dt, system)
    if not skeleton.cholesky_factor_in_place(system):
        return NOT_POSITIVE_DEFINITE
    if muscles:
        theta = muscle_coupling.muscle_implicitness(
            dt * dt * muscle_coupling.stiffness_ratio_bound(system, muscle_stiffness, columns)
        )
        if theta > 0.0:
            add_joint_matrix(muscle_stiffness, theta, stiffness_matrix)
            fill_system(mass, damping_matrix, stiffness_matrix, dt, system)
            if not skeleton.cholesky_factor_in_place(system):
                return NOT_POSITIVE_DEFINITE
    delta = bias  # reused: the right-hand side, then the velocity change
    for r in range(n):
        correction = 0.0
        for c in range(n):
            correction += stiffness_matrix[r, c] * qd[c]
        delta[r] = dt * (force[r] - dt * correction)
    skeleton.cholesky_solve_factored(system, delta)
    for i in range(n):
        qd_out[i] = qd[i] + delta[i]
        q_out[i] = q[i] + dt * qd_out[i]
    for i in range(n):
        if not math.isfinite(q_out[i]):
            return i
    for i in range(n):
        limit = options[MAX_LINEAR_SPEED] if i < ROOT_DOFS else options[MAX_ANGULAR_SPEED]
        if not abs(qd_out[i]) <= limit:
            return n + i
    if q_out[1] < options[FALL_HEIGHT]:
        return FALLEN
    return OK


@njit(cache=True)
def fill_system(mass, damping_matrix, stiffness_matrix, dt, system):
    """system = M + dt D + dt^2 K."""
    n = mass.shape[0]
    for r in range(n):
        for c in range(n):
            system[r, c] = (
                mass[r, c] + dt * damping_matrix[r, c] + dt * dt * stiffness_matrix[r, c]
            )


@njit(cache=True)
def add_joint_matrix(joint_matrix, scale, segment_matrix):
    """segment_matrix (12, 12) += scale B^T joint_matrix B, B = JOINT_FROM_SEGMENT acting on the
    angles."""
    for j in range(N_JOINTS):
        for k in range(N_JOINTS):
            value = scale * joint_matrix[j, k]
            if value == 0.0:
                continue
            for u in range(2):
                a = ROOT_DOFS + JOINT_SEGMENTS[j, u]
                for v in range(2):
                    b = ROOT_DOFS + JOINT_SEGMENTS[k, v]
                    segment_matrix[a, b] += JOINT_WEIGHTS[j, u] * JOINT_WEIGHTS[k, v] * value


@njit(cache=True)
def work_size(n, n_segments, n_elements):
    """Length of step_core's scratch array."""
    return (
        4 * n * n
        + 3 * N_JOINTS * N_JOINTS
        + (2 + N_JOINTS) * n
        + 4 * n_segments
        + 2 * n_elements
        + 5 * N_JOINTS
    )


@njit(cache=True)
def simulate_kernel(
    model_floats,
    model_ints,
    q,
    qd,
    muscle_state,
    joint_moments,
    tau_applied,
    excitation,
    ground_reaction,
    dt,
    t,
    n_steps,
    out,
):
    """n_steps plant steps with the inputs held; plant.step uses n_steps = 1 (one compiled entry
    point: each entry costs ~15 s of numba compilation on an empty cache).

    Returns (status, steps taken, t after the last step taken); `out` (output_bounds) holds that
    step's results (on an error, those of the failing step)."""
    model = unpack_model(model_floats, model_ints)
    n_muscles = model[16].shape[0]
    q_out, qd_out, reactions, muscle_out, muscle_forces, muscle_moments = split_outputs(
        out, n_muscles
    )
    work = np.empty(work_size(q.shape[0], model[0].shape[0], model[9].shape[0]))
    tangents = np.empty((2, n_muscles))
    q_now, qd_now, muscle_now = q.copy(), qd.copy(), muscle_state.copy()
    for s in range(n_steps):
        status = step_core(
            *model,
            q_now,
            qd_now,
            muscle_now,
            joint_moments,
            tau_applied,
            excitation,
            ground_reaction,
            dt,
            q_out,
            qd_out,
            reactions,
            muscle_out,
            muscle_forces,
            muscle_moments,
            work,
            tangents,
        )
        t += dt
        if status != OK:
            return status, s + 1, t
        if s + 1 < n_steps:
            q_now[:] = q_out
            qd_now[:] = qd_out
            muscle_now[:, :] = muscle_out
    return OK, n_steps, t
