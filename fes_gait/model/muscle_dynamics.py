"""Activation and Hill-type contraction dynamics of the 94 units (thesis 6.4), stepped at a fixed
dt.

Activation (thesis 6.4.1): da/dt = k (u + 1)(u - a), k = 41.67 1/s. For an excitation u held over
the step the equation is linear in a, so it is integrated exactly: a' = u + (a - u) exp(-k (u + 1)
dt). Rising (u = 1) the time constant is 1 / (2k) = 12 ms, falling (u = 0) 1 / k = 24 ms; a stays
in [0, 1].

Contraction (thesis 6.4.2, Zajac 1989): a contractile element with a parallel elastic element, both
at pennation alpha to a tendon in series. All curves are normalised (force by f_max, fibre length
by l_opt, fibre velocity by v_max = 10 l_opt/s, Zajac 1989). The thesis shows the shapes only as
figures; the defaults (config `contraction`) are those of Thelen 2003 for the fibre and Zajac 1989
for the tendon:
    active force-length   f_L = exp(-(l - 1)^2 / 0.45)
    passive force-length  f_PE = (exp(5 (l - 1) / 0.6) - 1) / (exp(5) - 1) for l > 1, else 0
                          (the thesis: passive force only beyond the optimal fibre length)
    force-velocity        f_V = (1 + v) / (1 - v / 0.25) for -1 < v <= 0, 0 below -1 (Hill 1938);
                          (b + 1.4 v) / (b + v), b = 0.4 / (2 + 2 / 0.25), for v > 0
                          (eccentric plateau 1.4, slope at v = 0 twice the concentric one,
                          Thelen 2003)
    tendon                linear with the thesis gradient 37.5 (F/f_max per unit strain)
                          reaching f_max at strain 0.033 (Zajac 1989); below strain 0.0127 a
                          quadratic toe region joins it with equal value and slope; zero when
                          slack.
    fibre force           f_max (a f_L f_V + f_PE + beta v), beta = 0.1
                          (Millard et al. 2013 fibre damping)
Pennation keeps the fibre thickness constant (Zajac 1989, Delp 1990): l sin(alpha) = l_opt
sin(alpha_opt), alpha capped at acos(0.1) by a fibre-length floor (as OpenSim's Thelen2003Muscle).
v_max does not depend on activation (unlike Thelen 2003), so at a fixed fibre state the force is
affine in activation: F = passive + a * active (muscle_forces.force_terms), which static
optimisation relies on.

Integration (the 0.5 ms fixed step must be stable for every unit, including a 1 mm tendon):
  * state = activation, fibre length and the last fibre velocity (a warm start only). The tendon
    force, i.e. the unit's force, is a function of the state and the musculotendon length, so
    muscle_step returns the forces of the state it is given (time t) together with the state at t +
    dt.
  * elastic tendon: the fibre length is advanced by backward Euler, solving F_T(L(t+dt) - l
    cos(alpha)) = cos(alpha) F_fibre(l, (l - l_old) / dt, a(t+dt)) for l by Newton inside a bracket
    (bisection when a step leaves it), L(t+dt) = L + dt dL/dt. No force-velocity inversion, so no
    singularity at a = 0. The damping term keeps the residual strictly decreasing in l for dt <
    beta / (v_max * max slope of a f_L f_V), about 5 ms, so the root is unique at the thesis step;
    backward Euler is L-stable, so stiff short tendons need no smaller step.
  * rigid tendon (l_ts < l_opt by default, config rigid_tendon_below_ratio: Zajac 1989's criterion
    for a negligible tendon compliance; stretch at f_max below 3.3 % of l_opt): fibre length and
    velocity follow from the geometry, fibre velocity = dL/dt cos(alpha), force with the activation
    at t.

The curves and the packed parameters they read are `muscle_curves`; this module integrates.
One update rule, `advance_kernel`, serves muscle_step (through step_kernel) and the plant's
compiled step (fes_gait.model.plant_kernel), which also uses its per-unit tangents dF/dL and
dF/d(dL/dt) for the linearly implicit skeleton step and its contractile-only mode (plant option
passive_muscle_forces=False).
"""

from typing import NamedTuple

import numba
import numpy as np

from .joints import N_JOINTS
from .muscle_curves import (
    ACTIVATION_RATE,
    F_MAX,
    INV_L_OPT,
    INV_L_TS,
    INV_V_MAX,
    L_MIN,
    L_OPT,
    L_TS,
    RIGID,
    THICKNESS,
    active_force_length_curve,
    cos_pennation,
    fibre_force_and_slope,
    force_velocity_curve,
    tendon_force_curve,
)
from .muscle_geometry import geometry_kernel, musculotendon_geometry

