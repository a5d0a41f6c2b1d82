"""closed_loop after its per-step overhead was cut gives bit for bit what the plain loop it
replaced gave (the reference loop below: the old body, on the public pieces), on both grounds and
both contact-load sources, with the 94 muscles on and with a known disturbance; and the
controller's finiteness check still refuses NaN and inf."""

import dataclasses

import numpy as np
import pytest
from conftest import SUBJECT01_IK

from fes_gait.control.config import DEFAULT_PLANT_FILE, MOMENT_ANALYSIS_PLANT_FILE
from fes_gait.control.controller import SENSED, TrackingTarget, control_step
from fes_gait.control.loop import answer_state, closed_loop, ground_source_of
from fes_gait.control.sliding_mode import SwitchingState
from fes_gait.control.tracking import prepare_tracking
from fes_gait.model.joints import JOINTS, RESIDUALS
from fes_gait.model.session import GroundReactionBuffer, PlantSession
from fes_gait.model.session_options import SessionOptions

DURATION = 0.08  # s: 80 control steps, contact on and off the floor at the start of a GCD cycle
FIELDS = (
    "q",
    "qd",
    "joint_moments",
    "demanded_joint_moments",
    "residuals",
    "error",
    "sliding",
    "ground_reactions",
)


def reference_loop(
    plant_model, controller, stream, duration, apply_residuals, plant_dt, known_disturbance=None
):
    """The loop as closed_loop ran it before (one session step after another, records by name)."""
    ground = ground_source_of(plant_model)
    buffer = GroundReactionBuffer()
    if ground == "measured":
        buffer.add_stream(stream)
    steps_per_control = int(round(controller.period / plant_dt))
    options = SessionOptions(
        step_size=plant_dt,
        steps_per_control=steps_per_control,
        apply_residuals=apply_residuals,
        initial_state="parameters",
    )
    session = PlantSession(options, stream.q[0], stream.qd[0], buffer, model=plant_model)
    count = int(round(duration / controller.period)) + 1
    record = {name: [] for name in FIELDS}
    state = SwitchingState()
    loads = getattr(stream, "contact_loads", None)
    for k in range(count):
        view = session.view()
        known = known_disturbance(view.q) if callable(known_disturbance) else known_disturbance
        target = TrackingTarget(
            stream.q[k], stream.qd[k], stream.qdd[k], None if loads is None else loads[k]
        )
        reaction = buffer.at(session.stamp_ns()) if ground == "measured" else None
        output, sensed = answer_state(
            controller,
            state,
            session.t,
            view.q,
            view.qd,
            view.grf,
            view.joint_positions,
            target,
            ground,
            reaction,
            known,
        )
        state = output.state
        reactions = (
            np.zeros((2, 3))
            if sensed is None
            else np.column_stack(
                [sensed.forces, np.zeros(2) if sensed.cop_x is None else sensed.cop_x]
            )
        )
        for name, value in zip(
            FIELDS,
            (
                view.q,
                view.qd,
                output.joint_moments,
                output.demanded_joint_moments,
                output.residuals,
                output.error,
                output.sliding,
                reactions,
            ),
        ):
            record[name].append(np.array(value, dtype=float))
        if k == count - 1:
            break
        session.take_moments(
            session.stamp_ns(), JOINTS, output.joint_moments, RESIDUALS, output.residuals
        )
        session.advance()
    return {name: np.array(values) for name, values in record.items()}


@pytest.fixture(scope="module")
def muscle_plant_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("plant") / "plant_muscles.yaml"
    path.write_text(DEFAULT_PLANT_FILE.read_text().replace("muscles: false", "muscles: true"))
    return path


def cases(vicon_path, muscle_plant_file):
    yield (
        "measured",
        prepare_tracking(
            SUBJECT01_IK, cycles=1, ground="measured", plant_params=MOMENT_ANALYSIS_PLANT_FILE
        ),
        None,
    )
    if vicon_path is not None:
        setup = prepare_tracking(
            vicon_path, cycles=1, ground="model", plant_params=muscle_plant_file
        )
        yield "contact, muscles, predicted loads", setup, None
        sensed = dataclasses.replace(setup.controller, contact_loads=SENSED)
        yield (
            "contact, sensed loads, known disturbance",
            dataclasses.replace(setup, controller=sensed),
            lambda q: np.full(12, 0.5) * np.sign(q),
        )


def test_closed_loop_is_bit_identical_to_the_plain_loop(shared_data, muscle_plant_file):
    vicon = shared_data / "vicon_normal.gcd"
    for name, setup, known in cases(vicon if vicon.is_file() else None, muscle_plant_file):
        run = closed_loop(
            setup.plant_model,
            setup.controller,
            setup.stream,
            setup.stream,
            duration=DURATION,
            apply_residuals=setup.options.apply_residuals,
            plant_dt=setup.options.step_size,
            known_disturbance=known,
        )
        wanted = reference_loop(
            setup.plant_model,
            setup.controller,
            setup.stream,
            DURATION,
            setup.options.apply_residuals,
            setup.options.step_size,
            known,
        )
        for field in FIELDS:
            assert np.array_equal(getattr(run, field), wanted[field]), f"{name}: {field}"
        assert np.any(run.ground_reactions != 0.0), name


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_the_controller_still_refuses_non_finite_states(bad):
    setup = prepare_tracking(
        SUBJECT01_IK, cycles=1, ground="measured", plant_params=MOMENT_ANALYSIS_PLANT_FILE
    )
    stream = setup.stream
    q = np.array(stream.q[0])
    q[4] = bad
    target = TrackingTarget(stream.q[0], stream.qd[0], stream.qdd[0])
    with pytest.raises(ValueError, match="q must be 12 finite values"):
        control_step(setup.controller, SwitchingState(), 0.0, q, stream.qd[0], target)
