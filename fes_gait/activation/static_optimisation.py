"""Static optimisation: every unit on its own, minimum sum of squared activations (the strategy
beside 7.4.2).

Problem at one instant, for the requested joints J (capacity.py gives A[j, i] = r_ij * active_i and
the targets with the passive moment already taken out):

    minimise   1/2 sum_i a_i^2 + 1/2 sum_j (reserve_j / r_opt)^2
    subject to sum_i A[j, i] a_i + reserve_j = target_j  (j in J),   0 <= a_i <= 1.

The reserves are OpenSim's reserve actuators: they take only what the muscles cannot produce, and
report it. With r_opt = 0.01 N m (default) a reserve N m costs as much as 10^4 full activations, so
wherever the moments are feasible the reserves stay below about 1e-3 N m, and where they are not
the reserve is the shortfall (to the same order).

Solver (a dedicated one, fast enough for every 1 kHz step): the dual in the 9 joint multipliers
lambda is concave and piecewise quadratic; its maximiser gives a = clip(A^T lambda, 0, 1) and
reserve = r_opt^2 lambda. Semi-smooth Newton on the dual gradient g = target - A a - reserve with
the generalised Hessian A_F A_F^T + r_opt^2 I (F = units strictly inside (0, 1)), an Armijo line
search on the dual, and a warm start: the best (highest dual value) of the last two steps'
multipliers and of the multipliers without bounds. Once the active set is right one Newton step is
exact, so a slowly changing stream needs one or two 9x9 solves per step. The KKT conditions hold at
the returned point to the tolerance (1e-8 N m on the moment balance): a unit is active only if its
moments agree with the joints' multipliers, A^T lambda > 0.
"""

import numba
import numpy as np

__all__ = [
    "StaticOptimisationResult",
    "static_optimisation",
    "solve_dual",
    "static_optimisation_kernel",
    "DEFAULT_RESERVE_OPTIMAL_MOMENT",
]

DEFAULT_RESERVE_OPTIMAL_MOMENT = 0.01  # N m
_TOLERANCE = 1e-8  # N m, moment balance
_MAX_ITERATIONS = 100
_ARMIJO = 1e-4


@numba.njit(cache=True)
def _clip_unit(z):
    a = np.empty_like(z)
    for i in range(z.shape[0]):
        a[i] = 0.0 if z[i] <= 0.0 else (1.0 if z[i] >= 1.0 else z[i])
    return a


@numba.njit(cache=True)
def _dual_value(A, b, w, lam):
    """phi(lambda) = lambda.b - sum h(A^T lambda) - w/2 |lambda|^2 (h: conjugate of a^2/2 on [0,
    1])."""
    z = A.T @ lam
    value = lam @ b - 0.5 * w * (lam @ lam)
    for i in range(z.shape[0]):
        if z[i] >= 1.0:
            value -= z[i] - 0.5
        elif z[i] > 0.0:
            value -= 0.5 * z[i] * z[i]
    return value


@numba.njit(cache=True)
def solve_dual(A, b, w, warm_starts, tolerance, max_iterations):
    """(a, lambda, iterations, converged) for A (m, n), targets b (m,), w = r_opt^2, from the best
    (highest dual value) of the warm starts (k, m) and the multipliers of the problem without
    bounds."""
    m, n = A.shape
    lam = np.linalg.solve(A @ A.T + w * np.eye(m), b)
    best_value = _dual_value(A, b, w, lam)
    for k in range(warm_starts.shape[0]):
        value = _dual_value(A, b, w, warm_starts[k])
        if value > best_value:
            lam, best_value = warm_starts[k].copy(), value
    for iteration in range(max_iterations + 1):
        z = A.T @ lam
        a = _clip_unit(z)
        gradient = b - A @ a - w * lam
        if np.max(np.abs(gradient)) <= tolerance:
            return a, lam, iteration, True
        if iteration == max_iterations:
            break
        hessian = w * np.eye(m)
        for i in range(n):  # the upper triangle, mirrored: the same terms in the same order
            if 0.0 < z[i] < 1.0:
                for j in range(m):
                    for k in range(j, m):
                        hessian[j, k] += A[j, i] * A[k, i]
        for j in range(m):
            for k in range(j):
                hessian[j, k] = hessian[k, j]
        step = np.linalg.solve(hessian, gradient)
        slope, t, accepted = gradient @ step, 1.0, False
        while t > 1e-12:  # Armijo; best_value is the dual value at lam
            trial = _dual_value(A, b, w, lam + t * step)
            if not trial < best_value + _ARMIJO * t * slope:
                accepted = True
                break
            t *= 0.5
        lam = lam + t * step
        best_value = trial if accepted else _dual_value(A, b, w, lam)
    return a, lam, max_iterations, False


