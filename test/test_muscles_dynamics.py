"""Activation and contraction dynamics: curve invariants, equilibrium, stability at the 0.5 ms
step."""

import math

import numpy as np
import pytest

from fes_gait.model.joints import JOINT_INDEX, JOINTS
from fes_gait.model.muscle_curves import tendon_force_curve
from fes_gait.model.muscles import (
    MuscleState,
    equilibrium_fibre_length,
    force_terms,
    initial_muscle_state,
    joint_moment_limits,
    load_muscle_model,
    max_active_force,
    moments_for_activations,
    muscle_step,
    musculotendon_geometry,
)

DT = 0.0005  # thesis StepSize


@pytest.fixture(scope="module")
def model():
    return load_muscle_model()


def _constants(model):
    return model.kernel_arrays[-1]


def _gait_like(t):
    """Joint angles and velocities of a smooth walking-like motion (both legs half a cycle
    apart)."""
    w = 2 * math.pi / 1.1
    kinds = {
        "lumbar": (0.05, 0.0, 0.0),
        "hip": (0.15, 0.45, 0.0),
        "knee": (0.6, 0.55, 1.2),
        "ankle": (0.0, 0.25, 2.0),
        "toe": (0.2, 0.2, 2.5),
    }
    angles, velocities = np.zeros(len(JOINTS)), np.zeros(len(JOINTS))
    for j, joint in enumerate(JOINTS):
        kind = joint.split("_")[-1]
        offset, amplitude, phase = kinds[kind]
        phase += math.pi if joint.startswith("l_") else 0.0
        angles[j] = offset + amplitude * math.sin(w * t + phase)
        velocities[j] = amplitude * w * math.cos(w * t + phase)
    return angles, velocities


# -------------------------------------------------------------------------------------------
# curves


def test_tendon_curve_has_the_thesis_slope_and_a_smooth_toe(model):
    k = _constants(model)
    assert tendon_force_curve(-0.01, k) == (0.0, 0.0)
    assert tendon_force_curve(0.0, k) == (0.0, 0.0)
    force, slope = tendon_force_curve(0.033, k)
    assert force == pytest.approx(1.0)  # f_max at 3.3 % strain (Zajac 1989)
    assert slope == pytest.approx(37.5)  # thesis 6.4.2 linear gradient
    toe = 2 * (0.033 - 1 / 37.5)
    below, above = tendon_force_curve(toe * (1 - 1e-9), k), tendon_force_curve(toe * (1 + 1e-9), k)
    assert below[0] == pytest.approx(above[0], abs=1e-8) and below[1] == pytest.approx(
        above[1], rel=1e-6
    )
    slopes = [tendon_force_curve(strain, k)[1] for strain in np.linspace(1e-4, toe * 0.999, 20)]
    assert (
        np.all(np.diff(slopes) > 0) and slopes[-1] < 37.5
    )  # the tendon stiffens through the toe region


def test_isometric_force_at_optimal_length_is_f_max_cos_pennation(model):
    active, passive = force_terms(model, model.l_opt)
    np.testing.assert_allclose(active + passive, model.f_max * np.cos(model.pennation), rtol=1e-12)
    np.testing.assert_array_equal(passive, 0.0)


def test_equilibrium_at_full_activation_puts_the_fibre_at_optimal_length(model):
    """MT length = l_opt cos(alpha) + tendon stretched by f_max cos(alpha): the fibre sits at
    l_opt."""
    cos_a = np.cos(model.pennation)
    toe = 2 * (0.033 - 1 / 37.5)
    strain = toe + (cos_a - 0.5 * 37.5 * toe) / 37.5  # inverse of the linear region
    elastic = ~model.rigid_tendon
    lengths = model.l_opt * cos_a + model.l_ts * np.where(elastic, 1 + strain, 1.0)
    fibre = equilibrium_fibre_length(model, lengths, 1.0)
    np.testing.assert_allclose(fibre, model.l_opt, rtol=1e-6)


def test_rigid_tendon_limit_matches_the_elastic_model_for_short_tendons():
    rigid = load_muscle_model(rigid_tendon_below_ratio=math.inf)
    elastic = load_muscle_model(rigid_tendon_below_ratio=0.0)
    i = elastic.index("r_pectineus")  # l_ts = 1 mm, l_ts / l_opt = 0.0075
    q = np.zeros(len(JOINTS))
    forces = []
    for model in (rigid, elastic):
        state = initial_muscle_state(model, q, 1.0)
        forces.append(muscle_step(model, state, q, np.zeros(len(JOINTS)), np.ones(94), DT)[1][i])
    assert forces[1] == pytest.approx(forces[0], rel=0.01)


def test_force_velocity_ordering(model):
    eccentric = max_active_force(model, model.l_opt, 0.2 * 10 * model.l_opt)
    isometric = max_active_force(model, model.l_opt)
    concentric = max_active_force(model, model.l_opt, -0.2 * 10 * model.l_opt)
    assert (
        np.all(eccentric > isometric) and np.all(isometric > concentric) and np.all(concentric > 0)
    )
    np.testing.assert_allclose(
        max_active_force(model, model.l_opt, -10 * model.l_opt), 0.0, atol=1e-12
    )
    fast = max_active_force(model, model.l_opt, 50 * model.l_opt)
    assert np.all(
        fast < 1.4 * model.f_max * np.cos(model.pennation)
    )  # eccentric plateau F_len = 1.4


