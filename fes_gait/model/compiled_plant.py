"""`CompiledPlant`: a PlantModel packed into the arrays the compiled step takes
(PlantModel.compiled), with its output layout and zero inputs: the one public object that
`plant.step` and the benchmarks call `plant_kernel.simulate_kernel` with.

Split from `plant_kernel` (the arithmetic) because building and viewing the packed form is plain
Python on the layout (`plant_kernel_layout`), not compiled code.
"""

from dataclasses import dataclass

import numpy as np

from fes_gait.model import contact, muscle_curves
from fes_gait.model.joints import N_COORDINATES, N_JOINTS
from fes_gait.model.plant_kernel_layout import (
    MUSCLE_INT_COLUMNS,
    output_bounds,
    pack_model,
    unpack_model,
)


def frozen(values, dtype=float):
    """A read-only C-contiguous copy (or the array itself when it already is one): the kernels are
    compiled for read-only model arrays, and one array type avoids a second compilation."""
    array = np.ascontiguousarray(values, dtype=dtype)
    if array.flags.writeable:
        array = array.copy()
        array.setflags(write=False)
    return array


def no_muscle_arrays():
    """Stand-ins shaped like MuscleModel.kernel_arrays for 0 units."""
    return (
        np.zeros((N_JOINTS, 6)),
        np.zeros((0, 5)),
        np.zeros((0, MUSCLE_INT_COLUMNS), dtype=np.int64),
        np.zeros(1, dtype=np.int64),
        np.zeros((0, muscle_curves.N_TABLE)),
        np.zeros(muscle_curves.N_CONSTANTS),
    )


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class CompiledPlant:
    """A plant model as the compiled step takes it (PlantModel.compiled): the packed model vectors,
    the output layout and the zero inputs. Call simulate_kernel(floats, ints, q, qd, muscle_state,
    joint_moments, tau, excitation, ground_reaction, dt, t, n_steps, out) with out = new_output();
    `views(out)` shapes its results, `arrays()` gives the model parts in step_core's argument order
    (benchmarks)."""

    floats: np.ndarray  # read-only, plant_kernel_layout
    ints: np.ndarray
    n_muscles: int  # units stepped inside the kernel (0: none, or a custom muscle_step)
    zero_inputs: (
        tuple  # joint moments (9,), generalised forces (12,), excitation, ground (N_MEASURED,)
    )
    output_slices: tuple  # of the output vector's parts (output_bounds)
    output_size: int

    @classmethod
    def build(
        cls,
        tree,
        options,
        ligament_table,
        hold,
        element_index,
        element_points,
        law,
        muscle_arrays=None,
        n_excitations=0,
    ):
        """tree: skeleton.tree_arrays; options (N_OPTIONS,); hold (9, 3); muscle_arrays:
        MuscleModel.kernel_arrays, or None for no muscles inside the kernel; n_excitations: the
        length of the excitation input (a custom muscle_step takes excitations the kernel does not
        use)."""
        if muscle_arrays is None:
            muscle_arrays = no_muscle_arrays()
        floats, ints = (
            frozen(a, a.dtype)
            for a in pack_model(
                *tree,
                options,
                ligament_table,
                hold,
                element_index,
                element_points,
                law,
                *muscle_arrays,
            )
        )
        n_muscles = int(muscle_arrays[4].shape[0])
        zero_inputs = (
            np.zeros(N_JOINTS),
            np.zeros(N_COORDINATES),
            np.zeros(n_excitations),
            np.zeros(contact.N_MEASURED),
        )  # never written by the kernel
        bounds = [int(b) for b in output_bounds(n_muscles)]
        slices = tuple(slice(a, b) for a, b in zip(bounds[:-1], bounds[1:]))
        return cls(floats, ints, n_muscles, zero_inputs, slices, bounds[-1])

    @property
    def muscle_state_shape(self):
        return (3, self.n_muscles)

    def new_output(self):
        return np.empty(self.output_size)

    def views(self, out):
        """(q, qd, reactions (2, 3), muscle state (3, M), muscle forces, muscle joint moments) of
        `out` (sliced here: a compiled split_outputs would box six arrays, ~3 us)."""
        q, qd, reactions, muscle_values, forces, moments = self.output_slices
        return (
            out[q],
            out[qd],
            out[reactions].reshape(2, 3),
            out[muscle_values].reshape(3, self.n_muscles),
            out[forces],
            out[moments],
        )

    def arrays(self):
        return unpack_model(self.floats, self.ints)
