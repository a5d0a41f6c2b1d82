"""The options a plant session runs with (a plant parameter file's session part): the step size,
the control period as a whole number of plant steps, the fallback when a command is late, the
initial state, and the PlantOptions of the plant itself.

Split from `session` (the running plant) because the options are read and checked where no plant
runs: the parameter files (`fes_gait.control.config`) and the plant node's parameter table.
"""

import dataclasses
import math

from fes_gait.model.joints import COORDINATES
from fes_gait.model.plant_config import PlantOptions

FALLBACKS = ("hold", "zero", "stop")
INITIAL_STATES = ("reference", "parameters")


def steps_per_control_for(control_period, step_size):
    """The plant steps in one control period: the controller runs at an integer fraction of the
    plant rate (the plant holds each command over the steps in between). ValueError otherwise."""
    steps = round(control_period / step_size) if control_period > 0 and step_size > 0 else 0
    if steps < 1 or abs(steps * step_size - control_period) > 1e-12:
        raise ValueError(
            f"the control period {control_period:g} s ({1.0 / control_period:g} Hz) is "
            "not a whole "
            f"number of plant steps of {step_size:g} s"
        )
    return steps


@dataclasses.dataclass(frozen=True)
class SessionOptions:
    plant: PlantOptions = PlantOptions()
    step_size: float = 0.0005
    steps_per_control: int = 2
    apply_residuals: bool = True
    fallback: str = "stop"
    initial_state: str = "reference"
    duration: float = 0.0
    coordinate_names: tuple = COORDINATES

    def __post_init__(self):
        if not (self.step_size > 0 and math.isfinite(self.step_size)):
            raise ValueError(f"step_size must be positive, got {self.step_size!r}")
        if int(self.steps_per_control) != self.steps_per_control or self.steps_per_control < 1:
            raise ValueError(
                f"steps_per_control must be a positive integer, got {self.steps_per_control!r}"
            )
        if self.fallback not in FALLBACKS:
            raise ValueError(f"fallback must be one of {FALLBACKS}, got {self.fallback!r}")
        if self.initial_state not in INITIAL_STATES:
            raise ValueError(
                f"initial_state must be one of {INITIAL_STATES}, got {self.initial_state!r}"
            )

    @property
    def control_period(self):
        return self.step_size * self.steps_per_control

    @property
    def ground(self):
        return self.plant.ground

    @property
    def muscles(self):
        return self.plant.muscles

    def scaled_to_subject(self, mass, height):
        """The options with the reference's subject mass and height where the parameters left them
        0."""
        plant = self.plant
        if plant.mass == 0.0 and math.isfinite(mass) and mass > 0:
            plant = dataclasses.replace(plant, mass=float(mass))
        if plant.height == 0.0 and math.isfinite(height) and height > 0:
            plant = dataclasses.replace(plant, height=float(height))
        return dataclasses.replace(self, plant=plant)

    @classmethod
    def from_parameters(cls, values):
        """From a flat parameter mapping (the node's declared parameters); unknown keys are
        ignored. A positive `control_rate_hz` sets steps_per_control (steps_per_control_for)."""
        plant = PlantOptions(
            **{
                f.name: values[f.name]
                for f in dataclasses.fields(PlantOptions)
                if f.name in values
            }
        )
        fields = {
            f.name: values[f.name]
            for f in dataclasses.fields(cls)
            if f.name in values and f.name not in ("plant", "coordinate_names")
        }
        if values.get("control_rate_hz", 0.0) > 0.0:
            fields["steps_per_control"] = steps_per_control_for(
                1.0 / values["control_rate_hz"], fields.get("step_size", cls.step_size)
            )
        return cls(plant=plant, **fields)
