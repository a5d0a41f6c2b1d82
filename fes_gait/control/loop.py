"""The library closed loop: reference -> controller -> plant, in one process without ROS.

`closed_loop(plant_model, controller, trajectory, ...)` runs the controller at its own period
(default 1 kHz) on the plant state at each control instant and holds its output (zero-order
hold) over the plant steps in between (default 2 x 0.5 ms, the thesis StepSize). The plant starts
from the trajectory's first frame (q, q' at t = 0). Ground:

* "measured": the plant takes the reference's ground reactions (PlantModel.ground = "measured"),
  at every plant step interpolated between the reference's samples (as the plant session's
  buffer does), and so does the controller's inverse dynamics at each control instant (thesis
  7.3.1), referred to the plant's ankles (`at_the_ankles`);
* "model": the plant's Gilchrist & Winter contact acts. The controller takes, by default
  (ControllerModel.contact_loads "predicted"), the contact model's loads along the reference (the
  trajectory's contact_loads: per foot and toe segment, each force at the foot's ankle), so the
  plant's floor acts as a spring-damper about the reference; or ("sensed") the contact forces the
  plant reports in its state (per foot force and centre of pressure, like force plates; at t = 0
  the contact law at the initial state, since no step has run yet), referred to the plant's ankles.
  Sensed loads on the toe cannot be cancelled a control period late: the floor's damping on a 10 g
  toe acts in microseconds (docs/control.md).

Residuals: with apply_residuals (default, thesis 7.3) the plant gets all 12 generalised forces,
the 9 joint moments plus the root residuals; without, only the joint moments and the root moves
as the applied forces make it. The residuals are reported either way.

`track(...)` (fes_gait.control.tracking) builds the models from parameter files and calls this.
"""

import time
from dataclasses import dataclass

import numpy as np

from fes_gait.control.controller import (
    PREDICTED,
    TrackingTarget,
    control_step,
    control_step_with_loads,
)
from fes_gait.control.sliding_mode import SwitchingState
from fes_gait.model import plant
from fes_gait.model.joints import JOINT_INDEX, N_COORDINATES, N_JOINTS
from fes_gait.model.plant import MeasuredGroundReaction, PlantState
from fes_gait.model.session import GroundReactionBuffer, PlantSession
from fes_gait.model.session_options import SessionOptions, steps_per_control_for
from fes_gait.patient.record import PatientRecorder

PLANT_GROUND = {"measured": "measured", "model": "contact", "none": "none"}
ANKLES = (JOINT_INDEX["r_ankle"], JOINT_INDEX["l_ankle"])


@dataclass(frozen=True, eq=False)  # arrays: identity equality
class TrackingRun:
    """Arrays of one closed-loop run, one row per control instant t (the state before the step)."""

    t: np.ndarray  # (K,)
    q: np.ndarray  # (K, 12)
    qd: np.ndarray  # (K, 12)
    q_ref: np.ndarray  # (K, 12)
    qd_ref: np.ndarray  # (K, 12)
    joint_moments: np.ndarray  # (K, 9) N m applied (after limits)
    demanded_joint_moments: np.ndarray  # (K, 9)
    residuals: np.ndarray  # (K, 3) root Fx, Fy [N], Mz [N m]
    error: np.ndarray  # (K, 12)
    sliding: np.ndarray  # (K, 12)
    ground_reactions: (
        np.ndarray
    )  # (K, 2, 3) per foot F_x, F_y, CoP x (0 for ankle-referred data) as sensed
    steps: int  # plant steps taken
    wall_time: float  # s spent in the loop
    final_state: PlantState
    patient: dict = (
        None  # with a patient: fes_gait.patient.record.PATIENT_RECORD arrays, one row per instant
    )
    fall_time_s: float = (
        None  # a patient's fall (plant.FallDetected) ended the run here; None: no fall
    )


def ground_source_of(plant_model):
    return {value: key for key, value in PLANT_GROUND.items()}[plant_model.ground]


def sensed_ground_reaction(ground, plant_reactions, reference_reaction=None):
    """The ground load the controller's inverse dynamics takes (module docstring).

    plant_reactions (2, 3): the plant's reported per-foot F_x, F_y, CoP x (ground "model");
    reference_reaction: the reference's MeasuredGroundReaction at this instant (ground "measured").
    """
    if ground == "measured":
        return reference_reaction
    if ground == "model":
        reactions = np.asarray(plant_reactions, dtype=float)
        return MeasuredGroundReaction(reactions[:, :2], np.zeros(2), reactions[:, 2])
    return None


