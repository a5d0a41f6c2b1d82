"""What residual reduction writes out: the adjusted skeleton (the model file's YAML with the
corrected masses and trunk centre of mass) and the adjusted kinematics (CSV), so that a run on
them can be repeated without re-running the reduction (fes_gait.control.residual_reduction)."""

import pathlib

import numpy as np
import yaml

from fes_gait.model.joints import COORDINATES
from fes_gait.model.params import DEFAULT_MODEL_FILE

TRUNK = "body"


def write_kinematics(path, trajectory):
    """The tracked coordinates (t, q in joints.COORDINATES order; m and rad) as CSV."""
    np.savetxt(
        path,
        np.column_stack([trajectory.t, trajectory.q]),
        delimiter=",",
        header=",".join(("t",) + COORDINATES),
        comments="",
        fmt="%.9g",
    )
    return pathlib.Path(path)


def adjusted_model_data(data, subject_mass, correction, length_factor=1.0):
    """A skeleton YAML mapping (the model file's) with the subject's masses, corrected: every
    segment's mass and inertia x (subject_mass + change) / file mass, the trunk's com x + shift
    (file lengths)."""
    factor = (subject_mass + correction.mass_change_kg) / float(data["subject"]["total_mass"])
    out = {**data, "subject": {**data["subject"]}, "segments": {}}
    for name, entry in data["segments"].items():
        entry = {
            **entry,
            "mass": float(entry["mass"]) * factor,
            "inertia": float(entry["inertia"]) * factor,
            "com": [float(c) for c in entry["com"]],
        }
        if name == TRUNK:
            entry["com"][0] += correction.trunk_com_shift_m / length_factor
        out["segments"][name] = entry
    out["subject"]["total_mass"] = float(data["subject"]["total_mass"]) * factor
    return out


def write_adjusted_model(path, source_file, subject_mass, correction, length_factor=1.0):
    source_file = pathlib.Path(source_file or DEFAULT_MODEL_FILE)
    data = adjusted_model_data(
        yaml.safe_load(source_file.read_text()), subject_mass, correction, length_factor
    )
    header = (
        f"# Residual-reduced skeleton (fes_gait.control.residual_reduction) from {source_file}:\n"
        f"# subject mass {subject_mass:.3f} kg {correction.mass_change_kg:+.3f} kg (all "
        "segments in proportion),\n"
        f"# trunk centre of mass x {correction.trunk_com_shift_m * 1000:+.1f} mm.\n"
    )
    path = pathlib.Path(path)
    path.write_text(header + yaml.safe_dump(data, sort_keys=False))
    return path
