"""The activation estimate's compiled step (estimator.estimate_step's steps 1-5, see
estimator.py's docstring): one numba kernel on the capacity's, the strategies' and the filters'
own kernels, so that a step costs one call (docs/library_speed.md). estimator.py keeps the model,
the state, the input checks and the filters' design and start (scipy), which happen only at the
first steps and after a gap."""

import math

import numba
import numpy as np

from .capacity import _equilibrium_capacity_kernel, _targets_kernel
from .filters import _excitation_kernel, _lowpass_step_kernel, nan_to_zero
from .static_optimisation import static_optimisation_kernel
from .thesis import thesis_strategy_kernel


@numba.njit(cache=True)
def strategy_kernel(thesis, arms, active, passive, moments, strategy):
    """raw_activations on arrays (capacity.active_targets, then the strategy; strategy: the
    tuple of _strategy_arguments): (targets finite, activation (94,), reserve (9,), multipliers
    (9,))."""
    include_passive, summing, lumbar_pair, legs, membership, w, warm_starts, count = strategy
    n_joints = moments.shape[0]
    passive_moments = np.dot(arms.T, passive) if include_passive else np.zeros(n_joints)
    targets, requested, finite = _targets_kernel(moments, passive_moments, include_passive)
    if not finite:
        return False, np.empty(0), np.empty(0), np.empty(0)
    active_moments = arms * active.reshape(-1, 1)  # MuscleCapacity.active_moments
    if thesis:
        units, reserve = thesis_strategy_kernel(
            active_moments, targets, requested, summing, lumbar_pair, legs, membership
        )
        return True, units, reserve, np.zeros(n_joints)
    units, reserve, multipliers, _, _ = static_optimisation_kernel(
        active_moments, targets, requested, w, warm_starts, count
    )
    return True, units, reserve, multipliers


@numba.njit(cache=True)
def requested_only(moments, filtered):
    """The filter runs on 0 where a joint is not requested (NaN), so that NaN never enters its
    state; the output keeps the NaN there (1-D arrays)."""
    out = np.empty(moments.shape[0])
    for j in range(moments.shape[0]):
        out[j] = math.nan if math.isnan(moments[j]) else filtered[j]
    return out


@numba.njit(cache=True)
def causal_step(sections, state, x):
    """(filtered x, next state): the low-pass step, or x itself with no sections."""
    if sections.shape[0] == 0:
        return x, state
    return _lowpass_step_kernel(sections, state, x)


@numba.njit(cache=True)
def step_kernel(
    angles,
    kernel_arrays,
    moments,
    moment_sections,
    moment_state,
    previous,
    activation_sections,
    activation_state,
    dt,
    rate,
    averaging_t,
    thesis,
    arms,
    active,
    passive,
    strategy,
):
    """estimate_step's steps 1-5 (module docstring): the capacity is the equilibrium one at the
    angles (9,) (kernel_arrays: MuscleModel.kernel_arrays) unless given (arms (94, 9), active and
    passive force). Returns (status: 0 done, 1 a moment not finite, 2 the capacity's input bad;
    pre-filtered moments, raw activation, reserve, multipliers, the two filters' states,
    activation, excitation, excitation clipped, group means)."""
    n = previous.shape[0]
    activation, excitation, clipped = np.empty(n), np.empty(n), np.zeros(n, dtype=np.bool_)
    smooth = raw = reserve = multipliers = group_means = np.empty(0)  # each replaced when run
    status = 0
    if arms.shape[0] == 0:
        joints, floats, ints, path_start, table, constants = kernel_arrays
        arms, _, active, passive, valid = _equilibrium_capacity_kernel(
            angles, previous, joints, floats, ints, path_start, table, constants
        )
        status = 0 if valid else 2
    if status == 0:
        smooth, moment_state = causal_step(moment_sections, moment_state, nan_to_zero(moments))
        finite, raw, reserve, multipliers = strategy_kernel(
            thesis,
            arms,
            active,
            passive,
            requested_only(moments, smooth),
            strategy,
        )
        status = 0 if finite else 1
    if status == 0:
        filtered, activation_state = causal_step(activation_sections, activation_state, raw)
        for i in range(n):
            value = filtered[i]
            activation[i] = 0.0 if value < 0.0 else (1.0 if value > 1.0 else value)
        if math.isnan(dt):
            excitation[:] = activation
        else:
            excitation, clipped = _excitation_kernel(previous, activation, dt, rate)
        group_means = np.dot(activation, averaging_t)
    states = (moment_state, activation_state)
    return (
        status,
        smooth,
        raw,
        reserve,
        multipliers,
        states,
        activation,
        excitation,
        clipped,
        group_means,
    )
