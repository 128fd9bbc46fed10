"""The integrator's dense output read as a path: its evaluation and the crossings on it.

A step of DOP853 from ``(t, y)`` of length ``h`` carries Hairer's 7th-order interpolant
(``integrator._dense_prepare`` fills its coefficient rows ``F``); :func:`dense_eval` gives the
state at the fraction ``x`` of the step.  :func:`root_on` locates, between two fractions, where
a function of the state (a *gauge*: :func:`gauge`) crosses a value: the trolley's position, its
velocity, the rider's position and velocity along the line and across it.
"""

import math

from slide_sim.core._jit import njit
from slide_sim.core.dynamics import (
    N_Y,
    P_LP,
    Y_A,
    Y_F,
    Y_OM,
    Y_PH,
    Y_TH,
    Y_U,
    Y_V,
    Y_Y,
    body_velocity3,
    hanger,
)

# What a gauge measures (the function whose crossing root_on finds); G_STATE + i: the state's
# component i.
G_A, G_U, G_RIDER_X, G_RIDER_VX, G_RIDER_VZ, G_RIDER_VY = range(6)
G_STATE = 100


@njit
def dense_eval(x, y, F, out):
    """Evaluate the interpolant at x in [0, 1]: y + x(F0 + (1-x)(F1 + x(F2 + ...)))."""
    n = y.shape[0]
    m = F.shape[0]
    for i in range(n):
        acc = 0.0
        for r in range(m - 1, -1, -1):
            acc += F[r, i]
            acc *= x if r % 2 == 0 else 1.0 - x
        out[i] = y[i] + acc


@njit
def rider_position(z, P):
    """Return the rider's centre of mass (x, y, z up), world frame, at the state z."""
    lp = P[P_LP]
    if z.shape[0] > N_Y:
        n = hanger(z[Y_TH], z[Y_PH])
        return z[Y_A] + lp * n[0], z[Y_Y] + lp * n[1], -(z[Y_F] + lp * n[2])
    th = z[Y_TH]
    return z[Y_A] + lp * math.sin(th), 0.0, -(z[Y_F] + lp * math.cos(th))


@njit
def rider_velocity(z, P):
    """Return the rider's centre of mass velocity (x, y, z up), world frame, at the state z."""
    if z.shape[0] > N_Y:
        ub, yb, vb = body_velocity3(z, P)
        return ub, yb, -vb
    lp, th, om = P[P_LP], z[Y_TH], z[Y_OM]
    return z[Y_U] + lp * math.cos(th) * om, 0.0, -(z[Y_V] - lp * math.sin(th) * om)


@njit
def gauge(kind, z, target, P):
    """Return the gauge ``kind`` at the state z less ``target``."""
    if kind >= G_STATE:
        return z[kind - G_STATE] - target
    if kind == G_A:
        return z[Y_A] - target
    if kind == G_U:
        return z[Y_U] - target
    if kind == G_RIDER_X:
        return rider_position(z, P)[0] - target
    vx, vy, vz = rider_velocity(z, P)
    if kind == G_RIDER_VX:
        return vx - target
    if kind == G_RIDER_VZ:
        return vz - target
    return vy - target


@njit
def root_on(y, F, kind, target, P, xa, xb, out):
    """Return the fraction in [xa, xb] of the step at which the gauge crosses ``target``.

    The gauge is on one side at xa and on the other (or at it) at xb; Illinois regula falsi
    to 1e-13 of the step.  ``out`` holds the state there.
    """
    dense_eval(xa, y, F, out)
    lo, g_lo = xa, gauge(kind, out, target, P)
    dense_eval(xb, y, F, out)
    hi, g_hi = xb, gauge(kind, out, target, P)
    if g_lo == 0.0:
        dense_eval(xa, y, F, out)
        return xa
    x = hi
    side = 0
    for _ in range(100):
        if g_hi == g_lo or hi - lo < 1e-13:
            break
        x = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        dense_eval(x, y, F, out)
        g = gauge(kind, out, target, P)
        if g == 0.0:
            return x
        if (g < 0.0) == (g_lo < 0.0):
            lo, g_lo = x, g
            if side == -1:
                g_hi *= 0.5
            side = -1
        else:
            hi, g_hi = x, g
            if side == 1:
                g_lo *= 0.5
            side = 1
    dense_eval(x, y, F, out)
    return x