class StaticOptimisationResult:
    """activation (94,), reserve_moments (9,) [N m] (NaN where not requested), multipliers (9,)
    (warm start for the next step; 0 where not requested), iterations, converged."""

    __slots__ = ("activation", "reserve_moments", "multipliers", "iterations", "converged")

    def __init__(self, activation, reserve_moments, multipliers, iterations, converged):
        self.activation, self.reserve_moments, self.multipliers = (
            activation,
            reserve_moments,
            multipliers,
        )
        self.iterations, self.converged = iterations, converged


@numba.njit(cache=True)
def static_optimisation_kernel(active_moments, targets, requested, w, warm_starts, count):
    """static_optimisation on arrays: active_moments (94, 9) (MuscleCapacity.active_moments),
    targets (9,), requested (9,) bool, w = r_opt^2, the first ``count`` rows of warm_starts (k, 9)
    (newest first). Returns (activation, reserve_moments, multipliers, iterations, converged)."""
    n_joints, n_muscles = requested.shape[0], active_moments.shape[0]
    rows = np.flatnonzero(requested)
    reserve = np.full(n_joints, np.nan)
    full_multipliers = np.zeros(n_joints)
    if rows.size == 0:
        return np.zeros(n_muscles), reserve, full_multipliers, 0, True
    A = np.empty((rows.size, n_muscles))
    b = np.empty(rows.size)
    for r in range(rows.size):
        A[r] = active_moments[:, rows[r]]
        b[r] = targets[rows[r]]
    warm = np.empty((count, rows.size))
    for k in range(count):
        for r in range(rows.size):
            warm[k, r] = warm_starts[k, rows[r]]
    a, lam, iterations, converged = solve_dual(A, b, w, warm, _TOLERANCE, _MAX_ITERATIONS)
    for r in range(rows.size):
        reserve[rows[r]] = w * lam[r]
        full_multipliers[rows[r]] = lam[r]
    return a, reserve, full_multipliers, iterations, converged


def static_optimisation(
    capacity,
    targets,
    requested,
    *,
    reserve_optimal_moment=DEFAULT_RESERVE_OPTIMAL_MOMENT,
    multipliers=(),
):
    """Solve the problem above for active targets (9,) on the ``requested`` joints
    (capacity.active_targets).

    ``multipliers``: warm starts, each (9,) (the last steps' results). The solver starts from the
    best of them and of the multipliers of the problem without bounds (under sliding-mode switching
    the moments flip sign every step, and the step before last is the better start).
    """
    if not reserve_optimal_moment > 0.0:
        raise ValueError(f"reserve_optimal_moment must be > 0 N m, got {reserve_optimal_moment!r}")
    requested = np.asarray(requested, dtype=bool)
    warm = np.array([np.asarray(m, dtype=float) for m in multipliers]).reshape(
        len(multipliers), requested.shape[0]
    )
    return StaticOptimisationResult(
        *static_optimisation_kernel(
            capacity.active_moments,
            np.asarray(targets, dtype=float),
            requested,
            reserve_optimal_moment**2,
            warm,
            len(multipliers),
        )
    )
