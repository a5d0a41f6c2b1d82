"""The root residual moment split by segment (fes_gait.control.residual_parts).

Invariant: along subject01 with its measured ground reactions, the segments' parts less the
ground's give the residual moment that the controller's own step reports at zero tracking error
(an independent path: the controller solves inverse dynamics with the reactions as generalised
forces). Planted change: a heavier foot changes only that foot's part, in proportion.
"""

import dataclasses

import numpy as np
import pytest

from conftest import SUBJECT01_IK
from fes_gait.control.residual_parts import residual_moment_parts, segment_com_accelerations
from fes_gait.control.residual_reduction import perfect_tracking_residuals
from fes_gait.control.tracking import prepare_tracking
from fes_gait.model import skeleton
from fes_gait.model.joints import SEGMENT_INDEX, SEGMENTS
from fes_gait.model.session import GroundReactionBuffer


@pytest.fixture(scope="module")
def subject01():
    setup = prepare_tracking(SUBJECT01_IK, ground="measured")
    buffer = GroundReactionBuffer()
    buffer.add_stream(setup.stream)
    trajectory = setup.trajectory
    samples = np.arange(0, len(trajectory.t), 25)  # 40 Hz over both cycles: stance and swing
    loads = [buffer.at(int(round(trajectory.t[k] * 1e9))) for k in samples]
    arrays = tuple(a[samples] for a in (trajectory.t, trajectory.q, trajectory.qd, trajectory.qdd))
    return setup, buffer, arrays, loads


def parts_of(model, arrays, loads):
    _, q, qd, qdd = arrays
    return residual_moment_parts(
        model,
        q,
        qd,
        qdd,
        [load.forces for load in loads],
        [load.moments for load in loads],
        [load.cop_x for load in loads],
    )


def test_the_parts_add_up_to_the_controllers_residual_moment(subject01):
    setup, buffer, arrays, loads = subject01
    parts = parts_of(setup.controller.skeleton, arrays, loads)
    total = sum(parts[name] for name in SEGMENTS) - parts["ground"]
    expected = perfect_tracking_residuals(setup.controller, buffer, *arrays)[:, 2]
    assert np.max(np.abs(expected)) > 20.0  # a residual worth splitting
    np.testing.assert_allclose(total, expected, atol=1e-6 * np.max(np.abs(expected)))


def test_a_heavier_foot_changes_only_its_own_part_in_proportion(subject01):
    setup, _, arrays, loads = subject01
    model = setup.controller.skeleton
    masses, inertias = model.segment_masses.copy(), model.segment_inertias.copy()
    masses[SEGMENT_INDEX["r_foot"]] *= 1.5
    inertias[SEGMENT_INDEX["r_foot"]] *= 1.5
    heavier = dataclasses.replace(model, segment_masses=masses, segment_inertias=inertias)
    before, after = parts_of(model, arrays, loads), parts_of(heavier, arrays, loads)
    for name in (*SEGMENTS, "ground"):
        factor = 1.5 if name == "r_foot" else 1.0
        np.testing.assert_allclose(after[name], factor * before[name], rtol=1e-12, atol=1e-12)


def test_centre_of_mass_accelerations_are_the_derivative_of_their_velocities(subject01):
    setup, _, arrays, _ = subject01
    model, (_, q, qd, qdd) = setup.controller.skeleton, arrays
    step = 1e-6
    for k in (3, 17, 31):
        ahead = skeleton.segment_com_velocities(model, q[k] + step * qd[k], qd[k] + step * qdd[k])
        numeric = (ahead - skeleton.segment_com_velocities(model, q[k], qd[k])) / step
        np.testing.assert_allclose(
            segment_com_accelerations(model, q[k], qd[k], qdd[k]), numeric, atol=1e-3
        )
