"""Adaptive DOP853 (Dormand-Prince 8(5,3)) over ``dynamics.rhs``, compiled with numba.

One call of :func:`advance` integrates from ``t`` to ``t_end`` under a brake input held over
the interval (zero-order hold), with error control as in Hairer, Norsett & Wanner, *Solving
ODEs I*, section II.10: the 5th- and 3rd-order error estimates are blended, and the step is
scaled by ``0.9 * err**(-1/8)`` within [0.2, 10].  The Butcher tableau is the published one,
read from scipy.  While it integrates, it keeps the run's extremes (``X_*`` below) at every
accepted step and locates the arrival at the lower support (``a = span``) to the integrator's
accuracy, by regula falsi on the step length.
"""

import math

import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _dop

from slide_sim.core._jit import njit
from slide_sim.core.devices import (
    N_DEV,
    P_AR_FAULT,
    P_AR_ON,
    P_AR_POS,
    P_EAD_FAULT,
    P_EAD_ON,
    P_EAD_POS,
    P_ES_CLEAR,
    P_ES_ON,
    P_MB_FAULT,
    P_MB_ON,
    P_MB_START,
    P_SA_FAULT,
    P_SA_ON,
    P_SA_POS,
    R_FA,
    R_FF,
    R_PD,
    R_X,
    device_rows,
    fault,
)
from slide_sim.core.dynamics import (
    N_Y,
    P_G,
    P_H,
    P_LP,
    P_SPAN,
    U_CMD,
    U_F0,
    U_T0,
    Y_A,
    Y_F,
    Y_TH,
    Y_U,
    Y_V,
    Y_W,
    anchor_forces,
    body_acceleration,
    brake_force,
    kinetic_energy,
    rhs,
)
from slide_sim.core.slots import SLOT

_Z = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
ZERO_ROWS = (_Z, _Z, _Z, _Z, _Z)

P_REST = SLOT['devices.rest_speed']
P_LEVEL = SLOT['criteria.acceleration_level_g']

N_STAGES = _dop.N_STAGES
_A = np.ascontiguousarray(_dop.A[:N_STAGES, :N_STAGES])
_B = np.ascontiguousarray(_dop.B)
_C = np.ascontiguousarray(_dop.C[:N_STAGES])
_E3 = np.ascontiguousarray(_dop.E3)
_E5 = np.ascontiguousarray(_dop.E5)

# Status codes returned by advance().
OK, ARRIVED, STEP_TOO_SMALL, TOO_MANY_STEPS, NOT_FINITE = range(5)
STATUS_TEXT = {
    OK: 'ok',
    ARRIVED: 'stopped at arrival',
    STEP_TOO_SMALL: 'the step size fell below the smallest representable increment of t',
    TOO_MANY_STEPS: 'the step limit for one call was reached',
    NOT_FINITE: 'the state became non-finite (NaN or infinity)',
}

# Indices into the extremes array kept by advance().
(X_SPEED, X_BODY_SPEED, X_TENSION, X_F, X_TH_MIN, X_TH_MAX, X_DECEL, X_T_ARR, X_V_ARR,
 X_SAG, X_KE, X_ACC_STEPS, X_REJ_STEPS) = range(13)
# The end of the line (issue 12), kept by update_device_extremes(): per device (block of
# XD_N from X_DEV + XD_N * device) the time and speed at engagement, the largest stroke and
# force, and its dissipated work (trapezoid over accepted steps); then the run's furthest
# point and the least position since (rollback), the last time the trolley moved, the rider's
# acceleration peak (magnitude in g and its world x/z components in g), the time above
# criteria.acceleration_level_g, the peak onset rate (g/s, the change of the rider's
# acceleration over an accepted step), the previous step's rider acceleration and time, the
# peak |x| and |z| anchor force components at A and B, and the previous dissipated power.
XD_T_ARR, XD_V_ARR, XD_STROKE, XD_FORCE, XD_WORK = range(5)
XD_N = 5
X_DEV = 13
(X_A_MAX, X_A_MIN_AFTER, X_T_MOVING, X_ACC, X_ACC_X, X_ACC_Z, X_T_ABOVE, X_JERK, X_PREV_AX,
 X_PREV_AZ, X_PREV_T, X_AX, X_AZ, X_BX, X_BZ) = range(X_DEV + XD_N * N_DEV,
                                                       X_DEV + XD_N * N_DEV + 15)
X_PREV_PD = X_BZ + 1
N_X = X_PREV_PD + N_DEV


