"""Time-indexed sample buffers of the nodes: interpolation, order independence, clear misses."""

import math

import numpy as np
import pytest

from fes_gait.model.session import CommandError, GroundReactionBuffer
from fes_gait.timeseries import SampleBuffer, SampleNotAvailable


def test_linear_interpolation_any_arrival_order():
    buffer = SampleBuffer("test")
    for t_ns in (2_000_000, 0, 1_000_000):
        buffer.add(t_ns, [t_ns * 1e-9, 2e-9 * t_ns])
    assert np.allclose(buffer.at(1_500_000), [0.0015, 0.003])
    assert np.array_equal(buffer.at(1_000_000), [0.001, 0.002])
    assert np.array_equal(buffer.at(0), [0.0, 0.0])  # earlier times stay available (reset)


def test_a_time_outside_the_samples_names_what_is_held():
    buffer = SampleBuffer("reference")
    buffer.add(0, [1.0])
    buffer.add(100_000_000, [2.0])
    with pytest.raises(
        SampleNotAvailable,
        match=r"no reference sample for t = 0\.2000 s \(holding 0\.0000\.\.0\.1000 s\)",
    ):
        buffer.at(200_000_000)


def test_the_plant_session_knows_when_the_next_period_has_its_ground_reactions():
    """The session steps at t and t + 0.5 ms in a 1 ms period: both stamps must be covered."""
    from fes_gait.model.plant_config import PlantOptions
    from fes_gait.model.session import FEET, PlantSession
    from fes_gait.model.session_options import SessionOptions

    buffer = GroundReactionBuffer()
    session = PlantSession(
        SessionOptions(
            plant=PlantOptions(muscles=False, ground="measured"), initial_state="parameters"
        ),
        np.zeros(12),
        np.zeros(12),
        buffer,
    )
    assert not session.ground_reactions_ready()
    buffer.add(0, FEET, [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    assert not session.ground_reactions_ready()
    buffer.add(500_000, FEET, [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    assert session.ground_reactions_ready()
    contact = PlantSession(
        SessionOptions(
            plant=PlantOptions(muscles=False, ground="contact"), initial_state="parameters"
        ),
        np.zeros(12),
        np.zeros(12),
    )
    assert contact.ground_reactions_ready()


def test_ground_reactions_are_mapped_by_foot_name_and_checked():
    buffer = GroundReactionBuffer()
    buffer.add(0, ["l_foot", "r_foot"], [0.0, 5.0], [0.0, 700.0], [math.nan, 0.2], [0.0, 1.0])
    reaction = buffer.at(0)
    assert np.array_equal(reaction.forces, [[5.0, 700.0], [0.0, 0.0]]) and np.array_equal(
        reaction.cop_x, [0.2, 0.0]
    )
    with pytest.raises(CommandError, match="loaded foot without a centre of pressure"):
        buffer.add(
            1_000_000, ["r_foot", "l_foot"], [0.0, 0.0], [700.0, 0.0], [math.nan, 0.1], [0.0, 0.0]
        )
    with pytest.raises(CommandError, match="not finite"):
        buffer.add(
            1_000_000, ["r_foot", "l_foot"], [math.nan, 0.0], [700.0, 0.0], [0.1, 0.1], [0.0, 0.0]
        )
    with pytest.raises(CommandError, match="foot_names"):
        buffer.add(1_000_000, ["r_foot"], [0.0], [700.0], [0.1], [0.0])


def test_all_nan_centres_of_pressure_mean_force_and_moment_at_the_ankle():
    buffer = GroundReactionBuffer()
    buffer.add(
        0, ["r_foot", "l_foot"], [0.0, 0.0], [700.0, 10.0], [math.nan, math.nan], [30.0, 0.0]
    )
    assert buffer.at(0).cop_x is None
