"""The sliding-mode tracking law of thesis 7.3 (Edwards & Spurgeon's modified law).

With e = q - q_ref and s = lambda e + de/dt, the desired acceleration of every generalised
coordinate is

    q''_des = q''_ref - (lambda + Phi) e' - Phi lambda e - rho * switch(s)

so that, under exact inverse dynamics, s' = -Phi s - rho switch(s): s reaches zero in finite
time and then e decays as e' = -lambda e (ideal sliding). Switching functions:

* "sign": the thesis's discontinuous sgn(s) (chatters at the control rate);
* "saturation": sat(s / eps), a boundary layer of width eps that trades chattering for a
  bounded error inside the layer;
* "super_twisting": -k1 |s|^(1/2) sgn(s) + v, v' = -k2 sgn(s) (a second-order sliding mode
  whose output is continuous); the state v is carried in SwitchingState.

Everything here is per coordinate over the 12 coordinates; the gains may differ per coordinate
(thesis defaults lambda = 200, rho = 200, Phi = 100 everywhere). The law runs as a numba kernel
(`law_kernel`), which the controller's compiled step (fes_gait.control.controller) calls inside its
own kernel at every 1 kHz step; `desired_acceleration` is its checked entry point.
"""

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from fes_gait.model.joints import COORDINATES, N_COORDINATES

SWITCHING_FUNCTIONS = ("sign", "saturation", "super_twisting")
SIGN, SATURATION, SUPER_TWISTING = range(3)  # the kernel's codes, SWITCHING_FUNCTIONS order
GAIN_NAMES = ("lam", "rho", "phi", "boundary_layer", "twisting_k1", "twisting_k2")


def _per_coordinate(value, name):
    array = np.broadcast_to(np.asarray(value, dtype=float), (N_COORDINATES,)).copy()
    if not np.all(np.isfinite(array)) or np.any(array < 0):
        raise ValueError(
            f"sliding-mode gain '{name}' must be finite and non-negative, got {value!r}"
        )
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class SlidingModeGains:
    """Gains of the law, one value per generalised coordinate (scalars broadcast)."""

    lam: np.ndarray = 200.0
    rho: np.ndarray = 200.0
    phi: np.ndarray = 100.0
    switching: str = "sign"
    boundary_layer: np.ndarray = 0.05
    twisting_k1: np.ndarray = 30.0
    twisting_k2: np.ndarray = 400.0

    def __post_init__(self):
        if self.switching not in SWITCHING_FUNCTIONS:
            raise ValueError(
                f"switching must be one of {SWITCHING_FUNCTIONS}, got {self.switching!r}"
            )
        for name in GAIN_NAMES:
            object.__setattr__(self, name, _per_coordinate(getattr(self, name), name))
        if self.switching == "saturation" and np.any(self.boundary_layer <= 0):
            raise ValueError("boundary_layer must be positive for saturation switching")
        table = np.array([getattr(self, name) for name in GAIN_NAMES])
        table.setflags(write=False)
        object.__setattr__(self, "table", table)  # (6, 12) in GAIN_NAMES order: the kernel's

    @property
    def switching_code(self):
        return SWITCHING_FUNCTIONS.index(self.switching)

    @classmethod
    def from_mapping(cls, values):
        """Gains from a parameter mapping: scalars, or {coordinate name: value} overrides on a
        default."""
        values = dict(values or {})
        kwargs = {}
        for name in GAIN_NAMES:
            if name not in values:
                continue
            value = values.pop(name)
            if isinstance(value, dict):
                default = getattr(cls, name)
                array = np.full(N_COORDINATES, float(value.pop("default", default)))
                for coordinate, override in value.items():
                    if coordinate not in COORDINATES:
                        raise ValueError(f"unknown coordinate '{coordinate}' in gain '{name}'")
                    array[COORDINATES.index(coordinate)] = float(override)
                value = array
            kwargs[name] = value
        if "switching" in values:
            kwargs["switching"] = values.pop("switching")
        if values:
            raise ValueError(f"unknown sliding-mode parameters: {sorted(values)}")
        return cls(**kwargs)


@dataclass(frozen=True)
class SwitchingState:
    """Internal state of the switching function (the super-twisting integral; zero otherwise)."""

    integral: np.ndarray = field(default_factory=lambda: np.zeros(N_COORDINATES))


@numba.njit(cache=True)
def _sign(x):
    """np.sign of a float (NaN stays NaN)."""
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else (0.0 if x == 0.0 else x))


