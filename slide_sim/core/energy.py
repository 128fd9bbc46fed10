"""The core's energy and dissipated power evaluated on states given by name (e.g. recorded).

Analysis of a recorded run asks the same equations the integrator used, without knowing the
kernel's array layout: this module is the one place that packs named values into it.
"""

import math

import numpy as np

from slide_sim.core import dynamics as dyn


def energy_and_power(params, t, a, f, theta, u, v, omega, brake_force, lateral=None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Return E (J) and the dissipated power (W) at each sample of the named arrays.

    ``brake_force`` is the force the actuator applied (NaN counts as 0); the others are the
    state in paper coordinates (:mod:`slide_sim.core.state`).  ``lateral`` is ``(y, phi,
    y', phi')`` of the 3D model, or None for the planar one; with it the power
    includes the wind's work at each sample's time (the wind is seeded, so it repeats).
    """
    P = dyn.pack(params)
    three_d = lateral is not None
    y = np.zeros(dyn.N_Y3 if three_d else dyn.N_Y)
    dy = np.empty_like(y)
    U = np.zeros(dyn.N_U)
    energy_of, rhs = (dyn.energy3, dyn.rhs3) if three_d else (dyn.energy, dyn.rhs)
    n = len(t)
    energy = np.empty(n)
    power = np.empty(n)
    for i in range(n):
        y[dyn.Y_A], y[dyn.Y_F], y[dyn.Y_TH] = a[i], f[i], theta[i]
        y[dyn.Y_U], y[dyn.Y_V], y[dyn.Y_OM] = u[i], v[i], omega[i]
        if three_d:
            y[dyn.Y_Y], y[dyn.Y_PH], y[dyn.Y_UY], y[dyn.Y_OPH] = (c[i] for c in lateral)
        U[dyn.U_F0] = U[dyn.U_CMD] = 0.0 if math.isnan(brake_force[i]) else brake_force[i]
        energy[i] = energy_of(y, P)
        rhs(t[i], y, P, U, dy)
        power[i] = dy[dyn.Y_WORK]
    return energy, power