def new_extremes() -> np.ndarray:
    """Return an extremes array that has seen no state yet."""
    ext = np.full(N_X, -np.inf)
    ext[X_TH_MIN] = np.inf
    ext[X_T_ARR] = np.nan
    ext[X_V_ARR] = np.nan
    ext[X_ACC_STEPS] = 0.0
    ext[X_REJ_STEPS] = 0.0
    for d in range(N_DEV):
        base = X_DEV + XD_N * d
        ext[base + XD_T_ARR] = np.nan
        ext[base + XD_V_ARR] = np.nan
        ext[base + XD_STROKE] = 0.0
        ext[base + XD_FORCE] = 0.0
        ext[base + XD_WORK] = 0.0
    ext[X_A_MIN_AFTER] = np.inf
    ext[X_T_MOVING] = 0.0
    ext[X_ACC] = 0.0
    ext[X_ACC_X] = 0.0
    ext[X_ACC_Z] = 0.0
    ext[X_T_ABOVE] = 0.0
    ext[X_JERK] = 0.0
    ext[X_PREV_AX] = np.nan
    ext[X_PREV_AZ] = np.nan
    ext[X_PREV_T] = np.nan
    ext[X_AX:X_BZ + 1] = 0.0
    ext[X_PREV_PD:] = np.nan
    return ext


def work_array() -> np.ndarray:
    """Scratch space for the stages, reused across calls so that a step allocates nothing."""
    return np.zeros((N_STAGES + 1, N_Y))


@njit
def update_extremes(ext, y, dy, tension, P):
    """Fold the state ``y`` (with derivative ``dy`` and tension) into the extremes."""
    u, v = y[Y_U], y[Y_V]
    speed = math.sqrt(u * u + v * v)
    lp, th, om = P[P_LP], y[Y_TH], y[Y_W]
    ub = u + lp * math.cos(th) * om
    vb = v - lp * math.sin(th) * om
    ext[X_SPEED] = max(ext[X_SPEED], speed)
    ext[X_BODY_SPEED] = max(ext[X_BODY_SPEED], math.sqrt(ub * ub + vb * vb))
    ext[X_TENSION] = max(ext[X_TENSION], tension)
    ext[X_F] = max(ext[X_F], y[Y_F])
    ext[X_TH_MIN] = min(ext[X_TH_MIN], th)
    ext[X_TH_MAX] = max(ext[X_TH_MAX], th)
    if speed > 1e-9:
        ext[X_DECEL] = max(ext[X_DECEL], -(u * dy[Y_U] + v * dy[Y_V]) / speed / P[P_G])
    ext[X_SAG] = max(ext[X_SAG], y[Y_F] - y[Y_A] * P[P_H] / P[P_SPAN])
    ext[X_KE] = max(ext[X_KE], kinetic_energy(y, P))


@njit
def update_device_extremes(ext, t0, y0, t, y, dy, P, starts):
    """Fold the accepted step from (t0, y0) to (t, y) into the end-of-line read-outs.

    ``dy`` is the derivative at ``y``; ``starts`` the devices' engagement positions
    (:func:`device_starts`).
    An engagement between the two states is timed, and its speed taken, by linear
    interpolation within the step (the step is small against the devices' travel).
    """
    a0, a = y0[Y_A], y[Y_A]
    u, v = y[Y_U], y[Y_V]
    speed = math.sqrt(u * u + v * v)
    speed0 = math.sqrt(y0[Y_U] ** 2 + y0[Y_V] ** 2)
    h = t - t0
    g = P[P_G]
    first = starts[0]
    for d in range(1, N_DEV):
        first = min(first, starts[d])
    # Short of the first device every reading is zero: most of a ride costs nothing here.
    reached = a > first
    rows = device_rows(a, u, v, P) if reached else ZERO_ROWS
    for d in range(N_DEV if reached else 0):
        base = X_DEV + XD_N * d
        pos = starts[d]
        if a0 < pos <= a and not math.isfinite(ext[base + XD_T_ARR]) and math.isfinite(pos):
            s = (pos - a0) / (a - a0)
            ext[base + XD_T_ARR] = t0 + s * h
            ext[base + XD_V_ARR] = speed0 + s * (speed - speed0)
        ext[base + XD_STROKE] = max(ext[base + XD_STROKE], rows[d][R_X])
        ext[base + XD_FORCE] = max(ext[base + XD_FORCE], math.hypot(rows[d][R_FA], rows[d][R_FF]))
        pd_prev = ext[X_PREV_PD + d]
        if math.isfinite(pd_prev):
            ext[base + XD_WORK] += 0.5 * h * (pd_prev + rows[d][R_PD])
        ext[X_PREV_PD + d] = rows[d][R_PD]
    if not reached:
        ext[X_PREV_PD:X_PREV_PD + N_DEV] = 0.0
    if a > ext[X_A_MAX]:
        ext[X_A_MAX] = a
        ext[X_A_MIN_AFTER] = a
    else:
        ext[X_A_MIN_AFTER] = min(ext[X_A_MIN_AFTER], a)
    if speed > P[P_REST]:
        ext[X_T_MOVING] = t
    ax, az = body_acceleration(y, dy, P)
    acc = math.sqrt(ax * ax + az * az) / g
    if acc > ext[X_ACC]:
        ext[X_ACC] = acc
        ext[X_ACC_X] = ax / g
        ext[X_ACC_Z] = az / g
    if acc > P[P_LEVEL]:
        ext[X_T_ABOVE] += h
    if math.isfinite(ext[X_PREV_T]) and t > ext[X_PREV_T]:
        jerk = math.hypot(ax - ext[X_PREV_AX], az - ext[X_PREV_AZ]) / g / (t - ext[X_PREV_T])
        ext[X_JERK] = max(ext[X_JERK], jerk)
    ext[X_PREV_AX] = ax
    ext[X_PREV_AZ] = az
    ext[X_PREV_T] = t
    fax, faz, fbx, fbz = anchor_forces(a, y[Y_F], P)
    ext[X_AX] = max(ext[X_AX], abs(fax))
    ext[X_AZ] = max(ext[X_AZ], abs(faz))
    ext[X_BX] = max(ext[X_BX], abs(fbx))
    ext[X_BZ] = max(ext[X_BZ], abs(fbz))


