"""The plant's description: PlantModel (frozen: skeleton, muscles, which force elements act) and
the compiled form the step takes (PlantModel.compiled, a compiled_plant.CompiledPlant);
load_plant_model builds the thesis's full plant. fes_gait.model.plant steps it (its docstring: the
forces and the integrator)."""

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Callable, Optional

import numpy as np

from fes_gait.model import compiled_plant, contact, passive, plant_kernel_layout, skeleton
from fes_gait.model.joints import JOINTS, N_COORDINATES, N_JOINTS, N_SEGMENTS
from fes_gait.model.muscle_geometry import joint_centre_positions
from fes_gait.model.muscles import MuscleModel, load_muscle_model
from fes_gait.model.params import SkeletonModel, load_skeleton_model, scale_skeleton_model

DEFAULT_DT = 0.0005  # s, thesis StepSize (Appendix C)
N_MUSCLES = 94  # 2 x (43 leg + 4 lumbar) musculotendon units of Appendix C
GROUND_MODES = ("contact", "measured", "none")
JOINT_CENTRE_TOLERANCE = (
    1e-6  # m, largest accepted skeleton / muscle-model joint centre difference
)


def _per_joint(values, name):
    array = np.asarray(values, dtype=float)
    if array.shape not in ((), (N_JOINTS,)) or not np.all(np.isfinite(array)) or np.any(array < 0):
        raise ValueError(
            f"JointHold.{name} must be >= 0 (one value or 9, joints.JOINTS order), got {values!r}"
        )
    array = np.array(np.broadcast_to(array, (N_JOINTS,)))
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class JointHold:
    """Stiff PD springs holding joints at target angles (drop tests, posture fixtures).

    stiffness and damping: one value for all nine joints or (9,) per joint (0 leaves a joint
    free)."""

    target_joint_angles: np.ndarray  # (9,) rad, joints.JOINTS order
    stiffness: Any = 5000.0  # N m/rad
    damping: Any = 100.0  # N m s/rad

    def __post_init__(self):
        target = np.array(self.target_joint_angles, dtype=float)
        if target.shape != (N_JOINTS,) or not np.all(np.isfinite(target)):
            raise ValueError(
                f"JointHold.target_joint_angles must be 9 finite angles, got {target!r}"
            )
        target.setflags(write=False)
        object.__setattr__(self, "target_joint_angles", target)
        object.__setattr__(self, "stiffness", _per_joint(self.stiffness, "stiffness"))
        object.__setattr__(self, "damping", _per_joint(self.damping, "damping"))


