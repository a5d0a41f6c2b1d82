"""The 94 musculotendon units of Lister (2004): parameters, loader and the public muscle API.

Thesis Appendix C gives 43 right-leg units and 4 lumbar units per side; the left side is the right
side mirrored in z (thesis 6.4.3). Names are ``r_<muscle>`` / ``l_<muscle>``, ordered: 43 right
leg, 43 left leg, 4 right lumbar, 4 left lumbar (``MuscleModel.names``).

Geometry (thesis 6.5) lives in :mod:`fes_gait.model.muscle_geometry`, activation and contraction
dynamics (thesis 6.4) in :mod:`fes_gait.model.muscle_dynamics`; both are re-exported here, so
callers import one module.

Frames (docs/muscles.md): every path point stays in the Delp (1990) / gait2392 frame it was copied
from, and that frame is fixed in its segment at an ``origin`` relative to the segment's proximal
joint centre (config ``frames``). The joint centres are the thesis joint vectors
(``MuscleModel.joint_centres``), so the muscle geometry is self-contained and can be checked
against the skeleton. Positions are expressed in a pelvis frame whose origin is the lumbar joint;
only the sagittal rotations move points (z stays), and lengths are 3-D distances.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import pathlib

import numpy as np
import yaml

from fes_gait.paths import config_file
from .config_fields import ConfigFields, LineLoader
from .joints import JOINT_DEFINITIONS, JOINT_INDEX, JOINTS, N_JOINTS, SEGMENT_INDEX, SEGMENTS
from .muscle_curves import pack_contraction_constants, pack_muscle_table
from .muscle_dynamics import (
    MuscleState,
    equilibrium_fibre_length,
    initial_muscle_state,
    muscle_step,
    rigid_tendon_fibre_length,
)
from .muscle_forces import (
    force_terms,
    joint_moment_limits,
    max_active_force,
    moments_for_activations,
)
from .muscle_geometry import (
    joint_centre_positions,
    musculotendon_geometry,
    musculotendon_velocities,
    pack_geometry,
)

__all__ = [
    "MuscleModel",
    "MuscleState",
    "DEFAULT_CONFIG",
    "load_muscle_model",
    "musculotendon_geometry",
    "musculotendon_velocities",
    "joint_centre_positions",
    "initial_muscle_state",
    "equilibrium_fibre_length",
    "muscle_step",
    "force_terms",
    "max_active_force",
    "rigid_tendon_fibre_length",
    "moments_for_activations",
    "joint_moment_limits",
    "knee_condition_range",
]

DEFAULT_CONFIG = config_file("muscles_lister2004.yaml")

_SIDE_JOINTS = ("hip", "knee", "ankle", "toe")
_SEGMENT_KINDS = ("body", "pelvis", "thigh", "shank", "foot", "toe")
_CONTRACTION_KEYS = (
    "tendon_slope",
    "tendon_strain_at_f_max",
    "max_contraction_velocity",
    "active_force_length_shape",
    "passive_shape",
    "passive_strain_at_f_max",
    "force_velocity_shape",
    "eccentric_force_max",
    "fibre_damping",
    "max_pennation_deg",
    "min_fibre_ratio",
    "rigid_tendon_below_ratio",
)


def _readonly(array, dtype=float):
    out = np.array(array, dtype=dtype)
    out.setflags(write=False)
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class MuscleModel:
    """Immutable description of the 94 units (arrays are read-only; index i follows ``names``).

    Path points are stored flattened: unit i uses points ``path_start[i]:path_start[i+1]``, each
    fixed in segment ``point_segment`` (index into joints.SEGMENTS) at ``point_local`` [m],
    relative to that segment's proximal joint centre (the pelvis: the lumbar joint), segment axes.
    A point with ``point_condition_joint >= 0`` is on the path only while that joint angle lies in
    ``point_condition_range`` (this project's sign convention).
    """

    names: tuple
    joint_centres: np.ndarray  # (9, 3) joint centre in its proximal segment frame (see module doc)
    f_max: np.ndarray  # (94,) N
    l_opt: np.ndarray  # (94,) m, optimal fibre length
    l_ts: np.ndarray  # (94,) m, tendon slack length
    pennation: np.ndarray  # (94,) rad, at optimal fibre length
    rigid_tendon: np.ndarray  # (94,) bool
    crossed_joints: np.ndarray  # (94, 9) bool: joints between the unit's first and last segment
    path_start: np.ndarray  # (95,) int
    point_segment: np.ndarray  # (P,) int
    point_local: np.ndarray  # (P, 3) m
    point_condition_joint: np.ndarray  # (P,) int, -1 = always on the path
    point_condition_range: np.ndarray  # (P, 2) rad
    activation_rate: float  # 1/s
    tendon_slope: float
    tendon_strain_at_f_max: float
    max_contraction_velocity: float  # l_opt per s
    active_force_length_shape: float
    passive_shape: float
    passive_strain_at_f_max: float
    force_velocity_shape: float
    eccentric_force_max: float
    fibre_damping: float
    max_pennation: float  # rad
    min_fibre_ratio: float
    source: str

    @property
    def n_muscles(self):
        return len(self.names)

    def index(self, name):
        """Position of a unit in every per-muscle array."""
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"unknown muscle {name!r}") from None

    @functools.cached_property
    def kernel_arrays(self):
        """Packed arrays for the numba kernels, built once per model: (joint table, point floats,
        point ints, path start, muscle table, contraction constants). A numba-compiled plant can
        call muscle_dynamics.step_kernel(state.values, angles, velocities, excitation, dt,
        *kernel_arrays)."""
        arrays = pack_geometry(self) + (pack_muscle_table(self), pack_contraction_constants(self))
        return tuple(_readonly(array, dtype=array.dtype) for array in arrays)


# ----------------------------------------------------------------------------------------------
# loading


def knee_condition_range(thesis_kind, thesis_limit):
    """Knee-flexion interval in which a conditional (wrapping) point is on the path.

    The thesis copies gait2392's knee sign (knee_angle negative in flexion): kind ``Max`` means
    active for knee_angle <= limit, ``Min`` for knee_angle >= limit. This project's knee angle is
    flexion = -knee_angle, so ``Max`` becomes flexion >= -limit and ``Min`` flexion <= -limit.
    """
    if thesis_kind == "Max":
        return (-thesis_limit, math.inf)
    if thesis_kind == "Min":
        return (-math.inf, -thesis_limit)
    raise ValueError(f"condition kind must be 'Max' or 'Min', got {thesis_kind!r}")


def _mirror(vector):
    return vector * np.array([1.0, 1.0, -1.0])


def _segment_name(kind, side):
    """joints.SEGMENTS name of a segment kind on one side ('r'/'l'; trunk segments have no
    side)."""
    return kind if kind in ("body", "pelvis") else f"{side}_{kind}"


def _segment_chain_joints():
    """For each segment, the joints between it and the pelvis (joints.JOINT_DEFINITIONS)."""
    parent = {distal: (proximal, joint) for joint, proximal, distal, _ in JOINT_DEFINITIONS}
    chains = {}
    for segment in SEGMENTS:
        joints, current = [], segment
        while current in parent:
            current, joint = parent[current]
            joints.append(JOINT_INDEX[joint])
        chains[SEGMENT_INDEX[segment]] = joints
    return chains


def load_muscle_model(
    path=None, *, height_scale=1.0, force_scale=1.0, rigid_tendon_below_ratio=None
):
    """Build the :class:`MuscleModel` from a config file (default
    ``config/muscles_lister2004.yaml``).

    ``height_scale`` multiplies every length (points, joint centres, l_opt, l_ts): the thesis
    scales the default 1.75 m model by TotalHeight / 1.75 (5.4.3). ``force_scale`` multiplies every
    f_max. ``rigid_tendon_below_ratio`` overrides the config threshold on l_ts / l_opt below which
    a unit's tendon is treated as rigid (0 = every tendon elastic).
    """
    path = pathlib.Path(path) if path is not None else DEFAULT_CONFIG
    cfg = ConfigFields(path)
    if not height_scale > 0 or not force_scale > 0:
        raise ValueError(
            f"height_scale and force_scale must be > 0, got {height_scale!r}, {force_scale!r}"
        )
    try:
        with open(path, encoding="utf-8") as stream:
            data = yaml.load(stream, Loader=LineLoader)
    except OSError as error:
        raise ValueError(f"{path}: cannot read muscle config: {error}") from error
    except yaml.YAMLError as error:
        raise ValueError(f"{path}: malformed YAML: {error}") from error
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a mapping at the top level")

    frames = {}
    for name, node in cfg.get(data, "frames", "frames").items():
        kind = cfg.get(node, "segment", f"frames.{name}")
        if kind not in _SEGMENT_KINDS:
            cfg.fail(
                f"frames.{name}.segment",
                f"unknown segment {kind!r} (expected one of {_SEGMENT_KINDS})",
                node,
            )
        frames[name] = (kind, cfg.vector(node, "origin", f"frames.{name}"))

    centres_node = cfg.get(data, "joint_centres", "joint_centres")
    right_centres = {
        name: cfg.vector(
            cfg.get(centres_node, name, "joint_centres"), "centre", f"joint_centres.{name}"
        )
        for name in ("lumbar",) + _SIDE_JOINTS
    }
    joint_centres = np.zeros((N_JOINTS, 3))
    for joint in JOINTS:
        if joint == "lumbar":
            joint_centres[JOINT_INDEX[joint]] = right_centres["lumbar"]
        else:
            side, kind = joint.split("_")
            centre = right_centres[kind]
            joint_centres[JOINT_INDEX[joint]] = centre if side == "r" else _mirror(centre)

    activation_rate = cfg.number(
        cfg.get(data, "activation", "activation"), "rate", "activation", positive=True
    )
    contraction_node = cfg.get(data, "contraction", "contraction")
    contraction = {
        key: cfg.number(contraction_node, key, "contraction", minimum=0.0)
        for key in _CONTRACTION_KEYS
    }
    for key in (
        "tendon_slope",
        "tendon_strain_at_f_max",
        "max_contraction_velocity",
        "active_force_length_shape",
        "passive_shape",
        "passive_strain_at_f_max",
        "force_velocity_shape",
        "min_fibre_ratio",
    ):
        if contraction[key] <= 0:
            cfg.fail(f"contraction.{key}", "must be > 0", contraction_node)
    if contraction["tendon_strain_at_f_max"] * contraction["tendon_slope"] <= 1.0:
        cfg.fail(
            "contraction",
            "tendon_strain_at_f_max * tendon_slope must exceed 1 (the linear region must reach "
            "F_max after a toe region)",
            contraction_node,
        )
    if contraction["eccentric_force_max"] <= 1.0:
        cfg.fail("contraction.eccentric_force_max", "must be > 1", contraction_node)
    if not 0.0 < contraction["max_pennation_deg"] < 90.0:
        cfg.fail("contraction.max_pennation_deg", "must lie in (0, 90)", contraction_node)
    rigid_ratio = (
        contraction["rigid_tendon_below_ratio"]
        if rigid_tendon_below_ratio is None
        else float(rigid_tendon_below_ratio)
    )

    muscle_nodes = cfg.get(data, "muscles", "muscles")
    if not isinstance(muscle_nodes, list) or not muscle_nodes:
        cfg.fail("muscles", "expected a non-empty list", data)
    leg, lumbar, seen = [], [], set()
    for i, node in enumerate(muscle_nodes):
        where = f"muscles[{i}]"
        name = cfg.get(node, "name", where)
        if not isinstance(name, str) or name in seen:
            cfg.fail(f"{where}.name", f"missing or duplicate name {name!r}", node)
        seen.add(name)
        where = f"muscles[{i}] ({name})"
        unit = {
            "name": name,
            "f_max": cfg.number(node, "f_max", where, positive=True),
            "l_opt": cfg.number(node, "l_opt", where, positive=True),
            "l_ts": cfg.number(node, "l_ts", where, positive=True),
            "pennation": math.radians(
                cfg.number(
                    node,
                    "pennation_deg",
                    where,
                    minimum=0.0,
                    maximum=contraction["max_pennation_deg"],
                )
            ),
            "path": [],
        }
        points = cfg.get(node, "path", where)
        if not isinstance(points, list) or len(points) < 2:
            cfg.fail(f"{where}.path", "needs at least 2 points", node)
        for k, point in enumerate(points):
            pwhere = f"{where}.path[{k}]"
            frame = cfg.get(point, "frame", pwhere)
            if frame not in frames:
                cfg.fail(
                    f"{pwhere}.frame",
                    f"unknown frame {frame!r} (defined: {sorted(frames)})",
                    point,
                )
            kind, origin = frames[frame]
            condition = None
            if "condition" in point:
                cnode = point["condition"]
                joint = cfg.get(cnode, "joint", f"{pwhere}.condition")
                if joint != "knee":
                    cfg.fail(
                        f"{pwhere}.condition.joint",
                        f"only knee conditions are defined, got {joint!r}",
                        cnode,
                    )
                try:
                    bounds = knee_condition_range(
                        cfg.get(cnode, "thesis_kind", f"{pwhere}.condition"),
                        cfg.number(cnode, "thesis_limit_rad", f"{pwhere}.condition"),
                    )
                except ValueError as error:
                    cfg.fail(f"{pwhere}.condition", str(error), cnode)
                condition = (joint, bounds)
            unit["path"].append((kind, cfg.vector(point, "point", pwhere) + origin, condition))
        if sum(1 for _, _, c in unit["path"] if c is None) < 2:
            cfg.fail(f"{where}.path", "needs at least 2 unconditional points", node)
        kinds = [kind for kind, _, _ in unit["path"]]
        if kinds[0] == kinds[-1]:
            cfg.fail(
                f"{where}.path",
                "first and last point lie on the same segment: the unit crosses no joint",
                node,
            )
        group = node.get("group")
        is_lumbar = "body" in kinds
        if is_lumbar and set(kinds) != {"body", "pelvis"}:
            cfg.fail(f"{where}.path", "a trunk unit may only use body and pelvis points", node)
        if (group == "Lumbar") != is_lumbar:
            cfg.fail(
                f"{where}.group", "group 'Lumbar' must go with body points and vice versa", node
            )
        (lumbar if is_lumbar else leg).append(unit)

    units = [(side, unit) for side in ("r", "l") for unit in leg] + [
        (side, unit) for side in ("r", "l") for unit in lumbar
    ]
    chains = _segment_chain_joints()
    names, per_muscle, path_start = [], [], [0]
    point_segment, point_local, condition_joint, condition_range = [], [], [], []
    crossed = np.zeros((len(units), N_JOINTS), dtype=bool)
    for m, (side, unit) in enumerate(units):
        names.append(f"{side}_{unit['name']}")
        per_muscle.append(
            (
                unit["f_max"] * force_scale,
                unit["l_opt"] * height_scale,
                unit["l_ts"] * height_scale,
                unit["pennation"],
            )
        )
        segments = []
        for kind, local, condition in unit["path"]:
            segment = SEGMENT_INDEX[_segment_name(kind, side)]
            segments.append(segment)
            point_segment.append(segment)
            point_local.append((local if side == "r" else _mirror(local)) * height_scale)
            if condition is None:
                condition_joint.append(-1)
                condition_range.append((-math.inf, math.inf))
            else:
                condition_joint.append(JOINT_INDEX[f"{side}_{condition[0]}"])
                condition_range.append(condition[1])
        path_start.append(len(point_segment))
        first, last = set(chains[segments[0]]), set(chains[segments[-1]])
        crossed[m, sorted(first ^ last)] = True

    f_max, l_opt, l_ts, pennation = (np.array(column) for column in zip(*per_muscle))
    return MuscleModel(
        names=tuple(names),
        joint_centres=_readonly(joint_centres * height_scale),
        f_max=_readonly(f_max),
        l_opt=_readonly(l_opt),
        l_ts=_readonly(l_ts),
        pennation=_readonly(pennation),
        rigid_tendon=_readonly(l_ts < rigid_ratio * l_opt, dtype=bool),
        crossed_joints=_readonly(crossed, dtype=bool),
        path_start=_readonly(path_start, dtype=np.int64),
        point_segment=_readonly(point_segment, dtype=np.int64),
        point_local=_readonly(np.array(point_local).reshape(-1, 3)),
        point_condition_joint=_readonly(condition_joint, dtype=np.int64),
        point_condition_range=_readonly(np.array(condition_range).reshape(-1, 2)),
        activation_rate=activation_rate,
        tendon_slope=contraction["tendon_slope"],
        tendon_strain_at_f_max=contraction["tendon_strain_at_f_max"],
        max_contraction_velocity=contraction["max_contraction_velocity"],
        active_force_length_shape=contraction["active_force_length_shape"],
        passive_shape=contraction["passive_shape"],
        passive_strain_at_f_max=contraction["passive_strain_at_f_max"],
        force_velocity_shape=contraction["force_velocity_shape"],
        eccentric_force_max=contraction["eccentric_force_max"],
        fibre_damping=contraction["fibre_damping"],
        max_pennation=math.radians(contraction["max_pennation_deg"]),
        min_fibre_ratio=contraction["min_fibre_ratio"],
        source=str(path),
    )
