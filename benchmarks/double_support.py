"""Where the raw joint moment peaks of a tracked GCD come from (issue 14; docs/forces.md).

`fes-gait track`'s shipped defaults (contact model, full passive plant) on a reference: each
foot's vertical load over the analysed cycle (in body weights, at the phases printed), when each
foot's load starts and ends against the reference's heel strikes and toe offs, and the raw
(unfiltered) joint moment peaks with their phase. Figures only; nothing is asserted.

    python benchmarks/double_support.py [REFERENCE]   (default: ../shared/data/vicon_normal.gcd)
"""

import sys

import numpy as np
from inputs import VICON  # first: it puts the checkout first on sys.path

from fes_gait.control.metrics import analysed_cycle  # noqa: E402
from fes_gait.control.tracking import track  # noqa: E402
from fes_gait.model.joints import JOINTS  # noqa: E402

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
    for p in PHASES:
        k = int(np.argmin(np.abs(phase - p)))
        print(
            f"{100 * p:5.1f} %: vertical load right {loads[k, 0, 1] / weight:4.2f} BW, "
            f"left {loads[k, 1, 1] / weight:4.2f} BW"
        )
    moments = run.joint_moments[cycle] / skeleton.total_mass
    for j, joint in enumerate(JOINTS):
        k = int(np.argmax(np.abs(moments[:, j])))
        print(f"raw {joint} moment peak {moments[k, j]:+.2f} N m/kg at {100 * phase[k]:.1f} %")


if __name__ == "__main__":
    if len(sys.argv) < 2 and VICON is None:
        sys.exit("no reference given and ../shared/data/vicon_normal.gcd is absent")
    main(sys.argv[1] if len(sys.argv) > 1 else VICON)