def joint_centre_mismatch(skeleton_model, muscle_model):
    """(largest distance [m], joint name) between the skeleton's and the muscle model's joint
    centres.

    Both are compared in the standing pose relative to the lumbar joint, in 3-D (the skeleton's
    lateral offsets accumulate down each leg as the muscle model's do)."""
    positions = skeleton.joint_positions(skeleton_model, np.zeros(N_COORDINATES))
    lateral = np.zeros(N_SEGMENTS)
    centres = np.zeros((N_JOINTS, 3))
    for j in range(N_JOINTS):  # JOINTS order lists every parent before its children
        child = skeleton_model.joint_child_segments[j]
        lateral[child] = (
            lateral[skeleton_model.joint_parent_segments[j]] + skeleton_model.joint_offsets_z[j]
        )
        centres[j] = (*(positions[j] - positions[JOINTS.index("lumbar")]), lateral[child])
    distances = np.linalg.norm(
        centres - joint_centre_positions(muscle_model, np.zeros(N_JOINTS)), axis=1
    )
    worst = int(np.argmax(distances))
    return float(distances[worst]), JOINTS[worst]


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class PlantModel:
    """Immutable plant description: skeleton parameters, muscles and which force elements are
    active.

    muscle_model: a muscles.MuscleModel (run inside the compiled step) or, with muscle_step, any
    model the callable understands; None: no muscles. passive_muscle_forces=False: muscles apply
    only their contractile (activation-driven) force (thesis 7.3.1 moment analysis; refused with a
    custom muscle_step). compiled: the arrays the compiled step takes (built once, here)."""

    skeleton: SkeletonModel
    joint_damping: bool = True
    ligaments: bool = True
    ground: str = "contact"  # "contact" (Gilchrist & Winter), "measured" (inputs) or "none"
    joint_hold: Optional[JointHold] = None
    muscle_model: Any = None  # None: no muscles
    muscle_step: Optional[Callable] = (
        None  # None: the built-in muscles.MuscleModel step (fused, implicit)
    )
    fall_height: Optional[float] = 0.5  # m, minimum upper-body CoM height; None: no fall check
    max_linear_speed: float = 50.0  # m/s on root_x, root_y
    max_angular_speed: float = 500.0  # rad/s on the segment angles
    passive_muscle_forces: bool = (
        True  # False: thesis 7.3.1 moment analysis (contractile forces only)
    )
    # True when the muscles run inside the compiled step (muscles.MuscleModel, no muscle_step)
    has_builtin_muscles: bool = field(init=False, repr=False, compare=False)
    compiled: compiled_plant.CompiledPlant = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.ground not in GROUND_MODES:
            raise ValueError(
                f"PlantModel.ground must be one of {GROUND_MODES}, got {self.ground!r}"
            )
        if self.fall_height is not None and not math.isfinite(self.fall_height):
            raise ValueError(
                f"PlantModel.fall_height must be finite or None, got {self.fall_height!r}"
            )
        if self.muscle_model is None and self.muscle_step is not None:
            raise ValueError("PlantModel.muscle_step given without a muscle_model")
        builtin = self.muscle_model is not None and self.muscle_step is None
        object.__setattr__(self, "has_builtin_muscles", builtin)
        if builtin:
            if not isinstance(self.muscle_model, MuscleModel):
                raise ValueError(
                    f"PlantModel.muscle_model is a {type(self.muscle_model).__name__}, not a "
                    "fes_gait.model.muscles.MuscleModel: pass muscle_step for a custom "
                    "muscle model"
                )
            distance, joint = joint_centre_mismatch(self.skeleton, self.muscle_model)
            if distance > JOINT_CENTRE_TOLERANCE:
                raise ValueError(
                    f"skeleton ({self.skeleton.source}) and muscle model "
                    f"({self.muscle_model.source}) "
                    f"disagree on the {joint} joint centre by {distance:.4g} m (same "
                    "subject scaling "
                    "needed: load_plant_model scales both)"
                )
        if not self.passive_muscle_forces and self.muscle_step is not None:
            raise ValueError(
                "PlantModel.passive_muscle_forces=False needs the built-in muscle model "
                "(muscle_model a MuscleModel, muscle_step None)"
            )
        object.__setattr__(self, "compiled", self._compiled())

    @property
    def n_muscles(self):
        """Excitations expected in PlantInputs.excitation (0 without muscles)."""
        if self.muscle_model is None:
            return 0
        return self.muscle_model.n_muscles if self.has_builtin_muscles else N_MUSCLES

    def _compiled(self):
        model = self.skeleton
        c = model.contact
        hold = self.joint_hold
        options = plant_kernel_layout.options_vector(
            damping=self.joint_damping,
            ligaments=self.ligaments,
            contact_model=self.ground == "contact",
            measured_ground=self.ground == "measured",
            muscles=self.has_builtin_muscles,
            active_muscle_forces_only=not self.passive_muscle_forces,
            joint_damping=model.joint_damping,
            max_linear_speed=self.max_linear_speed,
            max_angular_speed=self.max_angular_speed,
            fall_height=-math.inf if self.fall_height is None else self.fall_height,
        )
        return compiled_plant.CompiledPlant.build(
            skeleton.tree_arrays(model),
            options,
            passive.range_of_motion_table(model),
            plant_kernel_layout.hold_table()
            if hold is None
            else plant_kernel_layout.hold_table(
                hold.target_joint_angles, hold.stiffness, hold.damping
            ),
            np.column_stack([c.element_segments, c.element_feet]),
            c.element_points,
            contact.contact_law(model),
            self.muscle_model.kernel_arrays if self.has_builtin_muscles else None,
            self.n_muscles,
        )


# Thesis 7.3.1: to analyse joint moments, "internal joint friction, ligament effects or passive and
# active
# muscular behaviour ... must be disabled" and measured ground reactions replace the contact model.
# PlantModel(skeleton, muscle_model=..., **MOMENT_ANALYSIS) or load_plant_model(**MOMENT_ANALYSIS).
MOMENT_ANALYSIS = MappingProxyType(
    dict(joint_damping=False, ligaments=False, passive_muscle_forces=False, ground="measured")
)


def load_plant_model(
    model_file=None, muscle_file=None, *, mass=None, height=None, muscles=True, **options
):
    """The full plant: skeleton, passive structures, contact and (muscles=True) the 94 muscles.

    mass [kg] / height [m] scale the skeleton (params.load_skeleton_model) and the muscle lengths
    by the same height factor (muscles.load_muscle_model height_scale; forces unscaled, as in the
    thesis). options: further PlantModel fields (ground, joint_hold, passive_muscle_forces,
    ...)."""
    base = load_skeleton_model(model_file)
    length_factor = 1.0 if height is None else height / base.total_height
    model = scale_skeleton_model(
        base,
        mass_factor=1.0 if mass is None else mass / base.total_mass,
        length_factor=length_factor,
    )
    muscle_model = load_muscle_model(muscle_file, height_scale=length_factor) if muscles else None
    return PlantModel(model, muscle_model=muscle_model, **options)