def at_the_ankles(ankles, floor_height, reaction):
    """A ground reaction referred to the plant's ankle centres (2, 2): force, moment about the
    ankle.

    This is what force plates plus an ankle marker measure; the controller's own (possibly
    mismatched) geometry then does not move the reaction's line of action (thesis 5.3.1 / 7.3.1
    apply ground reactions at the ankle with the ankle moment).
    """
    if reaction is None or reaction.cop_x is None:
        return reaction
    forces = np.asarray(reaction.forces, dtype=float)
    ankles = np.asarray(ankles, dtype=float)
    arm_x = np.asarray(reaction.cop_x) - ankles[:, 0]
    arm_y = floor_height - ankles[:, 1]
    moments = (
        np.asarray(reaction.moments, dtype=float) + arm_x * forces[:, 1] - arm_y * forces[:, 0]
    )
    return MeasuredGroundReaction(forces, moments, None)


def answer_state(
    controller,
    controller_state,
    t,
    q,
    qd,
    plant_reactions,
    joint_positions,
    target,
    ground,
    reference_reaction=None,
    known=None,
):
    """The controller's answer to one plant state: what the library loop and sliding_mode_node
    both compute. plant_reactions (2, 3): the state's per-foot F_x, F_y, CoP x; joint_positions
    (9, 2): the state's joint centres (the ankles refer the ground load). Returns the output and
    the ground load it took, per foot.

    With the contact model's predicted loads (target.contact_loads: per foot and toe segment,
    each force at the foot's ankle) the controller's step adds their generalised forces on its
    own model after `known`, and the per-foot sums of their forces are the load it took."""
    if ground == "model" and controller.contact_loads == PREDICTED:
        if target.contact_loads is None:
            raise ValueError(
                "the reference carries no contact loads (contact_loads 'predicted'); "
                "use contact_loads 'sensed' or a reference stream that has them"
            )
        output, per_foot = control_step_with_loads(
            controller, controller_state, t, q, qd, target, None, known, target.contact_loads
        )
        return output, MeasuredGroundReaction(per_foot, np.zeros(2), None)
    sensed = sensed_ground_reaction(ground, plant_reactions, reference_reaction)
    ankles = np.asarray(joint_positions)[list(ANKLES)]
    at_ankles = at_the_ankles(ankles, controller.skeleton.contact.floor_height, sensed)
    return control_step(controller, controller_state, t, q, qd, target, at_ankles, known), sensed


