"""The units' forces at a fixed fibre state, F = passive + a * active (muscle_dynamics' curves):
what static optimisation and the muscles' capacity (fes_gait.activation) are built on, apart from
the stepping."""

import numba
import numpy as np

from .muscle_curves import (
    DAMPING,
    F_MAX,
    INV_L_OPT,
    INV_V_MAX,
    THICKNESS,
    active_force_length_curve,
    cos_pennation,
    force_velocity_curve,
    passive_force_length_curve,
)
from .muscle_dynamics import per_muscle_array


@numba.njit(cache=True)
def force_terms_kernel(fibre_length, fibre_velocity, table, k):
    """Along-tendon force per unit activation and the activation-independent part (N)."""
    n = table.shape[0]
    active = np.empty(n)
    passive = np.empty(n)
    for i in range(n):
        row = table[i]
        length = fibre_length[i] * row[INV_L_OPT]
        velocity = fibre_velocity[i] * row[INV_V_MAX]
        scale = cos_pennation(fibre_length[i], row[THICKNESS]) * row[F_MAX]
        active[i] = (
            active_force_length_curve(length, k)[0] * force_velocity_curve(velocity, k)[0] * scale
        )
        passive[i] = (passive_force_length_curve(length, k)[0] + k[DAMPING] * velocity) * scale
    return active, passive


def force_terms(model, fibre_length, fibre_velocity=0.0):
    """(active, passive) along-tendon forces (94,) [N] at a fixed fibre state: F = passive + a *
    active.

    fibre_velocity [m/s] defaults to isometric. Use with the state's fibre lengths (or
    rigid_tendon_fibre_length for geometry alone) for static optimisation.
    """
    table, constants = model.kernel_arrays[4:]
    return force_terms_kernel(
        per_muscle_array(model, fibre_length, "fibre_length"),
        per_muscle_array(model, fibre_velocity, "fibre_velocity"),
        table,
        constants,
    )


def max_active_force(model, fibre_length, fibre_velocity=0.0):
    """Active force (94,) [N] at full activation at the given fibre state (isometric by
    default)."""
    return force_terms(model, fibre_length, fibre_velocity)[0]


def moments_for_activations(model, moment_arms, activation, fibre_length, fibre_velocity=0.0):
    """Joint moments (9,) [N m] produced by activations (94,) at a fixed fibre state and
    geometry."""
    active, passive = force_terms(model, fibre_length, fibre_velocity)
    return np.asarray(moment_arms).T @ (passive + np.asarray(activation, dtype=float) * active)


def joint_moment_limits(model, moment_arms, fibre_length, fibre_velocity=0.0):
    """(max_positive (9,), max_negative (9,)) joint moments [N m] available at the current
    geometry.

    For each joint separately: every unit pulling in that direction fully active, the others
    passive (their passive force still acts). Positive = flexion / dorsiflexion / toe extension.
    """
    arms = np.asarray(moment_arms)
    active, passive = force_terms(model, fibre_length, fibre_velocity)
    passive_moment = arms.T @ passive
    active_moments = arms * active[:, None]
    return (
        passive_moment + np.where(arms > 0.0, active_moments, 0.0).sum(axis=0),
        passive_moment + np.where(arms < 0.0, active_moments, 0.0).sum(axis=0),
    )
