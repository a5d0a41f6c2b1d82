"""Compile and cache the numba kernels of one copy of fes_gait once, at set-up.

Nodes otherwise compile them at their first start (about 20 s on 2 cores), where a graph's
start-up timeouts or a Ctrl-C would meet a half-written cache; and in a test run every process
that meets a cold kernel (both xdist workers, each node a test starts) compiles it again.
scripts/setup_env.sh runs it twice: from outside the checkout for the installed copy (the one
`ros2 run` and `fes-gait run` start), and with PYTHONPATH at the checkout for the copy the tests
and the nodes they start with `python -m` import. Besides the node path it calls the library
entry points the tests call directly (muscle step, contact loads, forward dynamics).
"""

import numpy as np

from fes_gait.activation.estimator import estimate_step, initial_estimator_state, make_estimator
from fes_gait.control.config import load_controller
from fes_gait.control.controller import TrackingTarget, control_step
from fes_gait.control.sliding_mode import SwitchingState
from fes_gait.model import skeleton
from fes_gait.model.contact import CONTACT_SEGMENTS, contact_segment_loads, segment_load_forces
from fes_gait.model.joints import JOINTS, N_JOINTS, RESIDUALS, ROOT_DOFS, joint_angles
from fes_gait.model.muscle_dynamics import (
    initial_muscle_state,
    muscle_step,
    rigid_tendon_fibre_length,
)
from fes_gait.model.muscle_geometry import musculotendon_geometry
from fes_gait.model.plant import initial_state
from fes_gait.model.plant_config import PlantOptions, build_plant_model
from fes_gait.model.session import GroundReactionBuffer, PlantSession
from fes_gait.model.session_options import SessionOptions


def main():
    for ground in ("contact", "measured"):
        options = SessionOptions(
            plant=PlantOptions(muscles=True, ground=ground), initial_state="parameters"
        )
        q0 = initial_state(build_plant_model(options.plant)).q
        buffer = GroundReactionBuffer()
        for t_ns in (0, 500_000, 1_000_000):
            buffer.add(
                t_ns, ["r_foot", "l_foot"], [0.0, 0.0], [400.0, 400.0], [0.1, 0.1], [0.0, 0.0]
            )
        session = PlantSession(options, q0, np.zeros(12), buffer)
        session.take_moments(0, JOINTS, np.zeros(N_JOINTS), RESIDUALS, np.zeros(3))
        session.advance()
        view = session.view()
    controller = load_controller()
    control_step(
        controller,
        SwitchingState(),
        0.0,
        view.q,
        view.qd,
        TrackingTarget(view.q, view.qd, np.zeros(12)),
    )
    for strategy in ("thesis", "static_optimisation"):
        estimator = make_estimator(strategy=strategy)
        state = initial_estimator_state(estimator)
        for k in range(2):
            state, _ = estimate_step(
                estimator, state, 0.001 * k, joint_angles(view.q[ROOT_DOFS:]), np.ones(N_JOINTS)
            )
    warm_library_entry_points(view.q, view.qd)
    print("[setup] numba kernels compiled and cached")


def warm_library_entry_points(q, qd):
    model = build_plant_model(PlantOptions(muscles=True, ground="contact"))
    skeleton.forward_dynamics(model.skeleton, q, qd, np.zeros(len(q)))
    contact_segment_loads(model.skeleton, q, qd)
    segment_load_forces(model.skeleton, q, np.zeros((len(CONTACT_SEGMENTS), 3)))
    muscles = model.muscle_model
    angles = joint_angles(q[ROOT_DOFS:])
    state = initial_muscle_state(muscles, angles)
    excitation = np.full(muscles.n_muscles, 0.1)
    muscle_step(muscles, state, angles, np.zeros(N_JOINTS), excitation, 0.0005)
    rigid_tendon_fibre_length(muscles, musculotendon_geometry(muscles, angles)[0])


if __name__ == "__main__":
    main()
