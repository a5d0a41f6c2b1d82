"""The long walk's two pieces (benchmarks/fes_long_walk.py): the per-cycle rows given while the run
goes on (track_fes each_cycle) are the rows of the finished run's metrics, and fixed stimulation
(fixed_after_cycle) applies the same stimulation every later cycle, phase for phase, while the
muscles tire under it."""

import numpy as np
import pytest
from conftest import SUBJECT01_IK

from fes_gait.fes.loop import track_fes
from fes_gait.fes.metrics import per_cycle


@pytest.fixture(scope="module")
def fixed_run():
    """Three cycles of drop_foot_right on subject01: sliding_mode in cycle 1, then its cycle-1
    stimulation replayed; (result, rows given while it ran)."""
    rows = []
    result = track_fes(
        SUBJECT01_IK,
        fes="sliding_mode",
        patient="drop_foot_right",
        cycles=3,
        fixed_after_cycle=1,
        each_cycle=rows.append,
    )
    return result, rows


def test_the_rows_given_while_running_are_the_finished_runs_rows(fixed_run):
    result, live = fixed_run
    final = per_cycle(result.tracking, result.fes)
    assert [row["cycle"] for row in live] == [1, 2]  # the last cycle's row is the final result's
    assert live == final[:2]
    assert len(final) == 3


def test_fixed_stimulation_repeats_the_cycle_it_replays_while_fitness_falls(fixed_run):
    result, _ = fixed_run
    record, run = result.fes, result.tracking.run
    stride, period = result.tracking.reference.stride_time, result.tracking.controller.period
    cycle = (run.t / stride + 1e-9).astype(int)
    first = np.flatnonzero(cycle == 0)
    assert record.current_ma[first].max() > 0  # the controller stimulated in cycle 1
    for later in (1, 2):
        rows = np.flatnonzero(cycle == later)
        # each instant gets what the instant of the nearest phase in cycle 1 got
        source = np.minimum(np.rint((run.t[rows] - later * stride) / period), first[-1])
        for name in ("current_ma", "pulse_width_us", "frequency_hz"):
            np.testing.assert_array_equal(
                getattr(record, name)[rows], getattr(record, name)[source.astype(int)]
            )
    assert np.isnan(record.unmet_Nm[cycle > 0]).all()  # no controller answered after cycle 1
    fitness = [row["fitness_min"] for row in per_cycle(result.tracking, record)]
    assert fitness[0] > fitness[1] > fitness[2]  # the same stimulation tires the muscle on
    assert record.controller == "sliding_mode fixed after cycle 1"


def test_fixed_stimulation_needs_a_cycle_before_the_last():
    with pytest.raises(ValueError, match="fixed_after_cycle"):
        track_fes(SUBJECT01_IK, fes="sliding_mode", patient="drop_foot_right", fixed_after_cycle=2)
