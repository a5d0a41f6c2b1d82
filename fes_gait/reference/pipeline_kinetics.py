"""The chapter-5 pipeline's kinetic steps (`pipeline` steps 1 and 10): each foot's ground
reaction and the joint moments, resampled linearly onto the reference's phases (not
differentiated), mirrored for one-leg data and scaled by the mass where given per kg.

Split from `pipeline` (which orders the steps and checks the options) so that the rules about
forces stand in one module, beside the kinematic steps in `pipeline_kinematics`.
"""

from types import MappingProxyType

import numpy as np

from fes_gait.model.joints import JOINT_INDEX, JOINTS, N_JOINTS
from fes_gait.reference.errors import ReferenceDataError
from fes_gait.reference.gait_data import LEFT, PHASE, RIGHT, SIDES, frozen_array
from fes_gait.reference.trajectory import FootReaction


def _periodic_values(clock, base, values, own_phase):
    """Linear, periodic interpolation of (n, ...) channel samples at own phases."""
    phases = clock.phase_of_base(base)
    keep = (phases >= 0.0) & (phases < 1.0 - 1e-12)
    values = np.asarray(values)[keep]
    flat = values.reshape(len(values), -1)
    out = np.column_stack(
        [np.interp(own_phase, phases[keep], flat[:, c], period=1.0) for c in range(flat.shape[1])]
    )
    return out.reshape((len(own_phase),) + values.shape[1:])


def foot_reactions(data, feet, clock, phase, source_side, mirrored):
    """Each foot's reaction at reference phases: plates on one foot sum; the centre of
    pressure is their load-weighted mean (the moments about it then simply add)."""
    result = {}
    for side in SIDES:
        read_side, later = (
            (source_side, 0.0 if side == source_side else 0.5) if mirrored else (side, 0.0)
        )
        foot = feet[read_side]
        if not foot:
            raise ReferenceDataError(
                data.source, f"ground reactions for one foot only: none for the {read_side}"
            )
        for reaction in foot:
            if not clock.covers(reaction.base):
                raise ReferenceDataError(
                    data.source,
                    f"ground reaction {reaction.name!r} does not cover the "
                    f"cycle {clock.start:g}..{clock.start + clock.extent:g}",
                )
        own = clock.own_phase(phase, read_side, later)
        force = sum(_periodic_values(clock, r.base, r.force, own) for r in foot)
        moment = sum(_periodic_values(clock, r.base, r.moment_z, own) for r in foot)
        with_cop = [r for r in foot if r.cop_x is not None]
        cop = None
        if with_cop:
            cops = np.column_stack(
                [_periodic_values(clock, r.base, r.cop_x, own) for r in with_cop]
            )
            loads = np.column_stack(
                [
                    np.maximum(_periodic_values(clock, r.base, r.vertical, own), 0.0)
                    for r in with_cop
                ]
            )
            total = loads.sum(axis=1)
            cop = np.where(
                total > 1.0, (cops * loads).sum(axis=1) / np.maximum(total, 1.0), cops[:, 0]
            )
        result[side] = {
            "force": force,
            "moment_z": moment,
            "cop_x": cop,
            "moment_point": foot[0].moment_point,
            "per_kg": foot[0].moment_per_kg,
        }
    return result


def reference_reactions(feet, mass, belt_speed, t, source):
    result = {}
    for side, foot in feet.items():
        moment = foot["moment_z"]
        if foot["per_kg"]:
            if mass is None:
                raise ReferenceDataError(
                    source, "ground-reaction moments are per kg and the mass is unknown"
                )
            moment = moment * mass
        cop = foot["cop_x"]
        if cop is not None and belt_speed:
            cop = cop + belt_speed * t
        result[side] = FootReaction(
            frozen_array(foot["force"]),
            frozen_array(moment),
            None if cop is None else frozen_array(cop),
            foot["moment_point"],
        )
    return MappingProxyType(result)


def reference_moments(data, clock, phase, source_side, mirrored, mass, notes):
    series = data.moments
    if series is None:
        return None, None
    if data.base_kind != PHASE and not clock.covers(series.base):
        notes.append(
            f"joint moments cover {series.base[0]:g}..{series.base[-1]:g} s, not the "
            "cycle: dropped"
        )
        return None, None
    if data.moments_per_kg and mass is None:
        notes.append(
            "joint moments are per kg and the mass is unknown (no mass, no ground reactions): "
            "dropped; pass mass="
        )
        return None, None
    scale = mass if data.moments_per_kg else 1.0
    moments = np.full((len(phase), N_JOINTS), np.nan)
    sd = np.full((len(phase), N_JOINTS), np.nan)
    for joint in JOINTS:
        side = {"r": RIGHT, "l": LEFT}.get(joint[0]) if joint[1] == "_" else None
        read_side, later = side, 0.0
        if side is not None and mirrored:
            read_side, later = source_side, (0.0 if side == source_side else 0.5)
        name = joint if side is None else f"{read_side[0]}{joint[1:]}"
        own = clock.own_phase(phase, read_side, later)
        for table, out in ((series.values, moments), (series.sd, sd)):
            if name in table:
                out[:, JOINT_INDEX[joint]] = scale * _periodic_values(
                    clock, series.base, table[name], own
                )
    if mirrored:
        notes.append("other leg's moments = the measured leg's half a cycle later")
    return frozen_array(moments), (frozen_array(sd) if series.sd else None)
