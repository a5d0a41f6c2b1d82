"""The activation estimator's numba kernels give exactly (bit for bit) what the plain numpy/Python
they replaced gave (activation_reference.py), on gait poses, random and saturating moments and
sliding-mode switching; and bad input still gets the checked path's errors."""

import math

import numpy as np
import pytest
from activation_reference import active_targets as reference_targets
from activation_reference import excitation_for_activation as reference_excitation
from activation_reference import lowpass_step as reference_lowpass_step
from activation_reference import thesis_group_activations as reference_thesis
from conftest import DATA
import test_activation_strategies as strategies

from fes_gait.activation import (
    MuscleCapacity,
    active_targets,
    estimate_series,
    make_estimator,
    muscle_capacity,
)
from fes_gait.activation.filters import (
    excitation_for_activation,
    lowpass_initial_state,
    lowpass_sections,
    lowpass_step,
    nan_to_zero,
)
from fes_gait.activation.static_optimisation import static_optimisation
from fes_gait.activation.thesis import produced_active_moments, thesis_group_activations
from fes_gait.activation.walks import opensim_moment_stream
from fes_gait.model.muscles import equilibrium_fibre_length, force_terms, musculotendon_geometry

# the strategies' module-scoped fixtures, bound by assignment (an import would read as redefined
# by every test parameter that receives them)
model, groups, plan = strategies.model, strategies.groups, strategies.plan
LOW, HIGH = strategies.LOW, strategies.HIGH


def test_the_capacity_kernel_is_the_checked_path(model):
    rng = np.random.default_rng(3)
    for _ in range(50):
        angles, activation = rng.uniform(LOW, HIGH), rng.uniform(0.0, 1.0, model.n_muscles)
        capacity = muscle_capacity(model, angles, activation)
        lengths, arms = musculotendon_geometry(model, angles)
        fibre = equilibrium_fibre_length(model, lengths, activation)
        active, passive = force_terms(model, fibre)
        for got, wanted in zip(capacity, (arms, fibre, active, passive)):
            assert np.array_equal(got, wanted)


@pytest.mark.parametrize(
    "angles, activation, message",
    [
        (np.full(9, np.nan), 0.2, "joint_angles must be finite"),
        (np.zeros(9), 1.5, "activation must lie in"),
        (np.zeros(8), 0.2, "joint_angles must have shape"),
    ],
)
def test_bad_capacity_input_gets_the_checked_paths_error(model, angles, activation, message):
    with pytest.raises(ValueError, match=message):
        muscle_capacity(model, angles, np.full(model.n_muscles, activation))


def test_the_thesis_kernel_is_the_python_rules(model, plan):
    rng = np.random.default_rng(7)
    for k in range(400):
        capacity = muscle_capacity(
            model, rng.uniform(LOW, HIGH), rng.uniform(0.0, 0.6, model.n_muscles)
        )
        scale = rng.choice(
            [1.0, 30.0, 300.0, 3000.0]
        )  # inside capacity to far beyond it (saturation)
        moments = rng.normal(0.0, scale, 9)
        moments[rng.random(9) < 0.1] = np.nan  # some joints not requested
        targets, _ = active_targets(capacity, moments)
        assert np.array_equal(
            thesis_group_activations(plan, capacity, targets),
            reference_thesis(plan, capacity, targets),
        ), k


def test_the_targets_kernel_is_the_numpy_targets(model):
    rng = np.random.default_rng(13)
    for _ in range(100):
        capacity = muscle_capacity(
            model, rng.uniform(LOW, HIGH), rng.uniform(0.0, 0.6, model.n_muscles)
        )
        moments = rng.normal(0.0, 50.0, 9)
        moments[rng.random(9) < 0.3] = np.nan
        for include_passive in (True, False):
            for got, wanted in zip(
                active_targets(capacity, moments, include_passive),
                reference_targets(capacity, moments, include_passive),
            ):
                assert np.array_equal(got, wanted)
    for bad in (np.inf, -np.inf):
        with pytest.raises(ValueError, match="moments must be finite or NaN"):
            active_targets(capacity, np.where(np.arange(9) == 4, bad, 1.0))


def test_nan_to_zero_is_numpys_nan_to_num():
    x = np.array([1.5, np.nan, np.inf, -np.inf, -0.0, 0.0, -2.0, 1e308])
    assert np.array_equal(nan_to_zero(x), np.nan_to_num(x, nan=0.0))


def test_the_kernels_refuse_mismatched_shapes(model, plan):
    sections = lowpass_sections(20.0, 1e-3, 2)
    with pytest.raises(ValueError, match="lowpass_step"):
        lowpass_step(sections, lowpass_initial_state(sections, np.zeros(9)), np.zeros(94))
    capacity = muscle_capacity(model, np.zeros(9), np.zeros(model.n_muscles))
    with pytest.raises(ValueError, match="targets"):
        thesis_group_activations(plan, capacity, np.zeros(8))
    estimator = make_estimator(model)
    from fes_gait.activation import estimate_step, initial_estimator_state

    with pytest.raises(ValueError, match="moments must have shape"):
        estimate_step(
            estimator, initial_estimator_state(estimator), 0.0, np.zeros(9), np.zeros((2, 9))
        )


