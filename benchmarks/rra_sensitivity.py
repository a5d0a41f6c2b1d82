"""What residual reduction could still adjust on subject01 (issue 14, docs/residual_reduction.md).

Perfect tracking along the bundled subject01 walk with its measured ground reactions (the shipped
controller's step at zero error, every other control instant of the second cycle): the root
residual moment Mz, 20 Hz, and how it changes when one thing RRA may adjust changes: the trunk and
pelvis centres of mass (1 cm), the leg and trunk masses (10 %, inertias alike), a constant trunk or
pelvis tilt (1 deg). Then the least-squares combination of all of them, unbounded, as the best any
such adjustment could do. First, what Mz is made of: its split by segment
(fes_gait.control.residual_parts) at its largest peaks, 20 Hz. Figures only; nothing is asserted.
The time-varying trunk and pelvis angle corrections that residual reduction now makes go beyond
this table (docs/residual_reduction.md).

    python benchmarks/rra_sensitivity.py
"""

import dataclasses

import numpy as np
from inputs import SUBJECT01  # first: it puts the checkout first on sys.path

from fes_gait.control.metrics import lowpass_periodic  # noqa: E402
from fes_gait.control.residual_parts import residual_moment_parts  # noqa: E402
from fes_gait.control.residual_reduction import perfect_tracking_residuals  # noqa: E402
from fes_gait.control.tracking import prepare_tracking  # noqa: E402
from fes_gait.model.joints import (  # noqa: E402
    N_COORDINATES,
    ROOT_DOFS,
    SEGMENT_INDEX,
    SEGMENTS,
)
from fes_gait.model.session import GroundReactionBuffer  # noqa: E402

LEGS = ("r_thigh", "l_thigh", "r_shank", "l_shank", "r_foot", "l_foot")
EVERY = 2  # control instants: every other one (500 Hz is enough below the 20 Hz filter)


def residual_moments(setup, buffer, instants, model, offset=None):
    """Root residual moment (K,) of perfect tracking at the instants, on `model`, the reference's
    angles plus `offset` (12,) if given."""
    controller = dataclasses.replace(setup.controller, skeleton=model)
    trajectory = setup.trajectory
    q = trajectory.q[instants] if offset is None else trajectory.q[instants] + offset
    residuals = perfect_tracking_residuals(
        controller,
        buffer,
        trajectory.t[instants],
        q,
        trajectory.qd[instants],
        trajectory.qdd[instants],
    )
    return lowpass_periodic(residuals[:, 2], 1.0 / (setup.controller.period * EVERY))


def with_com(model, segment, shift):
    coms = model.segment_coms.copy()
    coms[SEGMENT_INDEX[segment]] += shift
    return dataclasses.replace(model, segment_coms=coms)


def with_masses(model, segments, factor):
    masses, inertias = model.segment_masses.copy(), model.segment_inertias.copy()
    for segment in segments:
        masses[SEGMENT_INDEX[segment]] *= factor
        inertias[SEGMENT_INDEX[segment]] *= factor
    return dataclasses.replace(
        model, segment_masses=masses, segment_inertias=inertias, total_mass=float(masses.sum())
    )


def tilt(segment, degrees):
    offset = np.zeros(N_COORDINATES)
    offset[ROOT_DOFS + SEGMENT_INDEX[segment]] = np.radians(degrees)
    return offset


def print_parts(setup, buffer, instants, rate, base):
    """The 20 Hz residual moment's parts by segment at its three largest peaks (% of the cycle)."""
    trajectory = setup.trajectory
    loads = [buffer.at(int(round(trajectory.t[k] * 1e9))) for k in instants]
    parts = residual_moment_parts(
        setup.controller.skeleton,
        trajectory.q[instants],
        trajectory.qd[instants],
        trajectory.qdd[instants],
        [load.forces for load in loads],
        [load.moments for load in loads],
        [load.cop_x for load in loads],
    )
    filtered = {name: lowpass_periodic(part, rate) for name, part in parts.items()}
    magnitude = np.abs(base)
    peaks = [
        k for k in range(len(base)) if magnitude[k] == magnitude[max(k - 25, 0) : k + 26].max()
    ]
    peaks = sorted(peaks, key=lambda k: -magnitude[k])[:3]
    phase = (trajectory.t[instants] - trajectory.t[instants[0]]) / setup.reference.stride_time
    print("root residual moment by segment (20 Hz, N m; Mz = the segments' sum less ground):")
    print(f"{'% cycle':>9s} {'Mz':>7s} " + " ".join(f"{n:>7s}" for n in (*SEGMENTS, "ground")))
    for k in sorted(peaks):
        print(
            f"{100 * phase[k]:9.1f} {base[k]:7.1f} "
            + " ".join(f"{filtered[n][k]:7.1f}" for n in (*SEGMENTS, "ground"))
        )


def main():
    setup = prepare_tracking(SUBJECT01, cycles=2, ground="measured")
    buffer = GroundReactionBuffer()
    buffer.add_stream(setup.stream)
    stride, t = setup.reference.stride_time, setup.trajectory.t
    instants = np.flatnonzero((t >= stride) & (t < 2 * stride))[::EVERY]
    model = setup.controller.skeleton
    base = residual_moments(setup, buffer, instants, model)
    varying = base - base.mean()
    print(
        "subject01, perfect tracking, root residual moment (20 Hz): peak "
        f"{np.abs(base).max():.1f} N m, "
        f"mean {base.mean():.1f} N m, peak without the mean {np.abs(varying).max():.1f} N m"
    )
    print_parts(setup, buffer, instants, 1.0 / (setup.controller.period * EVERY), base)
    candidates = {
        "trunk centre of mass x +1 cm": (with_com(model, "body", [0.01, 0.0]), None),
        "trunk centre of mass y +1 cm": (with_com(model, "body", [0.0, 0.01]), None),
        "pelvis centre of mass x +1 cm": (with_com(model, "pelvis", [0.01, 0.0]), None),
        "leg masses +10 %": (with_masses(model, LEGS, 1.1), None),
        "trunk mass +10 %": (with_masses(model, ("body",), 1.1), None),
        "trunk tilt +1 deg": (model, tilt("body", 1.0)),
        "pelvis tilt +1 deg": (model, tilt("pelvis", 1.0)),
    }
    changes = []
    for name, (candidate, offset) in candidates.items():
        change = residual_moments(setup, buffer, instants, candidate, offset) - base
        changes.append(change)
        print(
            f"{name:30s} changes Mz by {change.mean():+6.2f} N m on average, "
            f"{change.min():+6.2f} to "
            f"{change.max():+6.2f}; correlation of its varying part with Mz's "
            f"{np.corrcoef(change - change.mean(), varying)[0, 1]:+.2f}"
        )
    basis = np.column_stack(changes)
    units, *_ = np.linalg.lstsq(basis, -base, rcond=None)
    print(
        "least squares over all of them (unbounded, in the units above): "
        + ", ".join(f"{name} x {unit:+.1f}" for name, unit in zip(candidates, units))
    )
    print(f"  Mz left: peak {np.abs(base + basis @ units).max():.1f} N m")


if __name__ == "__main__":
    main()
