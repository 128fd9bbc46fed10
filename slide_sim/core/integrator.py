"""Adaptive DOP853 (Dormand-Prince 8(5,3)) over ``dynamics.rhs``, compiled with numba.

One call of :func:`advance` integrates from ``t`` to ``t_end`` under a brake input held over
the interval (zero-order hold), with error control as in Hairer, Norsett & Wanner, *Solving
ODEs I*, section II.10: the 5th- and 3rd-order error estimates are blended, and the step is
scaled by ``0.9 * err**(-1/8)`` within [0.2, 10].  The Butcher tableau is the published one,
read from scipy.  Every accepted step builds the method's dense output (Hairer's 7th-order
interpolant, ``contd8``: three more stages per step) and hands it to the read-outs
(:mod:`slide_sim.core.extremes`), which fold the continuous ride from it and keep the last
steps' interpolants (a peak between two steps is located in both, the onset rate reads 10 ms
back).  It locates
the arrival at the lower support (``a = span``) to the integrator's accuracy by regula falsi
on the step length, and a device's engagement in the dense output.
"""

import importlib.util
import math
import os

import numpy as np

from slide_sim.core import extremes as xt
from slide_sim.core._jit import njit
from slide_sim.core.catenary import N_WARM
from slide_sim.core.dense import dense_eval
from slide_sim.core.devices import N_DEV, P_ENG, device_starts
from slide_sim.core.dynamics import (
    N_Y,
    P_H,
    P_LEN,
    P_MU,
    P_SPAN,
    P_WARM,
    U_CMD,
    U_F0,
    U_T0,
    Y_A,
    Y_F,
    Y_U,
    Y_V,
    Y_Y,
    brake_force,
    rhs,
)
from slide_sim.core.extremes import X_DEV, XD, XD_N, X


def _dop853_tables():
    """Return scipy's DOP853 tables (Hairer's coefficients), without importing scipy.integrate.

    The module of tables is plain numpy; ``import scipy.integrate`` would also load
    scipy.optimize and more (0.5 s of every command's and node's start-up here).
    """
    scipy_spec = importlib.util.find_spec('scipy')
    path = os.path.join(os.path.dirname(scipy_spec.origin), 'integrate', '_ivp',
                        'dop853_coefficients.py')
    spec = importlib.util.spec_from_file_location('_slide_sim_dop853_coefficients', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


_dop = _dop853_tables()

N_STAGES = _dop.N_STAGES
N_STAGES_EXTENDED = _dop.N_STAGES_EXTENDED
N_DENSE = _dop.INTERPOLATOR_POWER
_A = np.ascontiguousarray(_dop.A[:N_STAGES, :N_STAGES])
_A_EXTRA = np.ascontiguousarray(_dop.A[N_STAGES + 1:])
_C_EXTRA = np.ascontiguousarray(_dop.C[N_STAGES + 1:])
_D = np.ascontiguousarray(_dop.D)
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


# Rows of the work array after the stages: the states a call of advance() works with, then
# the dense output's interpolant (N_DENSE rows), four rows of scratch for the read-outs, and
# the ring of the last steps' interpolants and starts that the read-outs keep
# (extremes.push_step: N_RING steps of N_DENSE + 1 rows).
R_Y_NEW, R_DY, R_Y_ARR, R_YS, R_Y0 = range(N_STAGES_EXTENDED, N_STAGES_EXTENDED + 5)
R_F = R_Y0 + 1
R_S = R_F + N_DENSE
R_WARM = R_S + 4  # the cable's warm start after the step's end (its first N_WARM entries)
R_RING = R_WARM + 1
N_WORK_ROWS = R_RING + xt.N_RING * (N_DENSE + 1)


def work_array(n: int = N_Y) -> np.ndarray:
    """Scratch space for an ``n``-state model, reused so that a tick allocates almost nothing.

    Rows 0..N_STAGES are the step's stages (row N_STAGES: f at the new state), the next three
    the dense output's extra stages; then the rows ``R_Y_NEW`` .. ``R_Y0``, the interpolant
    from ``R_F``, the previous step's from ``R_PF`` with its start ``R_PY0``, and the
    read-outs' scratch from ``R_S`` (bench/ticks.py measures a tick).  What is left: the device
    starts (N_DEV numbers) at each call, and the scratch of the arrival's location, once a
    ride.
    """
    return np.zeros((N_WORK_ROWS, n))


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
    """Hairer's blended 5th/3rd-order error estimate, RMS-scaled by atol + rtol*|y|.

    The mean is over the planar model's N_Y components even when the lateral ones follow
    (their squared errors add in): lateral degrees of freedom at rest then change nothing, so
    a 3D run without anything across the line steps as the planar one does.
    """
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
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * N_Y)


