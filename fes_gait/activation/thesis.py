"""The thesis's moment-to-activation strategy (7.4.2), one group signal per functional group
(7.4.1).

Each group g has a maximum moment vector G_g[j] = sum over its units of r_ij * active_i
(capacity.py); activation a_g adds a_g * G_g. Per leg, in the thesis's order:

1. Toe (and lumbar, 7.4.2 first paragraph): one antagonistic pair; a = M_control / M_max, kept >=
   0, so only the group pulling in the moment's direction is active. Capped at 1.
2. Ankle: the toe groups also cross the ankle; their ankle moment is subtracted first (a decision:
   the thesis does not say, but only then do the activations reproduce the ankle moment). For a
   plantarflexing remainder, gastrocnemius first: minimise |M_knee - G_gastroc,knee A_g| subject to
   M_ankle = A_s G_soleus,ankle + A_g G_gastroc,ankle, 0 <= A <= 1 and |A_g^2 - A_s^2| <= 0.25.
   Then soleus carries the rest (that equality) and tibialis anterior is 0; for a dorsiflexing
   remainder gastrocnemius and soleus are 0 and tibialis anterior takes the ratio.
3. Hip and knee (the knee moment less gastrocnemius's): "individual minimisation calculations for
   each knee and hip joint by the same process": (A) the biarticular group pulling the hip's way
   shares the hip moment with the hip's own group, minimising the knee mismatch, with the same 0.25
   constraint; the knee's own group takes the knee remainder by ratio. (B) the same with hip and
   knee swapped. "The calculation which results in the smallest activation levels is then
   selected": the candidate that meets the moments (smaller total shortfall, when either
   saturates), then the smaller sum of squared activations (a decision: the thesis does not name
   the measure); ties go to (A).

Which group of a pair acts is decided by the sign of its current maximum moment, not by its name
(7.4.1's "Hip & knee flexors" extends the knee: rectus femoris dominates it). The one-dimensional
problem of step 2 is solved in closed form: with A_s = c - d A_g (c, d > 0), f(A_g) = A_g^2 - A_s^2
is increasing wherever both activations are non-negative, so the feasible set is an interval and
the minimiser of the convex objective is M_knee / G_gastroc,knee clipped to it. Moments beyond the
groups' capacity saturate the groups at 1; the shortfall is reported as the reserve moment.
"""

from __future__ import annotations

import dataclasses
import math

import numba
import numpy as np

from fes_gait.model.joints import JOINT_INDEX

from .groups import SIDES

__all__ = [
    "ThesisPlan",
    "thesis_plan",
    "thesis_group_activations",
    "thesis_strategy_kernel",
    "produced_active_moments",
    "shared_pair",
    "THESIS_GROUP_IDS",
    "ACTIVATION_SPREAD",
]

ACTIVATION_SPREAD = 0.25  # |A_bi^2 - A_mono^2| <= 0.25 (thesis 7.4.2)
LUMBAR_PAIR = ("lumbar_flexors", "lumbar_extensors")
TOE_GROUPS = ("toe_flexors", "toe_extensors")  # set by the toe moment alone (7.4.2)
LEG_ROLES = (
    "toe_flexors",
    "toe_extensors",
    "gastrocnemius",
    "soleus",
    "ankle_dorsiflexor",
    "hip_flexors",
    "hip_extensors",
    "hip_knee_flexors",
    "hip_knee_extensors",
    "knee_flexors",
    "knee_extensors",
)
THESIS_GROUP_IDS = LUMBAR_PAIR + LEG_ROLES
LEG_JOINTS = ("hip", "knee", "ankle", "toe")
LUMBAR = JOINT_INDEX["lumbar"]


@dataclasses.dataclass(frozen=True, eq=False)
class ThesisPlan:
    """The group table seen by the strategy: the (groups, muscles) 0/1 summing matrix and role
    indices."""

    summing: np.ndarray  # (G, 94), MuscleGroups.summing
    lumbar: tuple  # (flexor group, extensor group) indices
    legs: tuple  # per side: dict role -> group index, and the side's joint indices
    lumbar_pair: np.ndarray  # lumbar as an int array (the kernel's)
    table: (
        np.ndarray
    )  # (2, 15) per side: the LEG_ROLES group indices, then the LEG_JOINTS indices (the kernel's)

    def group_moments(self, capacity):
        """(G, 9) maximum (full-activation, active-only) joint moments of each group."""
        return self.summing @ capacity.active_moments


