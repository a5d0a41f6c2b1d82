"""A patient run's reports as arrays, one row per control instant (TrackingRun.patient).

Row k holds the PatientReport of the control period that starts at instant k; the last instant
starts no period, so it repeats the row before (every series then has the run's length).
"""

import numpy as np

PATIENT_RECORD = (
    "voluntary_moments",
    "clipped_moments",
    "residuals",
    "clipped_residuals",
    "stimulation_excitation",
    "fitness",
    "charge_uc",
    "frequency_hz",
    "orthosis_moments",
)


class PatientRecorder:
    """Rows of PATIENT_RECORD from anything carrying those fields: the loop's PatientReport, or the
    plant node's PatientReport message read back from a recording (fes_gait.ros_tracking)."""

    def __init__(self, stimulated_names, lower_Nm, upper_Nm, count):
        shapes = {
            "voluntary_moments": 9,
            "clipped_moments": 9,
            "residuals": 3,
            "clipped_residuals": 3,
            "orthosis_moments": 9,
        }
        self.values = {
            name: np.zeros((count, shapes.get(name, len(stimulated_names))))
            for name in PATIENT_RECORD
        }
        self.stimulated_names = tuple(stimulated_names)
        self.capacity = (np.asarray(lower_Nm, dtype=float), np.asarray(upper_Nm, dtype=float))
        self.filled = 0

    @classmethod
    def of_patient(cls, patient, count):
        """The recorder of a PatientModel's run of `count` control instants."""
        return cls(patient.stimulated.names, patient.lower_Nm, patient.upper_Nm, count)

    def add(self, k, report):
        for name in PATIENT_RECORD:
            self.values[name][k] = getattr(report, name)
        self.filled = k + 1

    def arrays(self, count):
        """The first `count` rows (a run a fall ended is shorter) of the PATIENT_RECORD arrays,
        plus stimulated_names and the capacity (lower, upper) [N m]."""
        if 0 < self.filled < count:
            for values in self.values.values():
                values[self.filled :] = values[self.filled - 1]
        return {
            **{name: values[:count] for name, values in self.values.items()},
            "stimulated_names": self.stimulated_names,
            "capacity_lower_Nm": self.capacity[0],
            "capacity_upper_Nm": self.capacity[1],
        }