@njit
def _start(P, on, pos, i_fault):
    """Engagement position of one device (inf when off or absent), m."""
    if P[on] == 0.0:
        return math.inf
    present, _, shift = fault(P, i_fault)
    return P[pos] + shift if present else math.inf


@njit
def device_starts(P):
    """Engagement position of each device along a (inf when off or absent), m, as a tuple.

    A tuple, not an array, so that a tick allocates nothing for it.
    """
    end = P[P_SPAN] - P[P_ES_CLEAR] if P[P_ES_ON] != 0.0 else math.inf
    return (_start(P, P_MB_ON, P_MB_START, P_MB_FAULT), _start(P, P_AR_ON, P_AR_POS, P_AR_FAULT),
            _start(P, P_SA_ON, P_SA_POS, P_SA_FAULT), _start(P, P_EAD_ON, P_EAD_POS, P_EAD_FAULT),
            end)


@njit
def _stages(t, y, h, P, U, K, y_new, dy):
    """One DOP853 step from (t, y) with K[0] = f(t, y); fills K, y_new; returns the tension."""
    n = y.shape[0]
    for s in range(1, N_STAGES):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * K[j, i]
            dy[i] = y[i] + h * acc
        rhs(t + _C[s] * h, dy, P, U, K[s])
    for i in range(n):
        acc = 0.0
        for j in range(N_STAGES):
            acc += _B[j] * K[j, i]
        y_new[i] = y[i] + h * acc
    return rhs(t + h, y_new, P, U, K[N_STAGES])


@njit
def _error_norm(K, h, y, y_new, rtol, atol):
    """Hairer's blended 5th/3rd-order error estimate, RMS-scaled by atol + rtol*|y|."""
    n = y.shape[0]
    e5 = 0.0
    e3 = 0.0
    for i in range(n):
        sc = atol + rtol * max(abs(y[i]), abs(y_new[i]))
        a5 = 0.0
        a3 = 0.0
        for j in range(N_STAGES + 1):
            a5 += _E5[j] * K[j, i]
            a3 += _E3[j] * K[j, i]
        e5 += (a5 / sc) ** 2
        e3 += (a3 / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * n)


@njit
def _locate_arrival(t, y, h, P, U, K0, span, y_arr):
    """Step length in (0, h] at which a(t + s) = span, from (t, y); state there in y_arr."""
    n = y.shape[0]
    K = np.empty((N_STAGES + 1, n))
    dy = np.empty(n)
    lo, g_lo = 0.0, y[Y_A] - span
    hi = h
    K[0, :] = K0
    _stages(t, y, hi, P, U, K, y_arr, dy)
    g_hi = y_arr[Y_A] - span
    side = 0
    s = hi
    for _ in range(60):
        if g_hi == g_lo:
            break
        s = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        K[0, :] = K0
        _stages(t, y, s, P, U, K, y_arr, dy)
        g = y_arr[Y_A] - span
        if abs(g) < 1e-12 * max(1.0, span) or hi - lo < 1e-15 * max(1.0, abs(t)):
            break
        if g < 0.0:
            lo, g_lo = s, g
            if side == -1:
                g_hi *= 0.5  # Illinois modification: keeps regula falsi from stalling
            side = -1
        else:
            hi, g_hi = s, g
            if side == 1:
                g_lo *= 0.5
            side = 1
    return s


