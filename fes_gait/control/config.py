"""Controller and plant parameter files (ros2 --params-file format) for the library loop.

A file holds `<node>: {ros__parameters: {...}}` (sliding_mode_node for the controller,
gait_sim_node for the plant), so the same file serves `fes-gait track` and the ROS nodes. A plain
mapping without that wrapper is accepted too. Every error names the file and the parameter.

Controller parameters (config/controller.yaml), all optional:

    model_params ""      skeleton YAML of the CONTROLLER'S OWN model ("" = the default model)
    mass, height 0.0     subject scaling [kg, m]; 0 = the plant's subject
    mass_factor 1.0, length_factor 1.0   then params.scale_skeleton_model (deliberate mismatch)
    lam 200.0, rho 200.0, phi 100.0, switching "saturation", boundary_layer 1.0
                         the law (sliding_mode; config/controller_thesis.yaml: the thesis's "sign")
    lam_per_coordinate, rho_per_coordinate, phi_per_coordinate, boundary_layer_per_coordinate
                         {coordinate name: value} overrides of that gain (the file's merge over
                         the defaults: rho 50 m/s^2 on root_y, docs/control.md section 2)
    rate_hz 1000.0       control rate
    moment_limit_joints [""], moment_limits [0.0]   per-joint limits [N m], names beside values
    passive_damping true, passive_ligaments true  subtract the own model's passive moments (as
                         config/plant.yaml has them; the thesis's controller does not)

Plant parameters (config/plant*.yaml): those of model.session_options.SessionOptions / PlantOptions
(model_params, muscle_params, muscles, ground, joint_damping, ligaments, mass, height, step_size,
steps_per_control or control_rate_hz, apply_residuals; the node-only ones are accepted and ignored
here). A plant file that states neither steps_per_control nor control_rate_hz follows the
controller's rate_hz in `fes-gait track` (load_plant_options' control_period).
"""

import dataclasses
import math
import pathlib

import numpy as np
import yaml

from fes_gait.control.controller import CONTACT_LOAD_SOURCES, ControllerModel
from fes_gait.control.sliding_mode import SWITCHING_FUNCTIONS, SlidingModeGains
from fes_gait.model import params
from fes_gait.model.joints import COORDINATES, JOINTS, N_JOINTS
from fes_gait.model.plant_config import PlantOptions
from fes_gait.model.session_options import SessionOptions
from fes_gait.paths import config_file

CONTROLLER_NODE = "sliding_mode_node"
PLANT_NODE = "gait_sim_node"
DEFAULT_CONTROLLER_FILE = config_file("controller.yaml")
THESIS_CONTROLLER_FILE = config_file("controller_thesis.yaml")  # sign law, no passive compensation
DEFAULT_PLANT_FILE = config_file("plant.yaml")
MOMENT_ANALYSIS_PLANT_FILE = config_file("plant_moment_analysis.yaml")

PER_COORDINATE_GAINS = ("lam", "rho", "phi", "boundary_layer")
CONTROLLER_DEFAULTS = {
    "model_params": "",
    "mass": 0.0,
    "height": 0.0,
    "mass_factor": 1.0,
    "length_factor": 1.0,
    "lam": 200.0,
    "rho": 200.0,
    "phi": 100.0,
    "switching": "saturation",
    "boundary_layer": 1.0,
    "rate_hz": 1000.0,
    "moment_limit_joints": [""],
    "moment_limits": [0.0],
    "passive_damping": True,
    "passive_ligaments": True,
    "contact_loads": "predicted",
    **{f"{gain}_per_coordinate": {} for gain in PER_COORDINATE_GAINS},
    # The root's rho in m/s^2: the thesis's 200 for every coordinate is 20 g on root_y, and its
    # vertical
    # chatter through the floor's damping moves the toes (docs/control.md section 2).
    "rho_per_coordinate": {"root_y": 50.0},
}
CONTROLLER_NODE_ONLY_KEYS = {"use_sim_time", "ground"}  # sliding_mode_node's ROS-side parameters
PLANT_KEYS = (
    {f.name for f in dataclasses.fields(PlantOptions)}
    | {f.name for f in dataclasses.fields(SessionOptions)} - {"plant", "coordinate_names"}
    | {"control_rate_hz"}
)  # SessionOptions.from_parameters: sets steps_per_control
PLANT_NODE_ONLY_KEYS = {  # gait_sim_node's ROS-side parameters: meaningless in one process
    "mode",
    "command_timeout_s",
    "initial_position",
    "initial_velocity",
    "publish_muscles",
    "marker_rate_hz",
    "joint_state_rate_hz",
    "startup_timeout_s",
    "use_sim_time",
    "min_state_subscribers",
    "min_command_subscribers",
}