def closed_loop(
    plant_model,
    controller,
    trajectory,
    reference=None,
    *,
    duration=None,
    apply_residuals=True,
    plant_dt=plant.DEFAULT_DT,
    disturbance=None,
    known_disturbance=None,
    initial_state=None,
    patient=None,
    each_control=None,
):
    """Run the loop from the trajectory's first frame; returns a TrackingRun.

    trajectory: anything with t, q, qd, qdd sampled at the control rate (a CoordinateTrajectory or
    a ReferenceStream); reference: the ReferenceStream carrying the ground reactions (ground
    "measured"). duration: simulated time (default: to the trajectory's last sample). disturbance:
    extra plant.PointForce items acting on the plant; known_disturbance: the generalised forces
    (12,) the controller knows of (e.g. the same forces, test C5), or a function (q) -> (12,). The
    plant side is a model.session.PlantSession, as in gait_sim_node. patient: a
    fes_gait.patient.PatientModel bound to plant_model (its reports go into run.patient); a
    patient's fall ends the run at the fall (run.fall_time_s), any other plant failure raises.
    each_control(k, session, view): called at every control instant before the plant advances (what
    other nodes of the graph do in that period: the FES controllers and the stimulator,
    fes_gait.fes.loop).
    """
    period = controller.period
    steps_per_control = steps_per_control_for(period, plant_dt)
    rate = 1.0 / (trajectory.t[1] - trajectory.t[0])
    if abs(rate * period - 1.0) > 1e-6:
        raise ValueError(
            f"the trajectory is sampled at {rate:g} Hz but the controller runs at "
            f"{1.0 / period:g} Hz"
        )
    ground = ground_source_of(plant_model)
    buffer = GroundReactionBuffer()
    if ground == "measured":
        if reference is None or not getattr(reference, "foot_names", ()):
            raise ValueError("ground 'measured' needs a reference stream with ground reactions")
        buffer.add_stream(reference)
    last = len(trajectory.t) - 1 if duration is None else int(round(duration / period))
    if last > len(trajectory.t) - 1:
        raise ValueError(
            f"duration {duration} s is longer than the trajectory ({trajectory.t[-1]:.3f} s)"
        )
    options = SessionOptions(
        step_size=plant_dt,
        steps_per_control=steps_per_control,
        apply_residuals=apply_residuals,
        initial_state="parameters",
    )
    session = PlantSession(
        options,
        trajectory.q[0],
        trajectory.qd[0],
        buffer,
        model=plant_model,
        initial_state=initial_state,
        point_forces=tuple(disturbance or ()),
        patient=patient,
    )
    count = last + 1
    patient_record = None if patient is None else PatientRecorder.of_patient(patient, count)
    record = {
        name: np.empty((count,) + shape)
        for name, shape in (
            ("q", (N_COORDINATES,)),
            ("qd", (N_COORDINATES,)),
            ("joint_moments", (N_JOINTS,)),
            ("demanded_joint_moments", (N_JOINTS,)),
            ("residuals", (3,)),
            ("error", (N_COORDINATES,)),
            ("sliding", (N_COORDINATES,)),
            ("ground_reactions", (2, 3)),
        )
    }
    controller_state = SwitchingState()
    contact_loads = getattr(trajectory, "contact_loads", None)
    if contact_loads is None:
        contact_loads = [None] * count
    # the per-step work below only indexes and copies (the loop's own overhead at 1 kHz,
    # docs/scale.md)
    q_ref, qd_ref, qdd_ref = trajectory.q, trajectory.qd, trajectory.qdd
    known_of_state = known_disturbance if callable(known_disturbance) else None
    measured = ground == "measured"
    predicted = (
        ground == "model" and controller.contact_loads == PREDICTED
    )  # the joint centres are not needed
    q_out, qd_out, moments_out = record["q"], record["qd"], record["joint_moments"]
    demanded_out, residuals_out, error_out = (
        record["demanded_joint_moments"],
        record["residuals"],
        record["error"],
    )
    sliding_out, reactions_out = record["sliding"], record["ground_reactions"]
    start = time.perf_counter()
    fall_time = None
    for k in range(count):
        view = session.view()
        known = known_disturbance if known_of_state is None else known_of_state(view.q)
        target = TrackingTarget(q_ref[k], qd_ref[k], qdd_ref[k], contact_loads[k])
        reference_reaction = buffer.at(session.stamp_ns()) if measured else None
        output, sensed = answer_state(
            controller,
            controller_state,
            session.t,
            view.q,
            view.qd,
            view.grf,
            None if predicted else view.joint_positions,
            target,
            ground,
            reference_reaction,
            known,
        )
        controller_state = output.state
        q_out[k], qd_out[k], moments_out[k] = view.q, view.qd, output.joint_moments
        demanded_out[k], residuals_out[k] = output.demanded_joint_moments, output.residuals
        error_out[k], sliding_out[k] = output.error, output.sliding
        if sensed is None:
            reactions_out[k] = 0.0
        else:
            reactions_out[k, :, :2] = sensed.forces
            reactions_out[k, :, 2] = 0.0 if sensed.cop_x is None else sensed.cop_x
        if each_control is not None:
            each_control(k, session, view)
        if k == last:
            break
        session.take_command(output.joint_moments, output.residuals)
        try:
            session.advance()
        except plant.FallDetected as fall:
            if patient is None:
                raise
            fall_time, count = fall.t, k + 1  # a patient who cannot walk falls: the run ends there
        if patient_record is not None:
            patient_record.add(k, session.patient_report)
        if fall_time is not None:
            break
    wall = time.perf_counter() - start
    return TrackingRun(
        t=np.arange(count) * period,
        q_ref=np.asarray(trajectory.q[:count]),
        qd_ref=np.asarray(trajectory.qd[:count]),
        steps=session.step_index,
        wall_time=wall,
        final_state=session.state,
        patient=None if patient_record is None else patient_record.arrays(count),
        fall_time_s=fall_time,
        **{name: values[:count] for name, values in record.items()},
    )