def thesis_plan(groups):
    """Check that the table has every group the thesis strategy needs and index them."""
    missing = [group_id for group_id in LUMBAR_PAIR if group_id not in groups.ids]
    missing += [
        f"{side}_{role}"
        for role in LEG_ROLES
        for side in SIDES
        if not any(i == role and s == side for i, s in zip(groups.ids, groups.sides))
    ]
    if missing:
        raise ValueError(
            f"{groups.source}: the thesis strategy needs groups {missing} "
            f"(table ids {list(THESIS_GROUP_IDS)}; leg groups per_side: true)"
        )
    legs = tuple(
        (
            {role: groups.find(role, side) for role in LEG_ROLES},
            tuple(JOINT_INDEX[f"{side}_{joint}"] for joint in LEG_JOINTS),
        )
        for side in SIDES
    )
    lumbar = (groups.find(LUMBAR_PAIR[0]), groups.find(LUMBAR_PAIR[1]))
    table = np.array(
        [[roles[role] for role in LEG_ROLES] + list(joints) for roles, joints in legs],
        dtype=np.int64,
    )
    return ThesisPlan(groups.summing, lumbar, legs, np.array(lumbar, dtype=np.int64), table)


# The strategy runs as one numba kernel (the estimator calls it at every 1 kHz step). A group
# activation
# dict of the rules above is an array here; a hip/knee candidate is a short list of (group,
# activation) in
# the order the rules set them, so that every sum adds the same terms in the same order as the
# rules read.


@numba.njit(cache=True)
def _ratio(target, moment_a, moment_b, two):
    """7.4.2's a = M_control / M_max >= 0 over one group (two False) or a pair: (a, a pulls, b
    pulls)."""
    pull_a = target * moment_a > 0.0
    pull_b = two and target * moment_b > 0.0
    if not (pull_a or pull_b):
        return 0.0, False, False
    total = 0.0
    if pull_a:
        total += moment_a
    if pull_b:
        total += moment_b
    value = target / total
    return (1.0 if 1.0 < value else value), pull_a, pull_b


@numba.njit(cache=True)
def _spread_root(c, d, spread):
    """A_g where f(A_g) = A_g^2 - (c - d A_g)^2 = spread on its increasing branch (NaN if f never
    gets there)."""
    discriminant = c * c + spread * (1.0 - d * d)
    if discriminant < 0.0:
        return math.nan
    return (c * c + spread) / (c * d + math.sqrt(discriminant))


@numba.njit(cache=True)
def _clip(x, low, high):
    x = low if low > x else x
    return high if high < x else x


@numba.njit(cache=True)
def shared_pair(target_shared, bi_shared, mono_shared, target_other, bi_other):
    """(A_bi, A_mono) for the gastrocnemius-soleus problem of 7.4.2 and its hip/knee analogues.

    The biarticular and the one-joint group share the moment at the shared joint exactly (up to
    saturation) and the biarticular one minimises |target_other - A_bi bi_other| at its other
    joint, under 0 <= A <= 1 and |A_bi^2 - A_mono^2| <= 0.25. Groups not pulling the shared
    target's way rest.
    """
    bi_pulls, mono_pulls = target_shared * bi_shared > 0.0, target_shared * mono_shared > 0.0
    if not bi_pulls and not mono_pulls:
        return 0.0, 0.0
    if not bi_pulls:
        value = target_shared / mono_shared
        return 0.0, (1.0 if 1.0 < value else value)
    if not mono_pulls:
        value = target_shared / bi_shared
        return (1.0 if 1.0 < value else value), 0.0
    c, d = target_shared / mono_shared, bi_shared / mono_shared  # A_mono = c - d A_bi
    low = (c - 1.0) / d
    low = low if low > 0.0 else 0.0
    high = c / d
    high = 1.0 if 1.0 < high else high
    if low > high:  # beyond the pair's capacity
        return 1.0, 1.0
    if low * low - (c - d * low) ** 2 < -ACTIVATION_SPREAD:
        root = _spread_root(c, d, -ACTIVATION_SPREAD)
        low = high if math.isnan(root) else _clip(root, low, high)
    if high * high - (c - d * high) ** 2 > ACTIVATION_SPREAD:
        root = _spread_root(c, d, ACTIVATION_SPREAD)
        high = low if math.isnan(root) else _clip(root, low, high)
    preferred = (
        target_other / bi_other if bi_other != 0.0 else c / (1.0 + d)
    )  # else: equal activations
    bi = _clip(preferred, low, high)
    return bi, _clip(c - d * bi, 0.0, 1.0)


