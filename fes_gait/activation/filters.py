"""The 20 Hz low-pass that removes sliding-mode switching (thesis 3.3.5, 7.5.1), and excitations.

Low-pass (the thesis gives only the cut-off; order and type are decisions, docs/activation.md):

* live (causal): a Butterworth filter, order 2 by default, -3 dB at the cut-off, discretised by the
  bilinear transform at the stream's step (scipy.signal.butter). Its low-frequency group delay is
  sqrt(2) / (2 pi f_c) = 11 ms at 20 Hz. The state starts at the steady state of the first input
  (the thesis instead repeats the cycle and discards the first, 7.5.1).
* offline (zero-lag): the same filter forward and backward (scipy.signal.sosfiltfilt) with each
  pass's cut-off raised so that the combined response is -3 dB at the cut-off (f_pass = f_c /
  (sqrt(2) - 1)^(1/2n), 24.9 Hz for order 2); no phase lag.
* filtered activations are clipped to [0, 1] (a Butterworth step response overshoots by 4 %).

Excitations (FES): the plant's activation dynamics (thesis 6.4.1, fes_gait.model.muscle_dynamics)
integrates da/dt = k (u + 1)(u - a) exactly over a step with u held: a' = u + (a - u) exp(-k (u +
1) dt). :func:`excitation_for_activation` inverts that step: the u that takes a to a' in dt (Newton
on a function increasing in u), clipped to [0, 1] where a' is out of reach (a rise faster than u =
1 allows, or a fall faster than u = 0). Feeding these excitations to the muscle model reproduces
the activations exactly wherever no clipping occurred.
"""

import math

import numba
import numpy as np
from scipy import signal

__all__ = [
    "lowpass_sections",
    "zero_lag_cutoff",
    "lowpass_initial_state",
    "lowpass_step",
    "zero_lag_lowpass",
    "excitation_for_activation",
]


def lowpass_sections(cutoff_hz, dt, order=2):
    """Second-order sections (n, 6) of the Butterworth low-pass at ``cutoff_hz`` for a step ``dt``
    [s]."""
    if not (isinstance(order, (int, np.integer)) and order >= 1):
        raise ValueError(f"filter order must be an integer >= 1, got {order!r}")
    if not dt > 0.0:
        raise ValueError(f"step must be > 0 s, got {dt!r}")
    nyquist = 0.5 / dt
    if not 0.0 < cutoff_hz < nyquist:
        raise ValueError(
            f"cut-off {cutoff_hz!r} Hz must lie in (0, {nyquist:g}) Hz for a {dt:g} s step"
        )
    return signal.butter(int(order), cutoff_hz, fs=1.0 / dt, output="sos")


def zero_lag_cutoff(cutoff_hz, order=2):
    """Per-pass cut-off for which forward-backward filtering is -3 dB at ``cutoff_hz`` (analogue
    prototype)."""
    return cutoff_hz / (math.sqrt(2.0) - 1.0) ** (1.0 / (2 * order))


def lowpass_initial_state(sections, first_input):
    """Filter state (n, 2, channels) at rest at ``first_input`` (channels,): the output starts
    there."""
    first_input = np.asarray(first_input, dtype=float)
    return signal.sosfilt_zi(sections)[:, :, None] * first_input[None, None, :]


def lowpass_step(sections, state, x):
    """One causal step over all channels: (y (channels,), new state). Direct form II transposed."""
    sections, state, x = (
        np.asarray(sections, dtype=float),
        np.asarray(state, dtype=float),
        np.asarray(x, dtype=float),
    )
    if (
        x.ndim != 1
        or state.shape != (sections.shape[0], 2) + x.shape
        or sections.shape[1:] != (6,)
    ):
        raise ValueError(
            "lowpass_step: sections (n, 6), state (n, 2, channels) and x (channels,) "
            "expected, got "
            f"{sections.shape}, {state.shape}, {x.shape}"
        )
    return _lowpass_step_kernel(sections, state, x)


