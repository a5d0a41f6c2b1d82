"""The simulated person (thesis chapter 6): skeleton, passive structures, ground contact, 94
muscles, and the plant that steps them together at 0.5 ms.

    from fes_gait.model import load_plant_model, initial_state, step, PlantInputs
    model = load_plant_model()                       # the thesis's full plant (docs/model.md)
    state = step(model, initial_state(model), PlantInputs(joint_moments=moments))

The plant in parts: plant_model.py (PlantModel, load_plant_model), plant_state.py (PlantState,
PlantInputs, the errors), plant.py (step, simulate, reset, initial_state), plant_inputs.py (a
step's inputs mapped for the kernel), plant_kernel.py (the compiled step), plant_kernel_layout.py
(its array layout, stated once) and compiled_plant.py (CompiledPlant, the packed form the step
takes); plant_config.py builds a PlantModel from a parameter file's PlantOptions; session.py runs
one for the plant node and the library loop (state_view.py: what it shows of its state). The
skeleton is in params.py / skeleton.py, the joints' names and maps in joints.py, the muscles in
muscles.py (muscle_dynamics.py steps them, muscle_curves.py holds their Hill curves).
"""

from fes_gait.model.joints import COORDINATES, JOINTS, N_COORDINATES, N_JOINTS, SEGMENTS
from fes_gait.model.muscle_dynamics import MuscleState
from fes_gait.model.muscles import MuscleModel, load_muscle_model
from fes_gait.model.params import SkeletonModel, load_skeleton_model, scale_skeleton_model
from fes_gait.model.plant import initial_state, reset, simulate, step
from fes_gait.model.plant_config import PlantOptions, build_plant_model
from fes_gait.model.plant_model import (
    DEFAULT_DT,
    MOMENT_ANALYSIS,
    JointHold,
    PlantModel,
    load_plant_model,
)
from fes_gait.model.plant_state import (
    FallDetected,
    MeasuredGroundReaction,
    PlantInputs,
    PlantState,
    PlantStateError,
    PointForce,
)

__all__ = [
    "COORDINATES",
    "DEFAULT_DT",
    "JOINTS",
    "MOMENT_ANALYSIS",
    "N_COORDINATES",
    "N_JOINTS",
    "SEGMENTS",
    "FallDetected",
    "JointHold",
    "MeasuredGroundReaction",
    "MuscleModel",
    "MuscleState",
    "PlantInputs",
    "PlantModel",
    "PlantOptions",
    "PlantState",
    "PlantStateError",
    "PointForce",
    "SkeletonModel",
    "build_plant_model",
    "initial_state",
    "load_muscle_model",
    "load_plant_model",
    "load_skeleton_model",
    "reset",
    "scale_skeleton_model",
    "simulate",
    "step",
]