# rows of MuscleState.values
ACTIVATION, FIBRE_LENGTH, FIBRE_VELOCITY = range(3)

_MAX_ITERATIONS = 100  # bisection fallback: enough to reach the length tolerance from any bracket
_FORCE_TOLERANCE = 1e-8  # residual, units of f_max
_LENGTH_TOLERANCE = 1e-13  # m


# -------------------------------------------------------------------------------------------
# the fibre-length solve


@numba.njit(cache=True, inline="always")
def _residual(l_fibre, mt_length, l_old, inv_dt, activation, row, k):
    """Tendon force minus the fibre force along the tendon (units of f_max), and its derivative in
    l."""
    inv_l = 1.0 / l_fibre
    s = row[THICKNESS] * inv_l
    cos_a = np.sqrt(1.0 - s * s)
    inv_cos = 1.0 / cos_a
    ft, dft = tendon_force_curve((mt_length - l_fibre * cos_a - row[L_TS]) * row[INV_L_TS], k)
    rate = inv_dt * row[INV_V_MAX]  # d(normalised velocity)/dl
    ff, dff_dl, dff_dv = fibre_force_and_slope(
        l_fibre * row[INV_L_OPT], (l_fibre - l_old) * rate, activation, k
    )
    g = ft - cos_a * ff
    dg = (
        -dft * inv_cos * row[INV_L_TS]
        - s * s * inv_l * inv_cos * ff
        - cos_a * (dff_dl * row[INV_L_OPT] + dff_dv * rate)
    )
    return g, dg


@numba.njit(cache=True, inline="always")
def solve_fibre_length(mt_length, l_old, inv_dt, activation, guess, row, k):
    """Fibre length balancing tendon and fibre forces: backward Euler with inv_dt = 1/dt, isometric
    equilibrium with inv_dt = 0. The residual decreases with l on [floor, hi] (hi: tendon slack
    and, for a step, no shortening); Newton from the guess, bisection whenever a Newton step leaves
    the bracket. A root at the floor means the fibre pulls harder than the tendon even there: it
    rests at the floor."""
    h = row[THICKNESS]
    lo = row[L_MIN]
    l_taut = np.sqrt(
        max(mt_length - row[L_TS], 0.0) ** 2 + h * h
    )  # tendon just at its slack length
    hi = max(l_taut, lo)
    if inv_dt > 0.0:
        hi = max(hi, l_old)
    l_fibre = min(max(guess, lo), hi)
    for _ in range(_MAX_ITERATIONS):
        g, dg = _residual(l_fibre, mt_length, l_old, inv_dt, activation, row, k)
        if abs(g) < _FORCE_TOLERANCE or (g < 0.0 and l_fibre <= lo) or (g > 0.0 and l_fibre >= hi):
            return l_fibre
        if g > 0.0:
            lo = l_fibre
        else:
            hi = l_fibre
        target = l_fibre - g / dg if dg < 0.0 else 0.5 * (lo + hi)
        if not lo <= target <= hi:
            target = 0.5 * (lo + hi)
        if abs(target - l_fibre) < _LENGTH_TOLERANCE:
            return target
        l_fibre = target
    return l_fibre


@numba.njit(cache=True, inline="always")
def _rigid_fibre(mt_length, row):
    """Fibre length with an inextensible tendon, and whether the tendon is taut (fibre above its
    floor)."""
    projection = mt_length - row[L_TS]
    h = row[THICKNESS]
    floor = row[L_MIN]
    if projection <= 0.0 or projection * projection + h * h <= floor * floor:
        return floor, False
    return np.sqrt(projection * projection + h * h), True