@njit
def advance(y, t, t_end, h, P, U, rtol, atol, max_steps, K, ext, stop_at_arrival):
    """Integrate ``y`` in place from ``t`` to ``t_end``; return ``(status, t, h_next)``.

    ``h`` is the step size to try first (the previous call's ``h_next``).  On ``ARRIVED``
    (only with ``stop_at_arrival``) ``t`` and ``y`` are at the arrival.  On an error status
    ``y`` holds the last accepted state and ``t`` its time.
    """
    n = y.shape[0]
    y_new = np.empty(n)
    dy = np.empty(n)
    y_arr = np.empty(n)
    starts = device_starts(P)
    span = P[P_SPAN]
    tension = rhs(t, y, P, U, K[0])
    for i in range(n):
        if not math.isfinite(y[i]) or not math.isfinite(K[0, i]):
            return NOT_FINITE, t, h
    if not h > 0.0:
        h = min(1e-3, t_end - t)
    rejected = False
    steps = 0
    while t < t_end:
        if steps >= max_steps:
            return TOO_MANY_STEPS, t, h
        steps += 1
        h_try = min(h, t_end - t)
        last = h_try == t_end - t
        if h_try < 1e-14 * max(1.0, abs(t)):
            status = STEP_TOO_SMALL
            for i in range(n):
                if not math.isfinite(y_new[i]):
                    status = NOT_FINITE
            return status, t, h
        tension = _stages(t, y, h_try, P, U, K, y_new, dy)
        err = _error_norm(K, h_try, y, y_new, rtol, atol)
        if not math.isfinite(err):
            err = 1e10
        if err > 1.0:
            h = h_try * max(0.2, 0.9 * err ** (-1.0 / 8.0))
            rejected = True
            ext[X_REJ_STEPS] += 1.0
            continue
        factor = 10.0 if err == 0.0 else min(10.0, 0.9 * err ** (-1.0 / 8.0))
        if rejected:
            factor = min(1.0, factor)
        rejected = False
        ext[X_ACC_STEPS] += 1.0
        if y[Y_A] < span <= y_new[Y_A] and not math.isfinite(ext[X_T_ARR]):
            s = _locate_arrival(t, y, h_try, P, U, K[0], span, y_arr)
            ext[X_T_ARR] = t + s
            ext[X_V_ARR] = math.sqrt(y_arr[Y_U] ** 2 + y_arr[Y_V] ** 2)
            if stop_at_arrival:
                tension = rhs(t + s, y_arr, P, U, dy)
                update_extremes(ext, y_arr, dy, tension, P)
                update_device_extremes(ext, t, y, t + s, y_arr, dy, P, starts)
                y[:] = y_arr
                return ARRIVED, t + s, h
        t_old = t
        if last:
            t = t_end
            # Keep the unclipped proposal so that the next call starts from a good step.
            h = max(h, h_try * factor)
        else:
            t += h_try
            h = h_try * factor
        update_device_extremes(ext, t_old, y, t, y_new, K[N_STAGES], P, starts)
        y[:] = y_new
        K[0, :] = K[N_STAGES]
        update_extremes(ext, y, K[0], tension, P)
    return OK, t, h


# Layout of the control array of tick(): inputs and outputs of one tick, packed so that the
# call from Python converts few arguments (numba's dispatch costs per argument).
C_T, C_T_END, C_H, C_RTOL, C_ATOL, C_MAX_STEPS, C_STOP, C_CMD, C_TENSION = range(9)
N_C = 9


@njit
def tick(y, P, U, ctl, K, ext, dy):
    """Advance from ctl[C_T] to ctl[C_T_END] under the brake command ctl[C_CMD]; return status.

    The brake actuator starts from its force U[U_F0] and lags toward the command (held over
    the tick).  On success ``ctl[C_T]``, ``ctl[C_H]``, ``ctl[C_TENSION]``, ``dy`` (the
    derivative at the new state) and ``U[U_F0]`` (the force now) are updated.  On failure
    ``y`` and ``ctl`` are left as they were at the start of the tick.
    """
    t = ctl[C_T]
    U[U_CMD] = ctl[C_CMD]
    U[U_T0] = t
    y0 = y.copy()
    status, t_new, h = advance(y, t, ctl[C_T_END], ctl[C_H], P, U, ctl[C_RTOL], ctl[C_ATOL],
                               int(ctl[C_MAX_STEPS]), K, ext, ctl[C_STOP] != 0.0)
    if status != OK and status != ARRIVED:
        y[:] = y0
        ctl[C_T_END] = t_new  # where it failed, for the message
        return status
    ctl[C_T] = t_new
    ctl[C_H] = h
    ctl[C_TENSION] = rhs(t_new, y, P, U, dy)
    U[U_F0] = brake_force(t_new, U)
    U[U_T0] = t_new
    return status