def test_passive_force_only_beyond_optimal_length(model):
    for ratio in (0.5, 0.8, 1.0):
        np.testing.assert_array_equal(force_terms(model, ratio * model.l_opt)[1], 0.0)
    beyond = [force_terms(model, ratio * model.l_opt)[1] for ratio in (1.05, 1.3, 1.6)]
    assert (
        np.all(beyond[0] > 0) and np.all(beyond[1] > beyond[0]) and np.all(beyond[2] > beyond[1])
    )
    # Thelen 2003: passive force reaches f_max at 60 % fibre strain (along the fibre)
    passive = force_terms(model, 1.6 * model.l_opt)[1] / model.f_max
    cos_at = np.sqrt(1 - (np.sin(model.pennation) / 1.6) ** 2)
    np.testing.assert_allclose(passive, cos_at, rtol=1e-12)


def test_dynamic_force_velocity_ordering_in_a_stepped_muscle(model):
    """Soleus at full activation: dorsiflexing (stretch) > still > plantarflexing (shortening)."""
    ankle = JOINT_INDEX["r_ankle"]
    soleus = model.index("r_soleus")
    results = []
    for speed in (1.0, 0.0, -1.0):
        q = np.zeros(len(JOINTS))
        q[ankle] = -0.05 * speed
        qdot = np.zeros(len(JOINTS))
        qdot[ankle] = speed
        state = initial_muscle_state(model, q, 1.0)
        for n in range(100):  # 50 ms through the neutral pose
            state, forces, _ = muscle_step(model, state, q + qdot * n * DT, qdot, np.ones(94), DT)
        results.append(forces[soleus])
    assert results[0] > results[1] > results[2] > 0


# -------------------------------------------------------------------------------------------
# activation


def test_activation_step_response_rises_faster_than_it_falls(model):
    q, still = np.zeros(len(JOINTS)), np.zeros(len(JOINTS))
    rate = 41.67
    state = initial_muscle_state(model, q, 0.0)
    rise = [0.0]
    for _ in range(100):
        state, _, _ = muscle_step(model, state, q, still, np.ones(94), DT)
        rise.append(state.activation[0])
    fall = [1.0]
    state = initial_muscle_state(model, q, 1.0)
    for _ in range(100):
        state, _, _ = muscle_step(model, state, q, still, np.zeros(94), DT)
        fall.append(state.activation[0])
    t = DT * np.arange(101)
    np.testing.assert_allclose(rise, 1 - np.exp(-2 * rate * t), atol=1e-12)  # tau 12 ms
    np.testing.assert_allclose(fall, np.exp(-rate * t), atol=1e-12)  # tau 24 ms
    assert np.argmax(np.array(rise) >= 0.5) < np.argmax(np.array(fall) <= 0.5)


def test_activation_stays_in_unit_interval(model):
    rng = np.random.default_rng(7)
    q, still = np.zeros(len(JOINTS)), np.zeros(len(JOINTS))
    state = initial_muscle_state(model, q, rng.uniform(size=94))
    for _ in range(200):
        u = rng.choice([0.0, 1.0, 0.5], size=94)
        state, _, _ = muscle_step(model, state, q, still, u, 5 * DT)
        assert np.all(state.activation >= 0.0) and np.all(state.activation <= 1.0)


# -------------------------------------------------------------------------------------------
# stepping


def _simulate(model, dt, duration=0.4, seed=8):
    rng = np.random.default_rng(seed)
    pulses = rng.uniform(size=(8, 94)) * (rng.uniform(size=(8, 94)) > 0.5)
    state = initial_muscle_state(model, _gait_like(0.0)[0])
    samples = {}
    for n in range(int(round(duration / dt))):
        t = n * dt
        angles, velocities = _gait_like(t)
        u = pulses[int(t / duration * len(pulses))]
        state, forces, moments = muscle_step(model, state, angles, velocities, u, dt)
        assert np.all(np.isfinite(forces)) and np.all(np.isfinite(state.values))
        assert np.all(forces >= 0.0)
        samples[round(t, 6)] = forces
    return samples


def test_every_unit_is_stable_and_converges_at_the_thesis_step(model):
    coarse = _simulate(model, DT)
    fine = _simulate(model, DT / 10)
    peak = np.max([f / model.f_max for f in coarse.values()], axis=0)
    assert np.all(peak < 2.0), [model.names[i] for i in np.flatnonzero(peak >= 2.0)]
    times = [t for t in coarse if t >= 0.05]  # after the start-up transient
    error = np.max([np.abs(coarse[t] - fine[t]) for t in times], axis=0) / model.f_max
    assert np.all(error < 0.05), {model.names[i]: error[i] for i in np.flatnonzero(error >= 0.05)}


