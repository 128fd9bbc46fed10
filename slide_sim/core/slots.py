"""The packed parameter array P that the jitted kernels read: one slot per physics parameter.

Generated from the physics rows of the declaration table, in table order
(``params.PHYSICS_NAMES``), so that a new parameter is one row there plus its use in the
equations.  Numbers are stored as they are, booleans as 0/1, a string as its index in the
spec's choices.  Kernels read slots through module constants (compile-time for numba).
It is its own module so that ``dynamics`` and ``devices`` can both name slots.
"""

import numpy as np

from slide_sim.core.params import PHYSICS_NAMES, SPEC_BY_NAME

SLOT: dict[str, int] = {name: i for i, name in enumerate(PHYSICS_NAMES)}
N_P = len(PHYSICS_NAMES)


def _slot_value(spec, value) -> float:
    if spec.choices is not None:
        return float(spec.choices.index(value))
    return float(value)


def pack(params) -> np.ndarray:
    """Pack a :class:`slide_sim.core.params.Params` into the array the kernels read."""
    return np.array([_slot_value(SPEC_BY_NAME[n], params[n]) for n in PHYSICS_NAMES])
