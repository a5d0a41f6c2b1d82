"""The plant in parts (issue 17 item 4) and the session's fast paths (issue 16 item 4): the
compiled plant's packed layout gives back every model array; the benchmarks use only public names;
a control period run as one compiled call equals stepping bit for bit, also when a step fails; the
state view's values computed on first use equal the eager ones."""

import ast
import dataclasses
import pathlib

import numpy as np
import pytest

import fes_gait.model
from fes_gait.model import contact, muscles, passive, plant, plant_kernel_layout, skeleton
from fes_gait.model.joints import (
    JOINT_INDEX,
    N_JOINTS,
    RESIDUALS,
    ROOT_DOFS,
    SEGMENT_INDEX,
    generalised_forces,
    joint_angles,
)
from fes_gait.model.params import load_skeleton_model
from fes_gait.model.session import PlantSession
from fes_gait.model.session_options import SessionOptions

REPO = pathlib.Path(__file__).resolve().parents[1]
NAMEDTUPLE_API = {"_replace", "_fields", "_asdict", "_make"}


def stride_pose():
    angles = np.zeros(10)
    for side, sign in (("r", 1.0), ("l", -1.0)):
        angles[SEGMENT_INDEX[f"{side}_thigh"]] = angles[SEGMENT_INDEX[f"{side}_shank"]] = (
            0.2 * sign
        )
    return angles


@pytest.fixture(scope="module")
def skeleton_model():
    return load_skeleton_model()


@pytest.fixture(scope="module")
def muscle_model():
    return muscles.load_muscle_model()


def test_the_packed_model_gives_back_every_array_in_step_cores_order(skeleton_model, muscle_model):
    model = plant.PlantModel(
        skeleton_model,
        muscle_model=muscle_model,
        joint_hold=plant.JointHold(np.linspace(-0.2, 0.2, N_JOINTS), stiffness=10.0),
    )
    c = skeleton_model.contact
    expected = (
        *skeleton.tree_arrays(skeleton_model),
        None,
        passive.range_of_motion_table(skeleton_model),
        None,
        np.column_stack([c.element_segments, c.element_feet]),
        c.element_points,
        contact.contact_law(skeleton_model),
        *muscle_model.kernel_arrays,
    )
    unpacked = model.compiled.arrays()
    assert len(unpacked) == len(expected) == 18
    for index, (got, want) in enumerate(zip(unpacked, expected)):
        if want is not None:
            assert got.shape == np.shape(want) and np.array_equal(got, want), index
    options, hold = unpacked[6], unpacked[8]
    assert (
        options[plant_kernel_layout.MUSCLES_ON] == 1.0
        and options[plant_kernel_layout.CONTACT_ON] == 1.0
    )
    assert options[plant_kernel_layout.MEASURED_GROUND_ON] == 0.0
    assert np.array_equal(
        hold[:, plant_kernel_layout.HOLD_TARGET], np.linspace(-0.2, 0.2, N_JOINTS)
    )
    assert np.all(hold[:, plant_kernel_layout.HOLD_STIFFNESS] == 10.0)
    assert not model.compiled.floats.flags.writeable and not model.compiled.ints.flags.writeable


def test_the_output_views_cover_the_output_vector_once(muscle_model, skeleton_model):
    compiled = plant.PlantModel(skeleton_model, muscle_model=muscle_model).compiled
    out = np.arange(compiled.output_size, dtype=float)
    views = compiled.views(out)
    assert [v.shape for v in views] == [(12,), (12,), (2, 3), (3, 94), (94,), (N_JOINTS,)]
    assert np.array_equal(np.concatenate([v.ravel() for v in views]), out)
    assert [v.shape for v in plant_kernel_layout.split_outputs(out, 94)] == [
        v.shape for v in views
    ]


def test_benchmarks_reach_no_private_attribute():
    """The benchmarks use the public compiled plant (PlantModel.compiled), not a model's
    internals (a benchmark's own class may keep private state: `self._x`)."""
    private = []
    for path in sorted((REPO / "benchmarks").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.Attribute)
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
                and node.attr not in NAMEDTUPLE_API
                and not (isinstance(node.value, ast.Name) and node.value.id == "self")
            ):
                private.append(f"{path.name}:{node.lineno} .{node.attr}")
    assert private == []


def test_the_model_package_exports_the_plant_api():
    for name in fes_gait.model.__all__:
        assert getattr(fes_gait.model, name) is not None, name
    assert fes_gait.model.step is plant.step and fes_gait.model.PlantState is plant.PlantState
    assert not hasattr(plant, "applied_generalised_forces")


def manual_period(model, state, moments, residuals, steps, dt):
    """A control period stepped one plant step at a time (what PlantSession.advance did)."""
    inputs = plant.PlantInputs(
        joint_moments=moments, generalised_forces=generalised_forces(np.zeros(N_JOINTS), residuals)
    )
    for _ in range(steps):
        state = plant.step(model, state, inputs, dt)
    return state