def test_every_tendon_elastic_is_stable_too():
    """Backward Euler needs no rigid-tendon shortcut: with all 94 tendons elastic the step stays
    stable."""
    _simulate(load_muscle_model(rigid_tendon_below_ratio=0.0), DT, duration=0.2)


def test_joint_moments_are_moment_arms_times_forces(model):
    angles, velocities = _gait_like(0.3)
    state = initial_muscle_state(model, angles, 0.3)
    _, forces, moments = muscle_step(model, state, angles, velocities, np.full(94, 0.3), DT)
    _, arms = musculotendon_geometry(model, angles)
    np.testing.assert_allclose(moments, arms.T @ forces, rtol=1e-12, atol=1e-12)


def test_equilibrium_state_balances_tendon_and_fibre(model):
    angles = _gait_like(0.2)[0]
    activation = np.random.default_rng(9).uniform(size=94)
    state = initial_muscle_state(model, angles, activation)
    still = np.zeros(len(JOINTS))
    new_state, forces, moments = muscle_step(model, state, angles, still, activation, DT)
    active, passive = force_terms(model, state.fibre_length)
    elastic = ~model.rigid_tendon
    np.testing.assert_allclose(
        forces[elastic], (passive + activation * active)[elastic], atol=1e-6, rtol=1e-6
    )
    np.testing.assert_allclose(new_state.fibre_length, state.fibre_length, atol=1e-9)
    _, arms = musculotendon_geometry(model, angles)
    np.testing.assert_allclose(
        moments_for_activations(model, arms, activation, state.fibre_length),
        moments,
        rtol=1e-6,
        atol=1e-4,
    )


def test_passive_forces_act_without_excitation(model):
    q = np.zeros(len(JOINTS))
    q[JOINT_INDEX["r_hip"]] = 1.4  # hip flexed, knee straight: hamstrings stretched
    state = initial_muscle_state(model, q, 0.0)
    _, forces, moments = muscle_step(model, state, q, np.zeros(len(JOINTS)), np.zeros(94), DT)
    for name in ("r_semimembranosus", "r_semitendinosus", "r_biceps_femoris_lh"):
        assert forces[model.index(name)] > 10.0, name
    assert moments[JOINT_INDEX["r_hip"]] < 0.0  # passive hip extension moment
    np.testing.assert_array_equal(
        forces[[model.index(n) for n in model.names if n.startswith("l_")]] >= 0, True
    )


def test_moment_limits_bound_every_activation_pattern(model):
    angles = _gait_like(0.5)[0]
    state = initial_muscle_state(model, angles, 0.0)
    _, arms = musculotendon_geometry(model, angles)
    top, bottom = joint_moment_limits(model, arms, state.fibre_length)
    assert np.all(top > 0) and np.all(bottom < 0)
    rng = np.random.default_rng(10)
    for _ in range(50):
        moments = moments_for_activations(model, arms, rng.uniform(size=94), state.fibre_length)
        assert np.all(moments <= top + 1e-9) and np.all(moments >= bottom - 1e-9)
    hip = JOINT_INDEX["r_hip"]
    flexors = arms[:, hip] > 0
    full = moments_for_activations(model, arms, flexors.astype(float), state.fibre_length)
    assert full[hip] == pytest.approx(top[hip])


def test_forces_are_affine_in_activation(model):
    fibre = initial_muscle_state(model, _gait_like(0.1)[0]).fibre_length
    active, passive = force_terms(model, fibre, 0.1 * model.l_opt)
    _, arms = musculotendon_geometry(model, _gait_like(0.1)[0])
    a, b = np.full(94, 0.2), np.full(94, 0.7)
    m_a, m_b, m_mid = (
        moments_for_activations(model, arms, x, fibre, 0.1 * model.l_opt)
        for x in (a, b, (a + b) / 2)
    )
    np.testing.assert_allclose(m_mid, (m_a + m_b) / 2, rtol=1e-12, atol=1e-9)


# ------------------------------------------------------------------------------------------- bad
# input


def test_bad_step_input_is_rejected_with_names(model):
    q = np.zeros(len(JOINTS))
    state = initial_muscle_state(model, q)
    u = np.zeros(94)
    u[model.index("l_soleus")] = 1.5
    with pytest.raises(ValueError, match="l_soleus"):
        muscle_step(model, state, q, q, u, DT)
    u[model.index("l_soleus")] = np.nan
    with pytest.raises(ValueError, match="l_soleus"):
        muscle_step(model, state, q, q, u, DT)
    with pytest.raises(ValueError, match="wrong array shape"):
        muscle_step(model, state, q[:8], q, np.zeros(94), DT)
    with pytest.raises(ValueError, match="wrong array shape"):
        muscle_step(model, MuscleState(state.values[:, :90]), q, q, np.zeros(94), DT)
    with pytest.raises(ValueError, match="dt"):
        muscle_step(model, state, q, q, np.zeros(94), 0.0)
    with pytest.raises(ValueError, match="finite"):
        muscle_step(model, state, np.full(9, np.nan), q, np.zeros(94), DT)
    with pytest.raises(ValueError, match="activation"):
        initial_muscle_state(model, q, 2.0)