@numba.njit(cache=True)
def advance_kernel(
    state,
    angles,
    velocities,
    excitation,
    dt,
    joints,
    floats,
    ints,
    path_start,
    table,
    k,
    active_only,
    new_state,
    forces,
    stiffness,
    damping,
):
    """Advance every unit by dt under excitation held over the step, in place; the one update rule
    behind muscle_step and the plant's fused step.

    Fills new_state (3, M) at t + dt and, at t, forces (M,) [N] along each tendon with their
    tangents stiffness = dF/dL [N/m] (elastic units: the tendon slope with the fibre held, which is
    exact for the plant's next step because the fibre length at t + dt is fixed here; rigid units:
    through the fibre and pennation) and damping = dF/d(dL/dt) [N s/m] (rigid units only; an
    elastic unit's force does not depend on the current length rate). Both are clipped at 0 (a
    negative slope, e.g. on the descending force-length limb, is left explicit). active_only:
    forces are the contractile part a f_L f_V cos(alpha) f_max alone (no passive element, no fibre
    damping) and the tangents are scaled by its share of the full force. Returns (index of the
    first excitation outside [0, 1] or NaN, else -1; moment arms (M, 9) at t)."""
    n = table.shape[0]
    lengths, arms = geometry_kernel(angles, joints, floats, ints, path_start)
    inv_dt = 1.0 / dt
    for i in range(n):
        u = excitation[i]
        if not 0.0 <= u <= 1.0:
            return i, arms
        row = table[i]
        mt_velocity = 0.0
        for j in range(N_JOINTS):
            mt_velocity -= arms[i, j] * velocities[j]
        a = state[ACTIVATION, i]
        a_next = (
            u if a == u else u + (a - u) * np.exp(-k[ACTIVATION_RATE] * (u + 1.0) * dt)
        )  # exp is costly
        mt_next = lengths[i] + mt_velocity * dt
        force = slope = viscosity = 0.0
        length = velocity = cos_a = (
            0.0  # normalised fibre state behind the force (for active_only)
        )
        if row[RIGID] > 0.0:
            l_fibre, taut = _rigid_fibre(lengths[i], row)
            if taut:
                cos_a = cos_pennation(l_fibre, row[THICKNESS])
                length = l_fibre * row[INV_L_OPT]
                velocity = mt_velocity * cos_a * row[INV_V_MAX]
                fibre, d_length, d_velocity = fibre_force_and_slope(length, velocity, a, k)
                if fibre > 0.0:  # a tendon never pushes
                    force = fibre * cos_a * row[F_MAX]
                    # F = f_max phi(l, v) cos(alpha), l = sqrt(p^2 + h^2), cos(alpha) = p / l, p =
                    # L - l_ts
                    slope = row[F_MAX] * (
                        cos_a * cos_a * d_length * row[INV_L_OPT]
                        + fibre * (1.0 - cos_a * cos_a) / l_fibre
                    )
                    viscosity = row[F_MAX] * cos_a * cos_a * d_velocity * row[INV_V_MAX]
            l_next, _ = _rigid_fibre(mt_next, row)
        else:
            l_fibre = state[FIBRE_LENGTH, i]
            cos_a = cos_pennation(l_fibre, row[THICKNESS])
            length = l_fibre * row[INV_L_OPT]
            velocity = state[FIBRE_VELOCITY, i] * row[INV_V_MAX]
            tendon, tendon_slope = tendon_force_curve(
                (lengths[i] - l_fibre * cos_a - row[L_TS]) * row[INV_L_TS], k
            )
            force = tendon * row[F_MAX]
            slope = tendon_slope * row[F_MAX] * row[INV_L_TS]
            guess = l_fibre + state[FIBRE_VELOCITY, i] * dt
            l_next = solve_fibre_length(mt_next, l_fibre, inv_dt, a_next, guess, row, k)
        if active_only:
            active = 0.0
            if cos_a > 0.0:
                active = (
                    a
                    * active_force_length_curve(length, k)[0]
                    * force_velocity_curve(velocity, k)[0]
                    * cos_a
                    * row[F_MAX]
                )
            share = active / force if force > 0.0 else 0.0
            force, slope, viscosity = active, slope * share, viscosity * share
        forces[i] = force
        stiffness[i] = max(slope, 0.0)
        damping[i] = max(viscosity, 0.0)
        new_state[ACTIVATION, i] = a_next
        new_state[FIBRE_LENGTH, i] = l_next
        new_state[FIBRE_VELOCITY, i] = (l_next - l_fibre) * inv_dt
    return -1, arms


@numba.njit(cache=True)
def step_kernel(
    state, angles, velocities, excitation, dt, joints, floats, ints, path_start, table, k
):
    """muscle_step's kernel: checks the inputs, allocates the outputs; returns (new state, forces,
    moments)."""
    n = table.shape[0]
    if (
        state.shape[0] != 3
        or state.shape[1] != n
        or excitation.shape[0] != n
        or angles.shape[0] != N_JOINTS
        or velocities.shape[0] != N_JOINTS
    ):
        raise ValueError(
            "muscle_step: wrong array shape (state (3, muscles), excitation (muscles,), "
            "joint angles and velocities (9,))"
        )
    if not dt > 0.0:
        raise ValueError("muscle_step: dt must be > 0")
    for j in range(N_JOINTS):
        if not (np.isfinite(angles[j]) and np.isfinite(velocities[j])):
            raise ValueError("muscle_step: joint angles and velocities must be finite")
    new_state = np.empty((3, n))
    forces = np.empty(n)
    tangents = np.empty((2, n))
    bad, arms = advance_kernel(
        state,
        angles,
        velocities,
        excitation,
        dt,
        joints,
        floats,
        ints,
        path_start,
        table,
        k,
        False,
        new_state,
        forces,
        tangents[0],
        tangents[1],
    )
    if bad >= 0:
        raise ValueError("muscle_step: excitation must lie in [0, 1]")
    moments = np.zeros(N_JOINTS)
    for i in range(n):
        for j in range(N_JOINTS):
            moments[j] += arms[i, j] * forces[i]
    return new_state, forces, moments