@pytest.mark.parametrize("muscles_on", [False, True])
def test_a_held_period_in_one_call_equals_stepping_bit_for_bit(
    skeleton_model, muscle_model, muscles_on
):
    model = plant.PlantModel(skeleton_model, muscle_model=muscle_model if muscles_on else None)
    pose = stride_pose()
    start = plant.initial_state(model, pose, clearance=-0.002)
    options = SessionOptions(steps_per_control=4, initial_state="parameters")
    session = PlantSession(options, start.q, start.qd, model=model, initial_state=start)
    rng = np.random.default_rng(3)
    state = start
    for _ in range(20):
        moments, residuals = rng.normal(scale=5.0, size=N_JOINTS), rng.normal(scale=2.0, size=3)
        assert session.take_moments(
            session.stamp_ns(), list(session.view().joint_names), moments, RESIDUALS, residuals
        )
        session.advance()
        state = manual_period(model, state, moments, residuals, 4, options.step_size)
        for name in ("q", "qd", "ground_reactions", "muscle_forces", "muscle_joint_moments"):
            got, want = getattr(session.state, name), getattr(state, name)
            assert (got is None and want is None) or np.array_equal(got, want), name
        assert session.state.t == state.t
        if muscles_on:
            assert np.array_equal(session.state.muscle_state.values, state.muscle_state.values)
    assert session.step_index == 80


def test_a_failing_period_stops_where_stepping_stops(skeleton_model):
    """The runaway happens inside the period: the session's state and step index are those of the
    last good step, as with stepping one step at a time."""
    moments = np.zeros(N_JOINTS)
    moments[JOINT_INDEX["r_hip"]] = 20.0
    free = plant.PlantModel(skeleton_model, ground="none", fall_height=None)
    start = plant.initial_state(free, np.zeros(10))
    inputs = plant.PlantInputs(joint_moments=moments, generalised_forces=np.zeros(12))
    probe = start
    for _ in range(10):
        probe = plant.step(free, probe, inputs)
    model = dataclasses.replace(
        free, max_angular_speed=0.999 * float(np.abs(probe.qd[ROOT_DOFS:]).max())
    )
    session = PlantSession(
        SessionOptions(steps_per_control=20, initial_state="parameters"),
        start.q,
        start.qd,
        model=model,
        initial_state=start,
    )
    session.take_moments(0, list(session.view().joint_names), moments)
    with pytest.raises(plant.PlantStateError) as raised:
        session.advance()
    state, taken = start, 0
    with pytest.raises(plant.PlantStateError) as stepped:
        while True:
            state = plant.step(model, state, inputs)
            taken += 1
    assert 0 < taken < 20 and session.step_index == taken
    assert np.array_equal(session.state.q, state.q) and str(raised.value) == str(stepped.value)


def test_the_state_views_late_values_equal_the_eager_ones(skeleton_model, muscle_model):
    model = plant.PlantModel(skeleton_model, muscle_model=muscle_model)
    start = plant.initial_state(model, stride_pose(), clearance=-0.002)
    session = PlantSession(
        SessionOptions(initial_state="parameters"),
        start.q,
        start.qd,
        model=model,
        initial_state=start,
    )
    session.take_moments(0, list(session.view().joint_names), np.ones(N_JOINTS))
    session.advance()
    view, state = session.view(), session.state
    assert view.q is state.q and view.grf is state.ground_reactions
    assert np.array_equal(view.joint_angles, joint_angles(state.q[ROOT_DOFS:]))
    assert np.array_equal(view.joint_velocities, joint_angles(state.qd[ROOT_DOFS:]))
    assert np.array_equal(view.joint_positions, skeleton.joint_positions(skeleton_model, state.q))
    assert np.array_equal(view.foot_contact, np.abs(state.ground_reactions[:, 1]) > 0.0)
    assert view.muscle_names == tuple(muscle_model.names)
    assert np.array_equal(view.muscle_activation, state.muscle_state.activation)
    assert np.array_equal(
        view.muscle_length, muscles.musculotendon_geometry(muscle_model, view.joint_angles)[0]
    )
    assert view.muscle_force is state.muscle_forces
    assert np.array_equal(view.joint_moments, np.ones(N_JOINTS))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_command_in_order_is_refused_unless_finite(skeleton_model, bad):
    from fes_gait.model.session import CommandError

    model = plant.PlantModel(skeleton_model, ground="none")
    start = plant.initial_state(model, np.zeros(10))
    session = PlantSession(
        SessionOptions(initial_state="parameters"),
        start.q,
        start.qd,
        model=model,
        initial_state=start,
    )
    moments = np.ones(N_JOINTS)
    moments[3] = bad
    with pytest.raises(CommandError, match="finite"):
        session.take_command(moments, np.zeros(3))
    with pytest.raises(CommandError, match="finite"):
        session.take_command(np.ones(N_JOINTS), np.zeros(2))
    assert session.pending is None
    session.take_command(np.ones(N_JOINTS), np.zeros(3))
    assert np.array_equal(session.pending[0], np.ones(N_JOINTS))