@numba.njit(cache=True)
def _lowpass_step_kernel(sections, state, x):
    state = state.copy()
    y = x.copy()
    for k in range(sections.shape[0]):
        b0, b1, b2, a1, a2 = (
            sections[k, 0],
            sections[k, 1],
            sections[k, 2],
            sections[k, 4],
            sections[k, 5],
        )
        for c in range(y.shape[0]):
            out = b0 * y[c] + state[k, 0, c]
            state[k, 0, c] = b1 * y[c] - a1 * out + state[k, 1, c]
            state[k, 1, c] = b2 * y[c] - a2 * out
            y[c] = out
    return y, state


@numba.njit(cache=True)
def nan_to_zero(x):
    """np.nan_to_num(x, nan=0.0) of a 1-D array (NaN -> 0, +-inf -> +-the largest float) in one
    kernel call."""
    out = np.empty_like(x)
    largest = np.finfo(np.float64).max
    for i in range(x.shape[0]):
        value = x[i]
        out[i] = (
            0.0
            if math.isnan(value)
            else (largest if value == math.inf else (-largest if value == -math.inf else value))
        )
    return out


def zero_lag_lowpass(x, cutoff_hz, dt, order=2):
    """Forward-backward Butterworth along axis 0 of ``x`` (N, ...), -3 dB at ``cutoff_hz``, no
    lag."""
    sections = lowpass_sections(zero_lag_cutoff(cutoff_hz, order), dt, order)
    return signal.sosfiltfilt(sections, np.asarray(x, dtype=float), axis=0)


def excitation_for_activation(a_start, a_end, dt, rate):
    """(excitation (n,) in [0, 1], clipped (n,) bool): the held excitation taking ``a_start`` to
    ``a_end`` in ``dt`` [s] under da/dt = rate (u + 1)(u - a) (rate =
    MuscleModel.activation_rate)."""
    a_start, a_end = np.asarray(a_start, dtype=float), np.asarray(a_end, dtype=float)
    if a_start.ndim == 1 and a_start.shape == a_end.shape:  # the estimator's every step
        return _excitation_kernel(a_start, a_end, float(dt), float(rate))
    shape = np.broadcast_shapes(a_start.shape, a_end.shape)
    u, clipped = _excitation_kernel(
        np.broadcast_to(a_start, shape).ravel(),
        np.broadcast_to(a_end, shape).ravel(),
        float(dt),
        float(rate),
    )
    return u.reshape(shape), clipped.reshape(shape)


@numba.njit(cache=True)
def _excitation_kernel(a_start, a_end, dt, rate):
    n = a_start.shape[0]
    excitation, clipped = np.empty(n), np.empty(n, dtype=np.bool_)
    # a' = u + (a - u) exp(-k (u + 1) dt): the decays of u = 0 and 1 are the same for every unit
    decay_low, decay_high = math.exp(-rate * (0.0 + 1.0) * dt), math.exp(-rate * (1.0 + 1.0) * dt)
    for i in range(n):
        start, end = a_start[i], a_end[i]
        low, high = 0.0 + (start - 0.0) * decay_low, 1.0 + (start - 1.0) * decay_high
        clipped[i] = (end < low - 1e-12) or (end > high + 1e-12)
        if end <= low or end >= high:  # out of reach: u = 0 or 1 whatever Newton gives
            excitation[i] = 0.0 if end <= low else 1.0
            continue
        # start: the continuous-time inverse with a finite-difference rate, then Newton on the
        # exact step
        target = end
        mean = 0.5 * (start + target)
        slope = (target - start) / (rate * dt)
        u = min(
            max(
                0.5
                * (-(1.0 - mean) + math.sqrt(max((1.0 - mean) ** 2 + 4.0 * (mean + slope), 0.0))),
                0.0,
            ),
            1.0,
        )
        for _ in range(4):
            decay = math.exp(-rate * (u + 1.0) * dt)
            residual = u + (start - u) * decay - target
            derivative = 1.0 - decay - (start - u) * rate * dt * decay
            step = min(max(u - residual / derivative, 0.0), 1.0)
            if step == u:  # a fixed point: the remaining iterations would keep it
                break
            u = step
        excitation[i] = u
    return excitation, clipped
