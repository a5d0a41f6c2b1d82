"""The Hill-type curves of the 94 units (`muscle_dynamics` module docstring: the formulae and
their sources) and the packed parameters they read: the per-muscle table and the contraction
constants, with their columns and entries named once.

Split from `muscle_dynamics` (the activation and fibre-length integration) so that the curve
shapes, which static optimisation and the moment limits evaluate too (`muscle_forces`), stand
apart from how the state is stepped. The curves are inlined into the kernels that call them.
"""

import math

import numba
import numpy as np

# columns of the per-muscle table (inverses precomputed: divisions dominate the Newton residual)
F_MAX, L_OPT, INV_L_OPT, L_TS, INV_L_TS, THICKNESS, L_MIN, INV_V_MAX, RIGID = range(9)
N_TABLE = 9
# entries of the constants vector
(
    ACTIVATION_RATE,
    TENDON_SLOPE,
    TOE_STRAIN,
    TOE_COEFFICIENT,
    TOE_FORCE,
    INV_FL_SHAPE,
    PE_RATE,
    PE_SCALE,
    FV_SHAPE,
    ECC_MAX,
    ECC_B,
    DAMPING,
) = range(12)
N_CONSTANTS = 12


def pack_muscle_table(model):
    """(94, 9) float table of per-muscle constants for the kernels."""
    thickness = model.l_opt * np.sin(model.pennation)
    table = np.empty((model.n_muscles, N_TABLE))
    table[:, F_MAX], table[:, L_OPT], table[:, INV_L_OPT] = (
        model.f_max,
        model.l_opt,
        1.0 / model.l_opt,
    )
    table[:, L_TS], table[:, INV_L_TS] = model.l_ts, 1.0 / model.l_ts
    table[:, THICKNESS] = thickness
    table[:, L_MIN] = np.maximum(
        model.min_fibre_ratio * model.l_opt, thickness / math.sin(model.max_pennation)
    )
    table[:, INV_V_MAX] = 1.0 / (model.max_contraction_velocity * model.l_opt)
    table[:, RIGID] = model.rigid_tendon
    return table


def pack_contraction_constants(model):
    """Curve constants for the kernels (derived quantities computed once)."""
    constants = np.empty(N_CONSTANTS)
    slope = model.tendon_slope
    toe_strain = 2.0 * (
        model.tendon_strain_at_f_max - 1.0 / slope
    )  # C1 join of c e^2 and the line
    constants[ACTIVATION_RATE] = model.activation_rate
    constants[TENDON_SLOPE] = slope
    constants[TOE_STRAIN] = toe_strain
    constants[TOE_COEFFICIENT] = slope / (2.0 * toe_strain)
    constants[TOE_FORCE] = 0.5 * slope * toe_strain
    constants[INV_FL_SHAPE] = 1.0 / model.active_force_length_shape
    constants[PE_RATE] = model.passive_shape / model.passive_strain_at_f_max
    constants[PE_SCALE] = 1.0 / math.expm1(model.passive_shape)
    constants[FV_SHAPE] = model.force_velocity_shape
    constants[ECC_MAX] = model.eccentric_force_max
    constants[ECC_B] = (model.eccentric_force_max - 1.0) / (2.0 + 2.0 / model.force_velocity_shape)
    constants[DAMPING] = model.fibre_damping
    return constants


@numba.njit(cache=True, inline="always")
def tendon_force_curve(strain, k):
    """Normalised tendon force and its slope at a tendon strain."""
    if strain <= 0.0:
        return 0.0, 0.0
    if strain < k[TOE_STRAIN]:
        return k[TOE_COEFFICIENT] * strain * strain, 2.0 * k[TOE_COEFFICIENT] * strain
    return k[TOE_FORCE] + k[TENDON_SLOPE] * (strain - k[TOE_STRAIN]), k[TENDON_SLOPE]


@numba.njit(cache=True, inline="always")
def active_force_length_curve(length, k):
    """f_L and d f_L / d length at a normalised fibre length."""
    x = length - 1.0
    value = np.exp(-x * x * k[INV_FL_SHAPE])
    return value, -2.0 * x * k[INV_FL_SHAPE] * value


@numba.njit(cache=True, inline="always")
def passive_force_length_curve(length, k):
    """f_PE and its slope; zero up to the optimal fibre length."""
    if length <= 1.0:
        return 0.0, 0.0
    e = np.exp(k[PE_RATE] * (length - 1.0))
    return (e - 1.0) * k[PE_SCALE], k[PE_RATE] * e * k[PE_SCALE]


@numba.njit(cache=True, inline="always")
def force_velocity_curve(velocity, k):
    """f_V and its slope at a normalised fibre velocity (lengthening positive)."""
    if velocity <= -1.0:
        return 0.0, 0.0
    if velocity <= 0.0:
        inv_d = 1.0 / (1.0 - velocity / k[FV_SHAPE])
        return (1.0 + velocity) * inv_d, (1.0 + 1.0 / k[FV_SHAPE]) * inv_d * inv_d
    b = k[ECC_B]
    inv_d = 1.0 / (b + velocity)
    return (b + k[ECC_MAX] * velocity) * inv_d, b * (k[ECC_MAX] - 1.0) * inv_d * inv_d


@numba.njit(cache=True, inline="always")
def fibre_force_and_slope(length, velocity, activation, k):
    """Normalised fibre force a f_L f_V + f_PE + beta v and its partial derivatives in (normalised)
    length and velocity."""
    fl, dfl = active_force_length_curve(length, k)
    fpe, dfpe = passive_force_length_curve(length, k)
    fv, dfv = force_velocity_curve(velocity, k)
    force = activation * fl * fv + fpe + k[DAMPING] * velocity
    return force, activation * dfl * fv + dfpe, activation * fl * dfv + k[DAMPING]


@numba.njit(cache=True, inline="always")
def cos_pennation(length, thickness):
    s = thickness / length
    return np.sqrt(1.0 - s * s)