def test_the_lowpass_kernel_is_the_numpy_step():
    rng = np.random.default_rng(11)
    for order in (1, 2, 3):
        sections = lowpass_sections(20.0, 1e-3, order)
        state = ours = lowpass_initial_state(sections, rng.uniform(0.0, 1.0, 94))
        for _ in range(50):
            x = rng.uniform(0.0, 1.0, 94)
            y, ours = lowpass_step(sections, ours, x)
            wanted, state = reference_lowpass_step(sections, state, x)
            assert np.array_equal(y, wanted) and np.array_equal(ours, state)


def test_the_excitation_kernel_is_the_numpy_inverse(model):
    rng = np.random.default_rng(5)
    start = rng.uniform(0.0, 1.0, (40, 94))
    end = np.clip(
        start + rng.normal(0.0, 0.2, start.shape), 0.0, 1.0
    )  # many beyond reach: clipped
    for dt in (1e-3, 2e-2):
        for a, b in (
            (start[0], end[0]),
            (start, end),
            (start[0], end),
        ):  # the step's and the series' shapes
            u, clipped = excitation_for_activation(a, b, dt, model.activation_rate)
            wanted_u, wanted_clipped = reference_excitation(a, b, dt, model.activation_rate)
            assert np.array_equal(u, wanted_u) and np.array_equal(clipped, wanted_clipped)
            assert clipped.any() and not clipped.all()


def reference_estimate_series(estimator, t, joint_angles, moments):
    """The live estimate_step as it was before its kernel (a1b3193), on the checked capacity, the
    reference oracles and the public pieces: (activation, excitation, clipped, raw, group
    activation, reserve) stacked over the steps."""
    rows, time, multipliers = [], math.nan, ()
    activation, smooth = np.zeros(estimator.muscle_model.n_muscles), np.zeros(9)
    filters = {}

    def lowpass(name, cutoff, dt, previous, x):
        if math.isnan(dt) or 2.0 * cutoff * dt >= 1.0:
            filters.pop(name, None)
            return x
        last_dt, sections, state = filters.get(name, (math.nan, None, None))
        if sections is None or abs(dt - last_dt) > 1e-9 * dt:  # a new step: re-designed
            sections = lowpass_sections(cutoff, dt, estimator.filter_order)
        state = lowpass_initial_state(sections, previous) if state is None else state
        y, state = reference_lowpass_step(sections, state, x)
        filters[name] = (dt, sections, state)
        return y

    for k in range(t.size):
        dt, time = t[k] - time, t[k]
        smooth = lowpass(
            "moments", estimator.moment_cutoff_hz, dt, smooth, np.nan_to_num(moments[k], nan=0.0)
        )
        lengths, arms = musculotendon_geometry(estimator.muscle_model, joint_angles[k])
        fibre = equilibrium_fibre_length(estimator.muscle_model, lengths, activation)
        capacity = MuscleCapacity(arms, fibre, *force_terms(estimator.muscle_model, fibre))
        targets, requested = reference_targets(
            capacity, np.where(np.isnan(moments[k]), np.nan, smooth)
        )
        if estimator.strategy == "thesis":
            groups = reference_thesis(estimator.plan, capacity, targets)
            produced = produced_active_moments(estimator.plan, capacity, groups)
            raw = estimator.groups.expand(groups)
            reserve = np.where(requested, targets - produced, np.nan)
        else:
            result = static_optimisation(capacity, targets, requested, multipliers=multipliers)
            raw, reserve = result.activation, result.reserve_moments
            multipliers = (result.multipliers,) + multipliers[:1]
        new = np.clip(lowpass("activation", estimator.cutoff_hz, dt, activation, raw), 0.0, 1.0)
        if math.isnan(dt):
            excitation, clipped = new.copy(), np.zeros(new.shape, dtype=bool)
        else:
            excitation, clipped = reference_excitation(
                activation, new, dt, estimator.muscle_model.activation_rate
            )
        activation = new
        rows.append((new, excitation, clipped, raw, estimator.groups.group_means(new), reserve))
    return [np.array(column) for column in zip(*rows)]


@pytest.mark.parametrize("strategy", ["thesis", "static_optimisation"])
def test_whole_estimates_are_the_reference_paths(strategy, model):
    """estimate_series (one kernel per step) against the step as it was, composed of the checked
    capacity, the reference oracles and the public pieces, bit for bit; with +-20 N m switching,
    a joint not requested and a gap in the stream that restarts the filters."""
    stream = opensim_moment_stream(
        DATA / "opensim_subject01_walk1_ik.mot", DATA / "opensim_std_subject01_InverseDynamics.sto"
    )
    count = 400
    switching = np.where(np.arange(count)[:, None] % 2 == 0, 20.0, -20.0)
    t, angles, moments = (
        stream.t[:count].copy(),
        stream.joint_angles[:count],
        stream.moments[:count] + switching,
    )
    moments[:, 4] = np.nan
    t[300:] += 0.05
    estimator = make_estimator(model, strategy=strategy)
    ours = estimate_series(estimator, t, angles, moments)
    wanted = reference_estimate_series(estimator, t, angles, moments)
    fields = ("activation", "excitation", "excitation_clipped", "raw_activation")
    fields += ("group_activation", "reserve_moments")
    for name, expected in zip(fields, wanted):
        assert np.array_equal(getattr(ours, name), expected, equal_nan=True), name
