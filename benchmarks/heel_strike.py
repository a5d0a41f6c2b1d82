"""Why the contact model's loads along a GCD reference spike at heel strike (issue 14,
docs/forces.md).

Prints, over the first 10 % of the right leg's cycle of vicon_normal.gcd (../shared/data), the
right foot's predicted contact load (the Gilchrist & Winter law along the reference, what
`contact_loads: predicted` feeds the controller), the heel element's compression and velocity, and
the same velocity without the reference's swing-leg lift (`CoordinateTrajectory.adaptation`,
subtracted with its time derivative): the difference is what unwinding the lift in loaded stance
adds. Then the peak horizontal load and where it is, the largest angular acceleration the floor
rule's changes add to each leg segment, and what a perfect tracker would demand along the
reference (the shipped controller's step at zero error with the predicted loads: raw joint moment
peaks per kg, root residual peaks). Figures only; nothing is asserted.

    python benchmarks/heel_strike.py
"""

import numpy as np
from inputs import VICON  # first: it puts the checkout first on sys.path

from fes_gait.control.controller import TrackingTarget  # noqa: E402
from fes_gait.control.loop import answer_state  # noqa: E402
from fes_gait.control.sliding_mode import SwitchingState  # noqa: E402
from fes_gait.control.tracking import prepare_tracking  # noqa: E402
from fes_gait.model import contact  # noqa: E402
from fes_gait.model.joints import JOINTS, ROOT_DOFS, SEGMENT_INDEX, SEGMENTS  # noqa: E402

HEEL = 0  # the rearmost element of the right foot (config/model_lister2004.yaml)


def element_velocities(model, q, qd, step=1e-6):
    """Velocities (18, 2) of the contact elements' attachment points (central difference along
    qd)."""
    ahead, behind = (
        contact.element_positions(model, q + sign * step * qd) for sign in (1.0, -1.0)
    )
    return (ahead - behind) / (2 * step)


def demanded_along_the_reference(setup, cycle):
    """Joint moments (K, 9) and residuals (K, 3) of the controller's step at zero error along the
    reference's analysed cycle, with the contact model's loads along it (what perfect tracking
    needs)."""
    trajectory, controller = setup.trajectory, setup.controller
    moments, residuals = [], []
    for k in np.flatnonzero(cycle):
        target = TrackingTarget(
            trajectory.q[k], trajectory.qd[k], trajectory.qdd[k], trajectory.contact_loads[k]
        )
        output, _ = answer_state(
            controller,
            SwitchingState(),
            trajectory.t[k],
            target.q,
            target.qd,
            None,
            None,
            target,
            "model",
        )
        moments.append(output.joint_moments)
        residuals.append(output.residuals)
    return np.array(moments), np.array(residuals)


def main():
    if VICON is None:
        print("vicon_normal.gcd (../shared/data) is not present")
        return
    setup = prepare_tracking(VICON, cycles=2, ground="model")
    trajectory, model, stride = (
        setup.trajectory,
        setup.plant_model.skeleton,
        setup.reference.stride_time,
    )
    loads = np.asarray(trajectory.contact_loads)
    adaptation = np.asarray(trajectory.adaptation)
    adaptation_rate = np.gradient(adaptation, trajectory.t, axis=0)
    law = model.contact
    cycle = (trajectory.t >= stride) & (trajectory.t < 2 * stride)
    print(
        "phase  right foot Fx, Fy [N]  heel compression [mm]  heel velocity [m/s]  "
        "without the lift  "
        "lift thigh/shank [deg]"
    )
    for k in np.flatnonzero(cycle & (trajectory.t < stride * 1.1))[::6]:
        q, qd = trajectory.q[k], trajectory.qd[k]
        unlifted_q, unlifted_qd = q.copy(), qd.copy()
        unlifted_q[ROOT_DOFS:] -= adaptation[k]
        unlifted_qd[ROOT_DOFS:] -= adaptation_rate[k]
        compression = (
            law.floor_height + law.rest_length - contact.element_positions(model, q)[HEEL, 1]
        )
        fx, fy = loads[k, 0, :2] + loads[k, 1, :2]
        lift = np.degrees(adaptation[k, [SEGMENT_INDEX["r_thigh"], SEGMENT_INDEX["r_shank"]]])
        heel_velocity = element_velocities(model, q, qd)[HEEL]
        unlifted_heel_velocity = element_velocities(model, unlifted_q, unlifted_qd)[HEEL]
        print(
            f"{trajectory.t[k] / stride - 1:.3f}  {fx:8.1f} {fy:7.1f}  {1000 * compression:8.1f}  "
            f"{np.array2string(heel_velocity, precision=2):>16s}  "
            f"{np.array2string(unlifted_heel_velocity, precision=2):>16s}  "
            f"{lift[0]:5.2f}/{lift[1]:5.2f}"
        )
    horizontal = np.abs(loads[cycle][:, :, 0]).max(axis=1)
    k = np.flatnonzero(cycle)[np.argmax(horizontal)]
    print(
        f"peak horizontal load on a contact segment {horizontal.max():.0f} N at phase "
        f"{trajectory.t[k] / stride - 1:.3f}; largest lift "
        f"{np.degrees(np.abs(adaptation)).max():.1f} deg"
    )
    added = np.abs(np.gradient(adaptation_rate, trajectory.t, axis=0)[cycle]).max(axis=0)
    print(
        "largest angular acceleration the floor rule adds [rad/s^2]: "
        + ", ".join(f"{name} {added[i]:.0f}" for i, name in enumerate(SEGMENTS) if added[i] > 0.0)
    )
    moments, residuals = demanded_along_the_reference(setup, cycle)
    mass = model.total_mass
    print(
        "perfect tracking along the reference, raw moment peaks [N m/kg]: "
        + ", ".join(
            f"{joint} {np.abs(moments[:, j]).max() / mass:.2f}" for j, joint in enumerate(JOINTS)
        )
    )
    print(
        f"  root residual peaks (raw): {np.hypot(residuals[:, 0], residuals[:, 1]).max():.0f} N, "
        f"{np.abs(residuals[:, 2]).max():.0f} N m"
    )


if __name__ == "__main__":
    main()
