"""Where the raw joint moment peaks of a tracked GCD come from (issue 14; docs/forces.md).

`fes-gait track`'s shipped defaults (contact model, full passive plant) on a reference: each
foot's vertical load over the analysed cycle (in body weights, at the phases printed) with the
reference's thigh adaptation (the GCD leg lift, degrees) and the height of the foot's lowest
contact point above the floor along the reference (mm; the springs reach rest_length), when each
foot's load starts and ends against the reference's heel strikes and toe offs, and the raw
(unfiltered) joint moment peaks with their phase. Figures only; nothing is asserted.

    python benchmarks/double_support.py [REFERENCE]   (default: ../shared/data/vicon_normal.gcd)
"""

import sys

import numpy as np
from inputs import VICON  # first: it puts the checkout first on sys.path

from fes_gait.control.metrics import analysed_cycle  # noqa: E402
from fes_gait.control.tracking import track  # noqa: E402
from fes_gait.model import skeleton as body  # noqa: E402
from fes_gait.model.joints import JOINTS, SEGMENT_INDEX  # noqa: E402

PHASES = (0.0, 0.02, 0.05, 0.08, 0.10, 0.12, 0.14, 0.16, 0.50, 0.52, 0.55, 0.58, 0.60, 0.62, 0.64)


def main(reference):
    result = track(reference)
    run, stride = result.run, result.reference.stride_time
    cycle = np.flatnonzero(analysed_cycle(run, stride, result.reference.cycles))
    loads = run.ground_reactions[cycle]
    phase = (run.t[cycle] - run.t[cycle][0]) / stride
    skeleton = result.plant_model.skeleton
    weight = float(skeleton.total_mass * -skeleton.gravity[1])
    events = result.reference.events
    print(
        f"{reference}: reference events (% cycle): right heel strike "
        f"{100 * events.right_heel_strike:.1f}, left toe off {100 * events.left_toe_off:.1f}, "
        f"left heel strike {100 * events.left_heel_strike:.1f}, right toe off "
        f"{100 * events.right_toe_off:.1f}"
    )
    for foot, name in enumerate(("right", "left")):
        loaded = (loads[:, foot, 1] > 1.0).astype(int)
        changes = np.flatnonzero(np.diff(loaded)) + 1
        print(
            f"{name} foot's load "
            + ", ".join(
                f"{'starts' if loaded[k] else 'ends'} at {100 * phase[k]:.1f} %" for k in changes
            )
        )
    trajectory, contact = result.trajectory, skeleton.contact
    adaptation = np.degrees(np.asarray(trajectory.adaptation))
    print(f"contact springs' rest length {1000 * contact.rest_length:.1f} mm")
    for p in PHASES:
        k = int(np.argmin(np.abs(phase - p)))
        sample = int(np.searchsorted(trajectory.t, run.t[cycle[k]] - 1e-9))
        row = []
        for foot, side in enumerate("rl"):
            lowest = min(
                body.point_position(skeleton, trajectory.q[sample], segment, point)[1]
                for segment, point, owner in zip(
                    contact.element_segments, contact.element_points, contact.element_feet
                )
                if owner == foot
            )
            row.append(
                f"{side}: load {loads[k, foot, 1] / weight:4.2f} BW, thigh adaptation "
                f"{adaptation[sample, SEGMENT_INDEX[f'{side}_thigh']]:+5.2f} deg, lowest point "
                f"{1000 * (lowest - contact.floor_height):6.1f} mm"
            )
        print(f"{100 * p:5.1f} %: " + "; ".join(row))
    moments = run.joint_moments[cycle] / skeleton.total_mass
    for j, joint in enumerate(JOINTS):
        k = int(np.argmax(np.abs(moments[:, j])))
        print(f"raw {joint} moment peak {moments[k, j]:+.2f} N m/kg at {100 * phase[k]:.1f} %")


if __name__ == "__main__":
    if len(sys.argv) < 2 and VICON is None:
        sys.exit("no reference given and ../shared/data/vicon_normal.gcd is absent")
    main(sys.argv[1] if len(sys.argv) > 1 else VICON)
