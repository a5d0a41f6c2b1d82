"""The patient record read back from a recording (fes_gait.ros_tracking.patient_record_from_bag):
the plant node's PatientReport messages give the rows the library loop's recorder gives, and a
recording that lacks a period says so."""

import types

import numpy as np
import pytest

from fes_gait.model.joints import JOINTS, RESIDUALS
from fes_gait.patient.record import PATIENT_RECORD, PatientRecorder
from fes_gait.ros_tracking import RosRunError, patient_record_from_bag
from fes_gait.topics import PATIENT_TOPIC

NAMES = ["r_tibialis_anterior"]


def report(k):
    """A PatientReport-like row whose every value names its period."""
    sizes = {
        "voluntary_moments": 9,
        "clipped_moments": 9,
        "residuals": 3,
        "clipped_residuals": 3,
        "orthosis_moments": 9,
    }
    return types.SimpleNamespace(
        **{
            name: np.full(sizes.get(name, 1), k + i / 10.0)
            for i, name in enumerate(PATIENT_RECORD)
        }
    )


def message(k, stamp_ns, fall_time=None):
    """The node's message of period k (as fields; the bag reader decodes to such an object);
    fall_time: the patient fell in it."""
    fields = {name: list(value) for name, value in vars(report(k)).items()}
    return types.SimpleNamespace(
        header=types.SimpleNamespace(
            stamp=types.SimpleNamespace(
                sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000
            )
        ),
        joint_names=list(JOINTS),
        residual_names=list(RESIDUALS),
        stimulated_names=NAMES,
        capacity_lower=[-5.0] * 9,
        capacity_upper=[5.0] * 9,
        fell=fall_time is not None,
        fall_time=0.0 if fall_time is None else fall_time,
        **fields,
    )


class Reader:
    def __init__(self, messages):
        self.recorded = messages

    def messages(self, topics):
        assert topics == [PATIENT_TOPIC]
        return iter(self.recorded)

    def decode(self, recorded):
        return recorded


STAMPS = [k * 1_000_000 for k in range(4)]  # 1 ms periods: 4 instants, 3 periods


def test_the_recording_gives_the_loop_recorders_rows():
    library = PatientRecorder(NAMES, [-5.0] * 9, [5.0] * 9, len(STAMPS))
    for k in range(len(STAMPS) - 1):
        library.add(k, report(k))
    expected = library.arrays(len(STAMPS))
    # recorded out of order, the first period twice (the first message per stamp is the one taken)
    recorded = [
        message(2, STAMPS[2]),
        message(0, STAMPS[0]),
        message(1, STAMPS[1]),
        message(9, STAMPS[0]),
    ]
    got, fall_time = patient_record_from_bag(Reader(recorded), "bag", STAMPS)
    assert fall_time is None
    for name in PATIENT_RECORD:
        np.testing.assert_array_equal(got[name], expected[name], err_msg=name)
    assert got["stimulated_names"] == ("r_tibialis_anterior",)
    np.testing.assert_array_equal(got["capacity_upper_Nm"], np.full(9, 5.0))
    assert (
        got["voluntary_moments"][3, 0] == 2.0
    )  # the last instant starts no period: the row before


def test_a_missing_period_is_an_error_naming_the_topic():
    recorded = [message(0, STAMPS[0]), message(2, STAMPS[2])]
    with pytest.raises(
        RosRunError, match=r"/gait/patient lacks 1 of 3 control periods \(first at t = 0.0010 s\)"
    ):
        patient_record_from_bag(Reader(recorded), "bag", STAMPS)


def test_joint_names_in_another_order_are_refused():
    recorded = [message(k, STAMPS[k]) for k in range(3)]
    recorded[1].joint_names = list(reversed(JOINTS))
    with pytest.raises(RosRunError, match="joint_names"):
        patient_record_from_bag(Reader(recorded), "bag", STAMPS)


def test_a_fall_ends_the_record_at_the_falling_periods_state():
    """The library loop's run of a patient who falls in the period from instant 1 has instants 0
    and 1, each with its period's report (fes_gait.control.loop.closed_loop); the recording's
    reports after the fall (none are published, but a stale one must not count) are ignored."""
    library = PatientRecorder(NAMES, [-5.0] * 9, [5.0] * 9, len(STAMPS))
    for k in range(2):
        library.add(k, report(k))
    expected = library.arrays(2)
    recorded = [message(0, STAMPS[0]), message(1, STAMPS[1], fall_time=0.0013)]
    got, fall_time = patient_record_from_bag(Reader(recorded), "bag", STAMPS)
    assert fall_time == pytest.approx(0.0013)
    for name in PATIENT_RECORD:
        np.testing.assert_array_equal(got[name], expected[name], err_msg=name)
        assert len(got[name]) == 2
    recorded.append(message(2, STAMPS[2]))
    assert len(patient_record_from_bag(Reader(recorded), "bag", STAMPS)[0]["residuals"]) == 2


def test_a_fall_without_the_reports_before_it_is_an_error():
    recorded = [message(1, STAMPS[1], fall_time=0.0013)]
    with pytest.raises(RosRunError, match=r"lacks 1 of 2 control periods"):
        patient_record_from_bag(Reader(recorded), "bag", STAMPS)