@numba.njit(cache=True)
def law_kernel(table, switching, integral, q, qd, q_ref, qd_ref, qdd_ref, dt, out):
    """The law for every coordinate: table (6, 12) SlidingModeGains.table, switching its code,
    integral (12,) the super-twisting state; fills out (5, 12) with q''_des, e, e', s and the next
    integral (the same one unless super-twisting)."""
    for i in range(q.shape[0]):
        lam, rho, phi = table[0, i], table[1, i], table[2, i]
        position_error = q[i] - q_ref[i]
        velocity_error = qd[i] - qd_ref[i]
        s = lam * position_error + velocity_error
        next_integral = integral[i]
        if switching == SIGN:
            switch = rho * _sign(s)
        elif switching == SATURATION:
            ratio = s / table[3, i]
            switch = rho * (-1.0 if ratio < -1.0 else (1.0 if ratio > 1.0 else ratio))
        else:  # u = k1 sqrt|s| sgn(s) - v with v' = -k2 sgn(s), returned as a "switch" term
            next_integral = integral[i] - table[5, i] * _sign(s) * dt
            switch = table[4, i] * math.sqrt(abs(s)) * _sign(s) - next_integral
        out[0, i] = qdd_ref[i] - (lam + phi) * velocity_error - phi * lam * position_error - switch
        out[1, i] = position_error
        out[2, i] = velocity_error
        out[3, i] = s
        out[4, i] = next_integral


def desired_acceleration(gains, state, q, qd, q_ref, qd_ref, qdd_ref, dt):
    """Desired q'' of the law; returns (qdd_desired, position error, velocity error, s, new state).

    dt is the control period, used only by the super-twisting integral.
    """
    vectors = [
        np.ascontiguousarray(np.broadcast_to(np.asarray(v, dtype=float), (N_COORDINATES,)))
        for v in (state.integral, q, qd, q_ref, qd_ref, qdd_ref)
    ]
    out = np.empty((5, N_COORDINATES))
    law_kernel(gains.table, gains.switching_code, *vectors, float(dt), out)
    new_state = SwitchingState(out[4]) if gains.switching == "super_twisting" else state
    return out[0], out[1], out[2], out[3], new_state


def steady_error_under_disturbance(gains, disturbance_acceleration):
    """Steady errors e (12,) under constant unknown accelerations a_d (12,) that the inverse
    dynamics does not know (q'' = q''_des + a_d, thesis test C5 without the forces' feed-forward).

    At rest on the reference (e' = 0, s = lambda e) the law balances a_d = Phi lambda e + rho
    switch(s): inside a saturation layer (lambda |e| < eps) e = a_d / (lambda (Phi + rho / eps));
    otherwise, and for sign switching once |a_d| > rho, e = (a_d - rho sgn(a_d)) / (Phi lambda);
    with sign switching and |a_d| <= rho, e = 0 (ideal sliding holds it). Super-twisting integrates
    a_d away: 0.
    """
    a = np.asarray(disturbance_acceleration, dtype=float)
    outside = np.sign(a) * np.maximum(np.abs(a) - gains.rho, 0.0) / (gains.phi * gains.lam)
    if gains.switching == "sign":
        return outside
    if gains.switching == "super_twisting":
        return np.zeros_like(a)
    inside = a / (gains.lam * (gains.phi + gains.rho / gains.boundary_layer))
    return np.where(gains.lam * np.abs(inside) < gains.boundary_layer, inside, outside)


def ramp_lag_with_zero_desired_velocity(gains, coordinate, ramp_rate):
    """Steady-state lag of a ramp q_ref = r t tracked with q'_ref = q''_ref = 0 (thesis test C3).

    With e' measured as q' (the reference velocity being zero) the closed loop s' = -r lam - Phi s
    - rho sgn(s) has its sliding surface s = 0 reachable from below while rho >= lam r; on it
    q' = -lam e, so a steady ramp q' = r lags by r / lam. If rho < lam r sliding is lost and the
    linear part sets the lag: 0 = -(lam + Phi) r + Phi lam d + rho gives d = ((lam + Phi) r - rho)
    / (Phi lam). With the thesis gains and r = 1 rad/s both give 0.005 rad.
    """
    lam, rho, phi = (float(getattr(gains, n)[coordinate]) for n in ("lam", "rho", "phi"))
    if rho >= lam * abs(ramp_rate):
        return abs(ramp_rate) / lam
    return ((lam + phi) * abs(ramp_rate) - rho) / (phi * lam)
