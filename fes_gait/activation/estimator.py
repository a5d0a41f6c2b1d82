"""Joint moments to muscle stimulation, step by step (live) or over a whole record (offline).

Model/state split as elsewhere in fes_gait: an immutable :class:`ActivationEstimator` (muscle
model, groups, strategy and options) and an :class:`EstimatorState` (last time, filtered
activation, filter state, static-optimisation multipliers) with a pure :func:`estimate_step`
between them.

One step (thesis 3.12 / 7.4, outside the control loop):

1. muscle capacity at the joint angles, tendon load from the previous filtered activation
   (capacity.py);
2. the requested joint moments, low-passed first when ``moment_cutoff_hz`` > 0, as active targets
   (passive muscle moments subtracted when the moments are net ones). The pre-filter is not the
   thesis's (7.4 filters only the result): the strategies are nonlinear (each muscle acts one way),
   so the sliding-mode law's moment chatter, unfiltered, is rectified into activity, and how much
   depends on the chatter's size (docs/activation.md);
3. raw activations by the strategy: ``"thesis"`` (7.4.2 on the group table, thesis.py) or
   ``"static_optimisation"`` (every unit, static_optimisation.py), and the reserve moments (what
   the muscles could not produce, N m; NaN for joints not requested);
4. the causal low-pass (filters.py), then clipping to [0, 1];
5. the excitation that takes the previous filtered activation to this one through the activation
   dynamics (one step late by construction: live, the next activation is not known yet).

Speed: steps 2-5 run as one numba kernel (`estimator_kernel.step_kernel`) on the strategies' and
filters' own kernels, after the capacity's kernel (docs/library_speed.md); the filters' design and
start (scipy) stay in Python, and happen only at the first steps and after a gap.

Offline (:func:`estimate_series` with ``zero_lag=True``) the moments are pre-filtered forward and
backward, the raw activations come from the same steps and are then filtered forward and backward,
and each excitation takes a_k to a_{k+1}: driving the muscle model with them reproduces the
filtered activations with no delay.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple, Optional

import numpy as np

from fes_gait.model.joints import N_JOINTS
from fes_gait.model.muscles import load_muscle_model

from .capacity import (
    FIBRE_STATES,
    MuscleCapacity,
    muscle_capacity,
)
from .filters import (
    excitation_for_activation,
    lowpass_initial_state,
    lowpass_sections,
    zero_lag_lowpass,
)
from .estimator_kernel import requested_only, step_kernel, strategy_kernel
from .groups import load_groups
from .static_optimisation import DEFAULT_RESERVE_OPTIMAL_MOMENT
from .thesis import thesis_plan

__all__ = [
    "STRATEGIES",
    "ActivationEstimator",
    "EstimatorState",
    "ActivationEstimate",
    "SeriesEstimate",
    "make_estimator",
    "initial_estimator_state",
    "raw_activations",
    "estimate_step",
    "estimate_series",
]

STRATEGIES = ("thesis", "static_optimisation")
DEFAULT_CUTOFF_HZ = 20.0  # thesis 3.3.5
DEFAULT_MOMENT_CUTOFF_HZ = 20.0  # the moments' pre-filter (module docstring)


@dataclasses.dataclass(frozen=True, eq=False)
class ActivationEstimator:
    """Immutable estimator description; build it with :func:`make_estimator`."""

    muscle_model: object
    groups: object
    strategy: str
    moments_include_passive: bool
    fibre_state: str
    reserve_optimal_moment: float
    cutoff_hz: float  # the activations' low-pass; 0: no filter
    filter_order: int
    moment_cutoff_hz: float  # the moments' pre-filter (same order); 0: none, as in the thesis
    plan: object  # ThesisPlan for the thesis strategy, else None


def make_estimator(
    muscle_model=None,
    groups=None,
    strategy="thesis",
    *,
    moments_include_passive=True,
    fibre_state="equilibrium",
    reserve_optimal_moment=DEFAULT_RESERVE_OPTIMAL_MOMENT,
    cutoff_hz=DEFAULT_CUTOFF_HZ,
    filter_order=2,
    moment_cutoff_hz=DEFAULT_MOMENT_CUTOFF_HZ,
):
    """An :class:`ActivationEstimator`; defaults: the Lister muscle model and
    config/activation.yaml groups."""
    muscle_model = load_muscle_model() if muscle_model is None else muscle_model
    groups = load_groups(muscle_model.names) if groups is None else groups
    if tuple(groups.muscle_names) != tuple(muscle_model.names):
        raise ValueError("groups were built for other muscle names than the muscle model's")
    if strategy not in STRATEGIES:
        raise ValueError(f"strategy must be one of {STRATEGIES}, got {strategy!r}")
    if fibre_state not in FIBRE_STATES:
        raise ValueError(f"fibre_state must be one of {FIBRE_STATES}, got {fibre_state!r}")
    if not reserve_optimal_moment > 0.0:
        raise ValueError(f"reserve_optimal_moment must be > 0 N m, got {reserve_optimal_moment!r}")
    for name, value in (("cutoff_hz", cutoff_hz), ("moment_cutoff_hz", moment_cutoff_hz)):
        if not (value >= 0.0 and math.isfinite(value)):
            raise ValueError(f"{name} must be >= 0 (0: no filter), got {value!r}")
    if not (
        isinstance(filter_order, (int, np.integer))
        and not isinstance(filter_order, bool)
        and filter_order >= 1
    ):
        raise ValueError(f"filter_order must be an integer >= 1, got {filter_order!r}")
    plan = thesis_plan(groups) if strategy == "thesis" else None
    return ActivationEstimator(
        muscle_model,
        groups,
        strategy,
        bool(moments_include_passive),
        fibre_state,
        float(reserve_optimal_moment),
        float(cutoff_hz),
        int(filter_order),
        float(moment_cutoff_hz),
        plan,
    )


class CausalLowpass(NamedTuple):
    """A running causal Butterworth low-pass: the step it was designed for, its second-order
    sections and its state (all unset before the second sample and after a restart)."""

    dt: float
    sections: Optional[np.ndarray]
    state: Optional[np.ndarray]


UNSTARTED = CausalLowpass(math.nan, None, None)


class EstimatorState(NamedTuple):
    """Between steps: time of the last step (NaN before the first), its filtered activation (94,)
    and the activations' filter, its pre-filtered moments (9,) and the moments' filter, and the
    static-optimisation multipliers of the last two steps (tuple of (9,) arrays, newest first: warm
    starts)."""

    t: float
    activation: np.ndarray
    activation_filter: CausalLowpass
    moments: np.ndarray
    moment_filter: CausalLowpass
    multipliers: tuple


class ActivationEstimate(NamedTuple):
    """One step's output (arrays in MuscleModel.names / MuscleGroups.names / joints.JOINTS
    order)."""

    t: float
    activation: np.ndarray  # (94,) filtered, [0, 1]
    excitation: np.ndarray  # (94,) [0, 1]
    excitation_clipped: (
        np.ndarray
    )  # (94,) bool: the activation change was faster than excitation allows
    raw_activation: np.ndarray  # (94,) the strategy's, before filtering
    group_activation: np.ndarray  # (G,) mean filtered activation of each group's units
    reserve_moments: np.ndarray  # (9,) N m, requested minus produced; NaN where not requested


class SeriesEstimate(NamedTuple):
    """:func:`estimate_series` output: the ActivationEstimate fields stacked over N samples."""

    t: np.ndarray
    activation: np.ndarray
    excitation: np.ndarray
    excitation_clipped: np.ndarray
    raw_activation: np.ndarray
    group_activation: np.ndarray
    reserve_moments: np.ndarray


def initial_estimator_state(estimator):
    n = estimator.muscle_model.n_muscles
    return EstimatorState(math.nan, np.zeros(n), UNSTARTED, np.zeros(N_JOINTS), UNSTARTED, ())


_NO_PLAN = (np.zeros((0, 0)), np.zeros(2, dtype=np.int64), np.zeros((0, 15), dtype=np.int64))
_NO_WARM_STARTS = np.zeros((0, N_JOINTS))


def _strategy_arguments(estimator, multipliers):
    """strategy_kernel's last argument: the strategy's constants and warm starts, one tuple."""
    plan = estimator.plan
    count = min(len(multipliers), 2)
    return (
        estimator.moments_include_passive,
        *(_NO_PLAN if plan is None else (plan.summing, plan.lumbar_pair, plan.table)),
        estimator.groups.membership,
        estimator.reserve_optimal_moment**2,
        np.array(multipliers[:2], dtype=float) if count else _NO_WARM_STARTS,
        count,
    )


def _targets_error(moments):
    return ValueError(f"moments must be finite or NaN (not requested), got {moments}")


def raw_activations(estimator, capacity, moments, multipliers=()):
    """(activation (94,), reserve_moments (9,), multipliers (9,)) of the strategy at one capacity;
    ``multipliers``: static-optimisation warm starts (EstimatorState.multipliers)."""
    moments = np.asarray(moments, dtype=float)
    if moments.shape != (N_JOINTS,):
        raise ValueError(f"moments must have shape ({N_JOINTS},), got {moments.shape}")
    finite, units, reserve, found = strategy_kernel(
        estimator.plan is not None,
        capacity.moment_arms,
        capacity.active_force,
        capacity.passive_force,
        moments,
        _strategy_arguments(estimator, multipliers),
    )
    if not finite:
        raise _targets_error(moments)
    return units, reserve, found


_NO_SECTIONS, _NO_FILTER_STATE = np.zeros((0, 6)), np.zeros((0, 2, 0))
_NO_ANGLES = np.zeros(N_JOINTS)
_IN_KERNEL = MuscleCapacity(np.zeros((0, N_JOINTS)), np.zeros(0), np.zeros(0), np.zeros(0))


def _filter_start(cutoff_hz, order, running, dt, previous):
    """(sections, state) of this step's causal low-pass, or (None, None) for no filtering: none
    at the first sample, the filter then starting at rest at ``previous`` (the last output).

    A gap in the stream longer than the filter can span (2 f_c dt >= 1: missed messages) restarts
    the filter at the new sample, as at the first one, instead of refusing every later sample."""
    if cutoff_hz == 0.0 or math.isnan(dt) or 2.0 * cutoff_hz * dt >= 1.0:
        return None, None
    sections = running.sections
    if (
        sections is None or abs(dt - running.dt) > 1e-9 * dt
    ):  # a new step: re-design, keep the state
        sections = lowpass_sections(cutoff_hz, dt, order)
    state = (
        running.state if running.state is not None else lowpass_initial_state(sections, previous)
    )
    return sections, state


def estimate_step(estimator, state, t, joint_angles, moments):
    """(new EstimatorState, ActivationEstimate) at time t [s] from joint angles (9,) [rad] and
    joint moments (9,) [N m] (NaN: not requested). Times must increase."""
    t = float(t)
    dt = t - state.t if not math.isnan(state.t) else math.nan
    if not (math.isnan(dt) or dt > 0.0):
        raise ValueError(f"time must increase: {t!r} s after {state.t!r} s")
    moments = np.array(moments, dtype=float)  # a copy: one array type for the kernel
    if moments.shape != (N_JOINTS,):
        raise ValueError(f"moments must have shape ({N_JOINTS},), got {moments.shape}")
    muscle_model = estimator.muscle_model
    angles = np.array(joint_angles, dtype=float)  # a copy: one array type for the kernel
    in_kernel = estimator.fibre_state == "equilibrium" and angles.shape == (N_JOINTS,)
    capacity = (
        _IN_KERNEL
        if in_kernel
        else muscle_capacity(muscle_model, joint_angles, state.activation, estimator.fibre_state)
    )
    order = estimator.filter_order
    moment_sections, moment_state = _filter_start(
        estimator.moment_cutoff_hz, order, state.moment_filter, dt, state.moments
    )
    activation_sections, activation_state = _filter_start(
        estimator.cutoff_hz, order, state.activation_filter, dt, state.activation
    )
    out = step_kernel(
        angles if in_kernel else _NO_ANGLES,
        muscle_model.kernel_arrays,
        moments,
        _NO_SECTIONS if moment_sections is None else moment_sections,
        _NO_FILTER_STATE if moment_state is None else moment_state,
        state.activation,
        _NO_SECTIONS if activation_sections is None else activation_sections,
        _NO_FILTER_STATE if activation_state is None else activation_state,
        dt,
        muscle_model.activation_rate,
        estimator.groups.averaging.T,
        estimator.plan is not None,
        capacity.moment_arms,
        capacity.active_force,
        capacity.passive_force,
        _strategy_arguments(estimator, state.multipliers),
    )
    status, smooth, raw, reserve, multipliers, (moment_state, activation_state) = out[:6]
    activation, excitation, clipped, group_activation = out[6:]
    if status == 2:  # the checked path says what is wrong
        muscle_capacity(muscle_model, joint_angles, state.activation, estimator.fibre_state)
    if status:
        raise _targets_error(moments)
    new_state = EstimatorState(
        t,
        activation,
        UNSTARTED
        if activation_sections is None
        else CausalLowpass(dt, activation_sections, activation_state),
        smooth,
        UNSTARTED if moment_sections is None else CausalLowpass(dt, moment_sections, moment_state),
        (multipliers,) + state.multipliers[:1],
    )
    return new_state, ActivationEstimate(
        t, activation, excitation, clipped, raw, group_activation, reserve
    )


def estimate_series(estimator, t, joint_angles, moments, *, zero_lag=False, state=None):
    """Every step of a record: t (N,) [s], joint angles (N, 9) [rad], moments (N, 9) [N m] (NaN:
    not requested) -> :class:`SeriesEstimate`. ``zero_lag``: offline filtering (forward-backward,
    uniform steps required) and forward-looking excitations; otherwise exactly the live steps."""
    t = np.asarray(t, dtype=float)
    joint_angles, moments = np.asarray(joint_angles, dtype=float), np.asarray(moments, dtype=float)
    if (
        t.ndim != 1
        or joint_angles.shape != (t.size, N_JOINTS)
        or moments.shape != (t.size, N_JOINTS)
    ):
        raise ValueError(
            f"expected t (N,), joint_angles and moments (N, {N_JOINTS}); got {t.shape}, "
            f"{joint_angles.shape}, {moments.shape}"
        )
    state = initial_estimator_state(estimator) if state is None else state
    if zero_lag:
        dt = np.diff(t)
        if t.size < 2 or np.ptp(dt) > 1e-6 * dt.mean():
            raise ValueError("zero-lag filtering needs at least 2 uniformly spaced samples")
        step = float(dt.mean())
        if (
            estimator.moment_cutoff_hz > 0.0
        ):  # the pre-filter forward and backward, then none in the steps
            filtered = zero_lag_lowpass(
                np.nan_to_num(moments, nan=0.0),
                estimator.moment_cutoff_hz,
                step,
                estimator.filter_order,
            )
            moments = requested_only(moments.ravel(), filtered.ravel()).reshape(moments.shape)
        steps_estimator = dataclasses.replace(estimator, moment_cutoff_hz=0.0)
    else:
        steps_estimator = estimator
    steps = []
    for k in range(t.size):
        state, estimate = estimate_step(steps_estimator, state, t[k], joint_angles[k], moments[k])
        steps.append(estimate)
    series = SeriesEstimate(*(np.array(values) for values in zip(*steps)))
    if not zero_lag:
        return series
    activation = series.raw_activation
    if estimator.cutoff_hz > 0.0:
        activation = zero_lag_lowpass(
            activation, estimator.cutoff_hz, step, estimator.filter_order
        )
    activation = np.clip(activation, 0.0, 1.0)
    excitation, clipped = activation.copy(), np.zeros(activation.shape, dtype=bool)
    excitation[:-1], clipped[:-1] = excitation_for_activation(
        activation[:-1], activation[1:], step, estimator.muscle_model.activation_rate
    )
    return series._replace(
        activation=activation,
        excitation=excitation,
        excitation_clipped=clipped,
        group_activation=estimator.groups.group_means(activation),
    )