@numba.njit(cache=True)
def equilibrium_kernel(lengths, activation, table, k):
    """Isometric (zero fibre velocity) fibre lengths; rigid units follow the geometry."""
    n = table.shape[0]
    out = np.empty(n)
    for i in range(n):
        row = table[i]
        if row[RIGID] > 0.0:
            out[i] = _rigid_fibre(lengths[i], row)[0]
        else:
            out[i] = solve_fibre_length(
                lengths[i], row[L_OPT], 0.0, activation[i], row[L_OPT], row, k
            )
    return out


# -------------------------------------------------------------------------------------------
# public API


class MuscleState(NamedTuple):
    """Muscle state at one instant, one (3, 94) array: rows activation in [0, 1], fibre length [m]
    and fibre velocity [m/s] (the last step's; it warm-starts the next implicit update)."""

    values: np.ndarray

    @property
    def activation(self):
        return self.values[ACTIVATION]

    @property
    def fibre_length(self):
        return self.values[FIBRE_LENGTH]

    @property
    def fibre_velocity(self):
        return self.values[FIBRE_VELOCITY]


def per_muscle_array(model, values, name):
    array = np.ascontiguousarray(
        np.broadcast_to(np.asarray(values, dtype=float), (model.n_muscles,))
    )
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite")
    return array


def _float_array(values):
    """values as a float64 ndarray, without a copy (or the cost of np.asarray) when it already is
    one."""
    if values.__class__ is np.ndarray and values.dtype == np.float64:
        return values
    return np.asarray(values, dtype=float)


def equilibrium_fibre_length(model, lengths, activation=0.0):
    """Isometric (zero fibre velocity) fibre lengths (94,) [m] at musculotendon lengths (94,) and
    activation(s): tendon force = fibre force along the tendon. Rigid-tendon units follow the
    geometry.

    With the tendon slack and no fibre force (a = 0 below optimal length) the fibre is put at the
    length where the tendon just reaches its slack length.
    """
    a = per_muscle_array(model, activation, "activation")
    if np.any((a < 0.0) | (a > 1.0)):
        raise ValueError("activation must lie in [0, 1]")
    table, constants = model.kernel_arrays[4:]
    return equilibrium_kernel(per_muscle_array(model, lengths, "lengths"), a, table, constants)


def initial_muscle_state(model, joint_angles, activation=0.0):
    """State at rest in the given pose: activation(s) and isometric equilibrium fibre lengths."""
    lengths, _ = musculotendon_geometry(model, joint_angles)
    values = np.zeros((3, model.n_muscles))
    values[ACTIVATION] = activation
    values[FIBRE_LENGTH] = equilibrium_fibre_length(model, lengths, activation)
    return MuscleState(values)


def muscle_step(muscle_model, muscle_state, joint_angles, joint_velocities, excitation, dt):
    """Advance the muscles by dt under excitation (94,) in [0, 1] held over the step.

    Returns (new_muscle_state at t + dt, forces (94,) [N] and joint_moments (9,) [N m] at t), with
    joint_moments = moment_arms.T @ forces (positive = positive joint direction of joints.py).
    Passive forces act at any excitation.
    """
    try:
        values, forces, moments = step_kernel(
            _float_array(muscle_state.values),
            _float_array(joint_angles),
            _float_array(joint_velocities),
            _float_array(excitation),
            float(dt),
            *muscle_model.kernel_arrays,
        )
    except ValueError as error:
        _explain_step_error(muscle_model, excitation, error)
        raise
    return MuscleState(values), forces, moments


def _explain_step_error(model, excitation, error):
    """Re-raise a kernel error naming the offending muscles where it can."""
    u = np.asarray(excitation, dtype=float)
    if u.shape == (model.n_muscles,):
        bad = [model.names[i] for i in np.flatnonzero(~((u >= 0.0) & (u <= 1.0)))]
        if bad:
            raise ValueError(f"excitation must lie in [0, 1]; bad values for {bad}") from error


def rigid_tendon_fibre_length(model, lengths):
    """Fibre lengths (94,) [m] with every tendon at its slack length (no tendon stretch)."""
    table = model.kernel_arrays[4]
    return np.array(
        [_rigid_fibre(length, table[i])[0] for i, length in enumerate(_float_array(lengths))]
    )