@njit
def _dense_prepare(t, y, y_new, h, P, U, K, F, tmp):
    """Fill F (N_DENSE x n) with the step's interpolant from (t, y) to (t + h, y_new).

    Hairer, Norsett & Wanner, *Solving ODEs I*, II.6 and the ``contd8`` of their DOP853 code:
    three more stages (rows N_STAGES + 1.. of K), then seven coefficient vectors of the
    polynomial in x = (t' - t) / h evaluated by :func:`_dense_eval`.
    """
    n = y.shape[0]
    for e in range(N_STAGES_EXTENDED - N_STAGES - 1):
        s = N_STAGES + 1 + e
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _A_EXTRA[e, j] * K[j, i]
            tmp[i] = y[i] + h * acc
        rhs(t + _C_EXTRA[e] * h, tmp, P, U, K[s])
    for i in range(n):
        d = y_new[i] - y[i]
        F[0, i] = d
        F[1, i] = h * K[0, i] - d
        F[2, i] = 2.0 * d - h * (K[N_STAGES, i] + K[0, i])
        for r in range(N_DENSE - 3):
            acc = 0.0
            for j in range(N_STAGES_EXTENDED):
                acc += _D[r, j] * K[j, i]
            F[3 + r, i] = h * acc


_dense_eval = dense_eval


@njit
def _stretch(z, P):
    """Return the massless cable's elongation ``L1 + L2 - L`` at the state z (< 0: slack)."""
    a, f = z[Y_A], z[Y_F]
    yl = z[Y_Y] if z.shape[0] > N_Y else 0.0
    d2a, d2f = P[P_SPAN] - a, P[P_H] - f
    return (math.sqrt(a * a + yl * yl + f * f) + math.sqrt(d2a * d2a + yl * yl + d2f * d2f)
            - P[P_LEN])


@njit
def _gauge(z, index, target, P):
    """Return what a crossing is found on: ``z[index] - target``, or the cable's elongation.

    ``index`` < 0 asks for the elongation (:func:`_stretch`).
    """
    if index < 0:
        return _stretch(z, P)
    return z[index] - target


@njit
def _dense_root(y, F, index, target, P, out):
    """Return the x in [0, 1] at which :func:`_gauge` of the interpolant crosses 0.

    It is on one side at x = 0 and on the other (or at 0) at x = 1; Illinois regula falsi,
    to 1e-14 of the step.  ``out`` holds the state there.
    """
    _dense_eval(1.0, y, F, out)
    lo, g_lo = 0.0, _gauge(y, index, target, P)
    hi, g_hi = 1.0, _gauge(out, index, target, P)
    x = hi
    side = 0
    for _ in range(100):
        if g_hi == g_lo or hi - lo < 1e-14:
            break
        x = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        _dense_eval(x, y, F, out)
        g = _gauge(out, index, target, P)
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
    _dense_eval(x, y, F, out)
    return x


@njit
def _switch_cut(t, y, y_new, h, P, U, K, F, tmp, out, starts):
    """Return where in the step (t, y) -> y_new of length h the force first switches.

    A switch is the trolley crossing a device's engagement (its start, or the end of its ramp
    over ``devices.engagement_distance``) or a massless cable going slack or taut.

    Returns the fraction x of the step (1.0: no switch inside it) and whether it built the
    step's dense output in F (so the caller need not build it again).  The force is only C1 (a
    device) or C0 (the cable) there, which an error estimate made for a smooth right-hand
    side can miss in a long step (the rebound through a preloaded device drifted the energy
    by 1e-6 in one call): the step is cut at the switch, so each step sees one side.
    """
    a0, a1 = y[Y_A], y_new[Y_A]
    lo, hi = min(a0, a1), max(a0, a1)
    eng = P[P_ENG]
    x_cut = 1.0
    dense = False
    for d in range(N_DEV):
        for q in (starts[d], starts[d] + eng):
            if lo < q < hi:
                if not dense:
                    _dense_prepare(t, y, y_new, h, P, U, K, F, tmp)
                    dense = True
                x_cut = min(x_cut, _dense_root(y, F, Y_A, q, P, out))
    if P[P_MU] == 0.0 and (_stretch(y, P) > 0.0) != (_stretch(y_new, P) > 0.0):
        if not dense:
            _dense_prepare(t, y, y_new, h, P, U, K, F, tmp)
            dense = True
        x_cut = min(x_cut, _dense_root(y, F, -1, 0.0, P, out))
    # Just past the switch, and never a cut of a step already ending at one.
    if x_cut < 1.0 - 1e-6 and x_cut * h > 1e-9 * max(1.0, abs(t)):
        return x_cut * (1.0 + 1e-7), dense
    return 1.0, dense


# Gauss-Legendre nodes and weights on [0, 1], three points (exact for degree 5).
_GL_X = (0.5 - math.sqrt(15.0) / 10.0, 0.5, 0.5 + math.sqrt(15.0) / 10.0)
_GL_W = (5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0)


@njit
def _fold_work(ext, t, y, h, y_new, frac, P, U, K, F, dense, tmp, out, first):
    """Integrate the devices' dissipated power over the first ``frac`` of the step.

    Three-point Gauss-Legendre on the dense output; nothing to do short of the first device
    (``first``: its engagement position).  Returns whether the dense output is built.
    """
    if max(y[Y_A], y_new[Y_A]) <= first:
        return dense
    if not dense:
        _dense_prepare(t, y, y_new, h, P, U, K, F, tmp)
        dense = True
    for i in range(3):
        _dense_eval(_GL_X[i] * frac, y, F, out)
        xt.fold_work(ext, h * frac, _GL_W[i], out[Y_A], out[Y_U], out[Y_V], P)
    return dense