@numba.njit(cache=True)
def _pick(moments, group_a, group_b, joint, target):
    """The group of the pair pulling ``target``'s way at ``joint`` with the largest moment there
    (first on a tie; -1: none)."""
    best, largest = -1, 0.0
    for g in (group_a, group_b):
        if target * moments[g, joint] > 0.0 and (best < 0 or abs(moments[g, joint]) > largest):
            best, largest = g, abs(moments[g, joint])
    return best


@numba.njit(cache=True)
def _set(groups, values, count, g, value):
    """Set group g in a candidate list (a new group goes last); returns the new length."""
    for i in range(count):
        if groups[i] == g:
            values[i] = value
            return count
    groups[count], values[count] = g, value
    return count + 1


@numba.njit(cache=True)
def _produced(moments, groups, values, count, joint):
    total = 0.0
    for i in range(count):
        total += values[i] * moments[groups[i], joint]
    return total


@numba.njit(cache=True)
def _hip_knee_candidate(
    moments,
    bi_pair,
    mono_shared_pair,
    mono_other_pair,
    shared_joint,
    other_joint,
    target_shared,
    target_other,
    groups,
    values,
):
    """Candidate (A) (shared = hip) or (B) (shared = knee) into groups/values; returns its
    length."""
    count = 0
    bi = _pick(moments, bi_pair[0], bi_pair[1], shared_joint, target_shared)
    mono = _pick(moments, mono_shared_pair[0], mono_shared_pair[1], shared_joint, target_shared)
    if bi >= 0 or mono >= 0:
        a_bi, a_mono = shared_pair(
            target_shared,
            0.0 if bi < 0 else moments[bi, shared_joint],
            0.0 if mono < 0 else moments[mono, shared_joint],
            target_other,
            0.0 if bi < 0 else moments[bi, other_joint],
        )
        if bi >= 0:
            count = _set(groups, values, count, bi, a_bi)
        if mono >= 0:
            count = _set(groups, values, count, mono, a_mono)
    remainder = target_other - _produced(moments, groups, values, count, other_joint)
    flexor, extensor = mono_other_pair
    value, flexor_pulls, extensor_pulls = _ratio(
        remainder, moments[flexor, other_joint], moments[extensor, other_joint], True
    )
    if flexor_pulls:
        count = _set(groups, values, count, flexor, value)
    if extensor_pulls:
        count = _set(groups, values, count, extensor, value)
    return count


@numba.njit(cache=True)
def _shortfall(moments, groups, values, count, hip, knee, hip_target, knee_target):
    return abs(hip_target - _produced(moments, groups, values, count, hip)) + abs(
        knee_target - _produced(moments, groups, values, count, knee)
    )


@numba.njit(cache=True)
def _squares(values, count):
    total = 0.0
    for i in range(count):
        total += values[i] * values[i]
    return total