class ParameterFileError(ValueError):
    """A parameter file is missing, malformed or holds a bad value (the message names both)."""


def read_parameters(path, node):
    """The parameter mapping of `node` in a ros2 params file (or a plain mapping) at `path`."""
    path = pathlib.Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except OSError as error:
        raise ParameterFileError(f"{path}: cannot read parameter file: {error}") from error
    except yaml.YAMLError as error:
        raise ParameterFileError(f"{path}: invalid YAML: {error}") from error
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ParameterFileError(
            f"{path}: expected a mapping at the top level, got {type(data).__name__}"
        )
    wrapped = {
        key: value
        for key, value in data.items()
        if isinstance(value, dict) and "ros__parameters" in value
    }
    if wrapped:
        if node not in wrapped and len(wrapped) > 1:
            raise ParameterFileError(f"{path}: no '{node}' section (found {sorted(wrapped)})")
        values = wrapped.get(node, next(iter(wrapped.values())))["ros__parameters"]
        if not isinstance(values, dict):
            raise ParameterFileError(f"{path}: ros__parameters must be a mapping")
        return dict(values)
    return dict(data)


def _number(path, values, name, *, positive=False, nonnegative=False):
    value = values[name]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterFileError(
            f"{path}: parameter '{name}': expected a finite number, got {value!r}"
        )
    if (positive and value <= 0) or (nonnegative and value < 0):
        raise ParameterFileError(
            f"{path}: parameter '{name}': must be {'> 0' if positive else '>= 0'}, got {value!r}"
        )
    return float(value)


def _flag(path, values, name):
    if not isinstance(values[name], bool):
        raise ParameterFileError(
            f"{path}: parameter '{name}': expected true or false, got {values[name]!r}"
        )
    return values[name]


def _contact_loads(path, values):
    if values["contact_loads"] not in CONTACT_LOAD_SOURCES:
        raise ParameterFileError(
            f"{path}: parameter 'contact_loads': one of {CONTACT_LOAD_SOURCES}, "
            f"got {values['contact_loads']!r}"
        )
    return values["contact_loads"]


def _per_coordinate_gains(path, values):
    """The law's gains as SlidingModeGains.from_mapping takes them: each gain's scalar as the
    default, with its {coordinate: value} overrides merged over CONTROLLER_DEFAULTS' ones."""
    gains = {"switching": values["switching"]}
    for gain in PER_COORDINATE_GAINS:
        key = f"{gain}_per_coordinate"
        overrides = values[key]
        if not isinstance(overrides, dict):
            raise ParameterFileError(
                f"{path}: parameter '{key}': expected a mapping of coordinate names "
                f"({', '.join(COORDINATES)}) to numbers, got {overrides!r}"
            )
        unknown = set(overrides) - set(COORDINATES)
        if unknown:
            raise ParameterFileError(
                f"{path}: parameter '{key}': unknown coordinate(s) {sorted(unknown)} "
                f"(expected {COORDINATES})"
            )
        gains[gain] = {"default": _number(path, values, gain, nonnegative=True)}
        for name, value in {**CONTROLLER_DEFAULTS[key], **overrides}.items():
            gains[gain][name] = _number(
                path, {f"{key}.{name}": value}, f"{key}.{name}", nonnegative=True
            )
    return gains


def _moment_limits(path, values):
    joints, limits = values["moment_limit_joints"], values["moment_limits"]
    if not isinstance(joints, list) or not isinstance(limits, list):
        raise ParameterFileError(f"{path}: moment_limit_joints and moment_limits must be lists")
    result = np.full(N_JOINTS, np.inf)
    if joints == [""]:
        return result
    if len(joints) != len(limits):
        raise ParameterFileError(
            f"{path}: {len(joints)} moment_limit_joints but {len(limits)} moment_limits"
        )
    for joint, limit in zip(joints, limits):
        if joint not in JOINTS:
            raise ParameterFileError(
                f"{path}: moment_limit_joints: unknown joint '{joint}' (expected {JOINTS})"
            )
        if isinstance(limit, bool) or not isinstance(limit, (int, float)) or not limit > 0:
            raise ParameterFileError(
                f"{path}: moment_limits: the limit of {joint} must be > 0 N m, got {limit!r}"
            )
        result[JOINTS.index(joint)] = float(limit)
    return result


