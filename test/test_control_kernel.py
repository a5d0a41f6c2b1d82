"""The controller's compiled step (one numba kernel) gives bit for bit what the model's public
pieces give when composed as the thesis's step reads (law, known loads, the controller's own
passive moments, inverse dynamics, split, limits), on every switching function, with measured
ground (with and without a centre of pressure), the contact model's predicted loads, known
forces and moment limits; and bad input still gets an error that names it."""

import numpy as np
import pytest

from fes_gait.control.controller import (
    PREDICTED,
    ControllerModel,
    TrackingTarget,
    control_step,
)
from fes_gait.control.loop import answer_state
from fes_gait.control.sliding_mode import SlidingModeGains, SwitchingState
from fes_gait.model import contact, passive, skeleton
from fes_gait.model.joints import (
    joint_angles,
    joint_moments_and_residuals,
    segment_torques_from_joint_moments,
)
from fes_gait.model.params import load_skeleton_model
from fes_gait.model.plant import MeasuredGroundReaction

MODEL = load_skeleton_model()


def composed_step(controller, state, q, qd, target, ground=None, known=None, loads=None):
    """(q''_des, s, joint moments, demanded, residuals) of the thesis step from public pieces."""
    gains = controller.gains
    e, ed = q - target.q, qd - target.qd
    s = gains.lam * e + ed
    if gains.switching == "sign":
        switch = gains.rho * np.sign(s)
    elif gains.switching == "saturation":
        switch = gains.rho * np.clip(s / gains.boundary_layer, -1.0, 1.0)
    else:
        integral = state.integral - gains.twisting_k2 * np.sign(s) * controller.period
        switch = gains.twisting_k1 * np.sqrt(np.abs(s)) * np.sign(s) - integral
    qdd = target.qdd - (gains.lam + gains.phi) * ed - gains.phi * gains.lam * e - switch
    tau_known = np.zeros(12)
    if ground is not None:
        tau_known += contact.measured_ground_reaction_forces(
            controller.skeleton, q, ground.forces, ground.moments, ground.cop_x
        )
    if loads is not None:
        predicted = contact.segment_load_forces(controller.skeleton, q, loads)
        known = predicted if known is None else known + predicted
    if known is not None:
        tau_known += known
    if controller.passive_damping or controller.passive_ligaments:
        moments = passive.passive_joint_moments(
            controller.skeleton,
            joint_angles(q[2:]),
            joint_angles((qd - s)[2:]),
            damping=controller.passive_damping,
            ligaments=controller.passive_ligaments,
            ankle_and_toe_stops=False,
        )
        if moments.any():
            tau_known[2:] += segment_torques_from_joint_moments(moments)
    tau = skeleton.inverse_dynamics(controller.skeleton, q, qd, qdd, tau_external=tau_known)
    demanded, residuals = joint_moments_and_residuals(tau)
    limits = controller.moment_limits
    return qdd, s, np.clip(demanded, -limits, limits), demanded, residuals


def random_case(rng, i):
    switching = ("sign", "saturation", "super_twisting")[i % 3]
    gains = SlidingModeGains(
        lam=rng.uniform(50, 300, 12),
        rho=rng.uniform(0, 300, 12),
        phi=rng.uniform(10, 200, 12),
        switching=switching,
        boundary_layer=rng.uniform(0.1, 2.0, 12),
    )
    controller = ControllerModel(
        MODEL,
        gains=gains,
        moment_limits=rng.uniform(5, 80, 9) if i % 4 == 0 else np.inf,
        passive_damping=bool(i % 2),
        passive_ligaments=bool((i // 2) % 2),
    )
    q = np.concatenate([[rng.uniform(-1, 1), rng.uniform(0.9, 1.2)], rng.uniform(-0.8, 0.8, 10)])
    qd = rng.normal(0, 2, 12)
    target = TrackingTarget(
        q + rng.normal(0, 0.02, 12),
        qd + rng.normal(0, 0.3, 12),
        rng.normal(0, 10, 12),
        rng.normal(0, 200, (4, 3)) * (rng.random((4, 1)) < 0.6),
    )
    return controller, SwitchingState(rng.normal(0, 5, 12)), q, qd, target


def assert_same(output, wanted, limits):
    qdd, s, moments, demanded, residuals = wanted
    assert np.array_equal(output.desired_acceleration, qdd)
    assert np.array_equal(output.sliding, s)
    assert np.array_equal(output.joint_moments, moments)
    assert np.array_equal(output.demanded_joint_moments, demanded)
    assert np.array_equal(output.residuals, residuals)
    assert np.array_equal(output.saturated, np.abs(demanded) > limits)


def test_the_compiled_step_is_the_composed_step():
    rng = np.random.default_rng(11)
    for i in range(240):
        controller, state, q, qd, target = random_case(rng, i)
        kind = i % 4
        ground = known = None
        if kind == 1:
            ground = MeasuredGroundReaction(
                rng.normal(0, 300, (2, 2)), rng.normal(0, 20, 2), rng.uniform(-0.5, 0.5, 2)
            )
        elif kind == 2:
            ground = MeasuredGroundReaction(rng.normal(0, 300, (2, 2)), rng.normal(0, 20, 2))
        elif kind == 3:
            known = rng.normal(0, 30, 12)
        output = control_step(controller, state, 0.0, q, qd, target, ground, known)
        wanted = composed_step(controller, state, q, qd, target, ground, known)
        assert_same(output, wanted, controller.moment_limits)


def test_the_predicted_contact_loads_go_through_the_same_kernel():
    rng = np.random.default_rng(12)
    for i in range(60):
        controller, state, q, qd, target = random_case(rng, i)
        assert controller.contact_loads == PREDICTED
        known = rng.normal(0, 30, 12) if i % 2 else None
        output, sensed = answer_state(
            controller, state, 0.0, q, qd, None, None, target, "model", None, known
        )
        wanted = composed_step(controller, state, q, qd, target, None, known, target.contact_loads)
        assert_same(output, wanted, controller.moment_limits)
        loads = target.contact_loads
        assert np.array_equal(sensed.forces, loads[0::2, :2] + loads[1::2, :2])


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(q=np.full(12, np.nan)), "q must be 12 finite values"),
        (dict(qd=np.zeros(11)), "qd must be 12 finite values"),
        (dict(qdd=np.r_[np.zeros(11), np.inf]), "target.qdd must be 12 finite values"),
        (dict(known=np.r_[np.zeros(11), np.nan]), "known generalised forces must be 12 finite"),
        (dict(loads=np.full((4, 3), np.nan)), "contact loads must be finite"),
        (dict(loads=np.zeros((3, 3))), "contact loads must be finite, shape"),
    ],
)
def test_bad_input_is_refused_by_name(change, message):
    controller, state, q, qd, target = random_case(np.random.default_rng(1), 1)
    q, qd = change.get("q", q), change.get("qd", qd)
    target = TrackingTarget(
        target.q,
        target.qd,
        change.get("qdd", target.qdd),
        change.get("loads", target.contact_loads),
    )
    with pytest.raises(ValueError, match=message):
        answer_state(
            controller, state, 0.0, q, qd, None, None, target, "model", None, change.get("known")
        )