@njit
def _fold_step(ext, t, y, h, y_new, frac, t1, y1, dy1, tension1, warm, P, U, K, F, dense,
               starts, first):
    """Fold the accepted step from (t, y) of length h, up to ``frac`` of it, into the read-outs.

    ``(t1, y1)`` is its last point (the step's end, or the located arrival), ``dy1`` and
    ``tension1`` the right-hand side there and ``warm`` the cable's warm start after it (NaN:
    not known, the located arrival).  The dense output
    is built if it is not yet; the devices' work, the path and the point fold from it
    (:mod:`slide_sim.core.extremes`), which keeps it among the last steps'.
    """
    S = K[R_S:R_S + 4]
    if not dense:
        _dense_prepare(t, y, y_new, h, P, U, K, F, K[R_DY])
    xt.push_step(ext, K[R_RING:], t, h, y, F, U)
    _fold_work(ext, t, y, h, y_new, frac, P, U, K, F, True, K[R_DY], K[R_YS], first)
    xt.fold_path(ext, t, h, y, F, frac, y1, P, S[0])
    xt.fold_point(ext, K[R_RING:], frac, t1, y1, dy1, tension1, warm, P, U, starts, S)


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
    y_new = K[R_Y_NEW]
    dy = K[R_DY]
    y_arr = K[R_Y_ARR]
    ys = K[R_YS]
    F = K[R_F:R_F + N_DENSE]
    starts = np.empty(N_DEV)
    device_starts(P, starts)
    first = starts.min()
    warm = K[R_WARM, :N_WARM]
    span = P[P_SPAN]
    rhs(t, y, P, U, K[0])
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
        warm[:] = P[P_WARM:P_WARM + N_WARM]  # the cable's solution at y_new, for the anchors
        err = _error_norm(K, h_try, y, y_new, rtol, atol)
        if not math.isfinite(err):
            err = 1e10
        if err > 1.0:
            h = h_try * max(0.2, 0.9 * err ** (-1.0 / 8.0))
            rejected = True
            ext[X.rejected_steps] += 1.0
            continue
        cut, dense = _switch_cut(t, y, y_new, h_try, P, U, K, F, dy, ys, starts)
        if cut < 1.0:
            h = h_try * cut  # again, to just past the switch (_switch_cut)
            continue
        factor = 10.0 if err == 0.0 else min(10.0, 0.9 * err ** (-1.0 / 8.0))
        if rejected:
            factor = min(1.0, factor)
        rejected = False
        ext[X.accepted_steps] += 1.0
        t_new = t_end if last else t + h_try
        # A device engaged in this step: its instant and speeds from the dense output.
        for d in range(N_DEV):
            pos = starts[d]
            if (y[Y_A] < pos <= y_new[Y_A] and math.isfinite(pos)
                    and not math.isfinite(ext[X_DEV + XD_N * d + XD.entry_time])):
                if not dense:
                    _dense_prepare(t, y, y_new, h_try, P, U, K, F, dy)
                    dense = True
                x = _dense_root(y, F, Y_A, pos, P, ys)
                xt.fold_engagement(ext, d, t + x * h_try, ys, P)
        if y[Y_A] < span <= y_new[Y_A] and not math.isfinite(ext[X.t_arrival]):
            s = _locate_arrival(t, y, h_try, P, U, K[0], span, y_arr)
            ext[X.t_arrival] = t + s
            xt.fold_arrival(ext, y_arr, P)
            if stop_at_arrival:
                # The ride up to the arrival, the arrival itself its last point.
                _fold_step(ext, t, y, h_try, y_new, s / h_try, t + s, y_arr,
                           np.full(n, math.nan), 0.0, warm, P, U, K, F, dense, starts, first)
                y[:] = y_arr
                return ARRIVED, t + s, h
        _fold_step(ext, t, y, h_try, y_new, 1.0, t_new, y_new, K[N_STAGES], tension, warm, P,
                   U, K, F, dense, starts, first)
        # The cable's warm start back at the step's end: what the read-outs evaluated leaves
        # the integration as it would be without them.
        P[P_WARM:P_WARM + N_WARM] = warm
        if last:
            # Keep the unclipped proposal so that the next call starts from a good step.
            h = max(h, h_try * factor)
        else:
            h = h_try * factor
        t = t_new
        y[:] = y_new
        K[0, :] = K[N_STAGES]
    return OK, t, h


# Layout of the control array of tick(): inputs and outputs of one tick, packed so that the
# call from Python converts few arguments (numba's dispatch costs per argument).
C_T, C_T_END, C_H, C_RTOL, C_ATOL, C_MAX_STEPS, C_STOP, C_CMD, C_TENSION = range(9)
N_C = C_TENSION + 1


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
    y0 = K[R_Y0]
    y0[:] = y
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