def load_controller(path=None, *, subject_mass=None, subject_height=None, subject_model=None):
    """ControllerModel from a parameter file (default config/controller.yaml).

    subject_mass / subject_height [kg, m]: the plant's subject, used where the file says 0;
    subject_model: the subject's skeleton file (a residual-reduced one), used where model_params is
    "".
    """
    path = pathlib.Path(path) if path is not None else DEFAULT_CONTROLLER_FILE
    values = read_parameters(path, CONTROLLER_NODE)
    if subject_model and not values.get("model_params"):
        values = {**values, "model_params": str(subject_model)}
    return controller_from_parameters(
        values, path, subject_mass=subject_mass, subject_height=subject_height
    )


def controller_from_parameters(values, source, *, subject_mass=None, subject_height=None):
    """ControllerModel from a parameter mapping (a file's, or sliding_mode_node's declared ones);
    `source` names where the values came from in every error."""
    path = source
    unknown = set(values) - set(CONTROLLER_DEFAULTS) - CONTROLLER_NODE_ONLY_KEYS
    if unknown:
        raise ParameterFileError(f"{path}: unknown controller parameter(s) {sorted(unknown)}")
    values = {
        **CONTROLLER_DEFAULTS,
        **{k: v for k, v in values.items() if k in CONTROLLER_DEFAULTS},
    }
    if values["switching"] not in SWITCHING_FUNCTIONS:
        raise ParameterFileError(
            f"{path}: parameter 'switching': one of {SWITCHING_FUNCTIONS}, got "
            f"{values['switching']!r}"
        )
    mass = _number(path, values, "mass", nonnegative=True) or subject_mass
    height = _number(path, values, "height", nonnegative=True) or subject_height
    try:
        model = params.load_skeleton_model(
            values["model_params"] or None, mass=mass, height=height
        )
        model = params.scale_skeleton_model(
            model,
            mass_factor=_number(path, values, "mass_factor", positive=True),
            length_factor=_number(path, values, "length_factor", positive=True),
        )
        gains = SlidingModeGains.from_mapping(_per_coordinate_gains(path, values))
    except params.ModelFileError:
        raise
    except ValueError as error:
        raise ParameterFileError(f"{path}: {error}") from error
    return ControllerModel(
        skeleton=model,
        gains=gains,
        moment_limits=_moment_limits(path, values),
        period=1.0 / _number(path, values, "rate_hz", positive=True),
        passive_damping=_flag(path, values, "passive_damping"),
        passive_ligaments=_flag(path, values, "passive_ligaments"),
        contact_loads=_contact_loads(path, values),
    )


def load_plant_options(path=None, control_period=None):
    """SessionOptions from a plant parameter file (default config/plant.yaml).

    control_period [s]: the controller's; where the file states neither steps_per_control nor
    control_rate_hz, the plant holds each command for that period (it must be whole plant
    steps)."""
    path = pathlib.Path(path) if path is not None else DEFAULT_PLANT_FILE
    values = read_parameters(path, PLANT_NODE)
    unknown = set(values) - PLANT_KEYS - PLANT_NODE_ONLY_KEYS
    if unknown:
        raise ParameterFileError(f"{path}: unknown plant parameter(s) {sorted(unknown)}")
    if control_period is not None and not {"steps_per_control", "control_rate_hz"} & set(values):
        values["control_rate_hz"] = 1.0 / control_period
    try:
        return SessionOptions.from_parameters(values)
    except (TypeError, ValueError) as error:
        raise ParameterFileError(f"{path}: {error}") from error


def controller_parameters(controller):
    """The resolved controller as a JSON-ready mapping (for the metrics file)."""
    gains = controller.gains
    return {
        "model": controller.skeleton.source,
        "total_mass_kg": controller.skeleton.total_mass,
        "total_height_m": controller.skeleton.total_height,
        "lam": gains.lam.tolist(),
        "rho": gains.rho.tolist(),
        "phi": gains.phi.tolist(),
        "switching": gains.switching,
        "rate_hz": 1.0 / controller.period,
        "moment_limits_Nm": {
            joint: float(limit)
            for joint, limit in zip(JOINTS, controller.moment_limits)
            if np.isfinite(limit)
        },
        "passive_damping": controller.passive_damping,
        "passive_ligaments": controller.passive_ligaments,
        "contact_loads": controller.contact_loads,
    }