@numba.njit(cache=True)
def thesis_kernel(moments, targets, lumbar_pair, legs):
    """Group activations (G,) from the group moments (G, 9), active targets (9,), the lumbar pair's
    group indices (2,) and ThesisPlan.table (per leg: LEG_ROLES group indices, then hip, knee,
    ankle, toe)."""
    activation = np.zeros(moments.shape[0])
    flexor, extensor = lumbar_pair[0], lumbar_pair[1]
    value, flexor_pulls, extensor_pulls = _ratio(
        targets[LUMBAR], moments[flexor, LUMBAR], moments[extensor, LUMBAR], True
    )
    if flexor_pulls:
        activation[flexor] = value
    if extensor_pulls:
        activation[extensor] = value
    groups_a, values_a = np.empty(4, np.int64), np.empty(4)
    groups_b, values_b = np.empty(4, np.int64), np.empty(4)
    for leg in range(legs.shape[0]):
        roles = legs[leg]
        hip, knee, ankle, toe = roles[11], roles[12], roles[13], roles[14]
        toe_flexors, toe_extensors = roles[0], roles[1]
        value, flexor_pulls, extensor_pulls = _ratio(
            targets[toe], moments[toe_flexors, toe], moments[toe_extensors, toe], True
        )
        if flexor_pulls:
            activation[toe_flexors] = value
        if extensor_pulls:
            activation[toe_extensors] = value
        toe_moment = 0.0
        toe_moment += activation[toe_flexors] * moments[toe_flexors, ankle]
        toe_moment += activation[toe_extensors] * moments[toe_extensors, ankle]
        ankle_target = targets[ankle] - toe_moment
        gastrocnemius, soleus = roles[2], roles[3]
        if (
            ankle_target * moments[soleus, ankle] > 0.0
            or ankle_target * moments[gastrocnemius, ankle] > 0.0
        ):
            activation[gastrocnemius], activation[soleus] = shared_pair(
                ankle_target,
                moments[gastrocnemius, ankle],
                moments[soleus, ankle],
                targets[knee],
                moments[gastrocnemius, knee],
            )
        else:
            dorsiflexor = roles[4]
            value, pulls, _ = _ratio(ankle_target, moments[dorsiflexor, ankle], 0.0, False)
            if pulls:
                activation[dorsiflexor] = value
        knee_target = targets[knee] - activation[gastrocnemius] * moments[gastrocnemius, knee]
        hip_pair, bi_pair, knee_pair = (
            (roles[5], roles[6]),
            (roles[7], roles[8]),
            (roles[9], roles[10]),
        )
        count_a = _hip_knee_candidate(
            moments,
            bi_pair,
            hip_pair,
            knee_pair,
            hip,
            knee,
            targets[hip],
            knee_target,
            groups_a,
            values_a,
        )
        count_b = _hip_knee_candidate(
            moments,
            bi_pair,
            knee_pair,
            hip_pair,
            knee,
            hip,
            knee_target,
            targets[hip],
            groups_b,
            values_b,
        )
        # the candidate that meets the targets (smaller total shortfall), then the smaller sum of
        # squares
        tolerance = 1e-9 * (1.0 + (abs(targets[hip]) + abs(knee_target)))
        gap = _shortfall(
            moments, groups_b, values_b, count_b, hip, knee, targets[hip], knee_target
        ) - _shortfall(moments, groups_a, values_a, count_a, hip, knee, targets[hip], knee_target)
        if gap < -tolerance or (
            abs(gap) <= tolerance and _squares(values_b, count_b) < _squares(values_a, count_a)
        ):
            for i in range(count_b):
                activation[groups_b[i]] = values_b[i]
        else:
            for i in range(count_a):
                activation[groups_a[i]] = values_a[i]
    return activation


@numba.njit(cache=True)
def thesis_strategy_kernel(
    active_moments, targets, requested, summing, lumbar_pair, legs, membership
):
    """The strategy on arrays: active_moments (94, 9) (MuscleCapacity.active_moments), active
    targets (9,), requested (9,) bool, ThesisPlan.summing / lumbar_pair / table and
    MuscleGroups.membership (-1: in no group). Returns (unit activations (94,), reserve moments
    (9,): requested minus produced, NaN where not requested)."""
    moments = np.dot(summing, active_moments)  # ThesisPlan.group_moments
    group_activation = thesis_kernel(moments, targets, lumbar_pair, legs)
    produced = np.dot(moments.T, group_activation)  # produced_active_moments
    reserve = np.empty(targets.shape[0])
    for j in range(targets.shape[0]):
        reserve[j] = targets[j] - produced[j] if requested[j] else math.nan
    units = np.empty(membership.shape[0])  # MuscleGroups.expand
    for i in range(membership.shape[0]):
        units[i] = 0.0 if membership[i] < 0 else group_activation[membership[i]]
    return units, reserve


def thesis_group_activations(plan, capacity, targets, group_moments=None):
    """Group activations (G,) in [0, 1] for active moment targets (9,) [N m] (unrequested joints:
    0); ``group_moments``: plan.group_moments(capacity) when the caller has it."""
    moments = plan.group_moments(capacity) if group_moments is None else group_moments
    targets = np.asarray(targets, dtype=float)
    if targets.shape != (moments.shape[1],) or moments.shape[0] != plan.summing.shape[0]:
        raise ValueError(
            f"targets ({moments.shape[1]},) and group moments ({plan.summing.shape[0]}, "
            "9) expected, got "
            f"{targets.shape} and {moments.shape}"
        )
    return thesis_kernel(moments, targets, plan.lumbar_pair, plan.table)


def produced_active_moments(plan, capacity, group_activation, group_moments=None):
    """(9,) active joint moments [N m] of group activations (the strategy's own bookkeeping)."""
    moments = plan.group_moments(capacity) if group_moments is None else group_moments
    return moments.T @ np.asarray(group_activation, dtype=float)
