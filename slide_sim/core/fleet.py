"""Several riders on one line: the equations of motion of N loads and their integrator.

The state of the fleet is the riders' planar states one after the other (``N_Y`` = 7 each,
``dynamics.Y_*`` inside each block, its own dissipated work in its ``Y_WORK``), each rider
with its own packed parameters (a row of ``PP``: its mass, drag area, pendulum, and which
devices catch it) and its own brake input (a row of ``UU``).  The line's array ``LN`` holds
what the riders share: their count and status (waiting on the platform, on the line, off it),
the bumper law, the cable's solution and the scratch of the right-hand side (layout ``L_*``).

The cable (docs/model.md, "Several riders on one line"):

* massless: one elastic string through the loads in order along the line.  The trolleys
  roll on it (frictionless wheels, as a rope over frictionless pulleys), so the tension is
  one value along the whole rope, ``T = EA/L max(sum L_k - L, 0)``, and each load feels
  ``T`` along each of its two segments;
* with weight: the elastic catenary in N + 1 segments (``catenary_n``).

Each rider's resistance, drag, devices and pendulum are today's (the right-hand side of
``dynamics.rhs`` for one rider, given its cable force).  Two trolleys in contact push each
other apart along the line with a Hunt-Crossley bumper ``F = k d (1 + alpha d')`` (never a
pull), ``d`` the overlap of their ``dispatch.bumper_distance``; its spring's energy is in
:func:`energy`, its dissipated power, shared half and half, in the riders' work.

The integrator is ``integrator.advance``'s DOP853 over this right-hand side (the same
tables, error norm, step control and dense output), cutting its steps where a force switches
(a device engaging on any rider, two trolleys touching or parting, a massless rope going
slack).  Each rider's figures fold with ``extremes``: what follows the path (the furthest
position and the rollback, passing a support, the at-rest windows, the clearance envelope)
along each step's dense output, as for one rider; the point figures (the peaks, the time
above the acceleration level, the onset rate) at the common sample times ``k * SAMPLE_DT``,
each sample's state and right-hand side the fleet's (locating a peak between points would
evaluate one rider's right-hand side, which is not that of a rider among several).  The
line's own figures (``LX``: gaps, contacts, the supports with every load) fold at the same
samples.
"""

import math

import numpy as np

from slide_sim.core import catenary as cat
from slide_sim.core import catenary_n as catn
from slide_sim.core import devices as dev
from slide_sim.core import dynamics as dyn
from slide_sim.core import extremes as xt
from slide_sim.core import integrator as itg
from slide_sim.core import wind
from slide_sim.core._jit import njit
from slide_sim.core.dynamics import (
    N_Y,
    P_CDA,
    P_EA,
    P_EPS,
    P_G,
    P_H,
    P_K,
    P_LEN,
    P_LP,
    P_M,
    P_MT,
    P_MU,
    P_RHO,
    P_ROLL,
    P_SPAN,
    P_VISC,
    P_WARM,
    P_WIND_BLOCK,
    Y_A,
    Y_F,
    Y_OM,
    Y_TH,
    Y_U,
    Y_V,
    Y_WORK,
)
from slide_sim.core.integrator import (
    _A,
    _A_EXTRA,
    _B,
    _C,
    _C_EXTRA,
    _D,
    _E3,
    _E5,
    N_DENSE,
    N_STAGES,
    N_STAGES_EXTENDED,
    NOT_FINITE,
    OK,
    STEP_TOO_SMALL,
    TOO_MANY_STEPS,
)

N_MAX = 20
# The grid of the riders' point figures and the line's figures, s: one sample per onset
# window (100 Hz), so that each sample's onset window begins at the sample before.
SAMPLE_DT = xt.ONSET_WINDOW
WAITING, ON, OFF = 0.0, 1.0, 2.0

# The line's array LN.
L_N, L_K, L_ALPHA, L_DIST, L_AX, L_AZ, L_BX, L_BZ, L_TMAX, L_M, L_WM = range(11)
L_ST = 16                       # each rider's status (WAITING, ON, OFF)
L_TEN = L_ST + N_MAX            # the tension at each rider's trolley, N
L_FA = L_TEN + N_MAX            # the cable's force on each rider's trolley (a, f down)
L_FF = L_FA + N_MAX
L_CA = L_FF + N_MAX             # the contacts' force on each trolley along a, N
L_CP = L_CA + N_MAX             # the contacts' dissipated power given to each rider, W
L_ORD = L_CP + N_MAX            # the riders on the line, in order along a
L_XS = L_ORD + N_MAX            # their (a, f), in that order (the cable's points)
L_FS = L_XS + N_MAX
L_WARM = L_FS + N_MAX           # the heavy cable's solution (catenary_n's warm start)
L_SCRATCH = L_WARM + catn.warm_size(N_MAX)   # catenary_n's scratch
L_WARM1 = L_SCRATCH + catn.scratch_size(N_MAX)  # one load: catenary.solve's warm start
N_L = L_WARM1 + cat.N_WARM

# The line's figures LX: the closest approach, the supports' peaks with every load, and
# each contact (up to LX_CONTACTS, in order).
(X_GAP_MIN, X_GAP_T, X_GAP_A, X_GAP_I, X_GAP_J, X_ANCHOR_A, X_ANCHOR_B, X_ANCHOR_AX,
 X_ANCHOR_AZ, X_ANCHOR_BX, X_ANCHOR_BZ, X_TENSION, X_N_CONTACTS, X_ACCEPTED,
 X_REJECTED, X_SAMPLE_K) = range(16)
X_ZONE = 16                     # when each rider first reached landing.start (NaN: not yet)
# Per rider until it first touches another: how far it got, and when and from where it
# turned back short of the landing zone (rolled back more than the at-rest band): stranded.
X_FREE_AMAX = X_ZONE + N_MAX
X_BACK_T = X_FREE_AMAX + N_MAX
X_BACK_A = X_BACK_T + N_MAX
X_TOUCHED = X_BACK_A + N_MAX
X_CONTACTS = X_TOUCHED + N_MAX
CONTACT_N = 5                   # time, position, rider behind, rider ahead, relative speed
LX_CONTACTS = 64
N_LX = X_CONTACTS + CONTACT_N * LX_CONTACTS


def new_line(n: int, k: float, alpha: float, dist: float) -> np.ndarray:
    """Return the line's array for n riders, all waiting, with the bumper law."""
    if not 1 <= n <= N_MAX:
        raise ValueError(f'{n} riders: 1 to {N_MAX} on one line')
    ln = np.zeros(N_L)
    ln[L_N] = n
    ln[L_K] = k
    ln[L_ALPHA] = alpha
    ln[L_DIST] = dist
    ln[L_WM] = -1.0
    return ln


def new_line_figures() -> np.ndarray:
    """Return the line's figures before the first sample."""
    lx = np.zeros(N_LX)
    lx[X_GAP_MIN] = math.inf
    for i in (X_GAP_T, X_GAP_A, X_GAP_I, X_GAP_J):
        lx[i] = math.nan
    lx[X_ZONE:X_ZONE + N_MAX] = math.nan
    lx[X_FREE_AMAX:X_FREE_AMAX + N_MAX] = -math.inf
    lx[X_BACK_T:X_BACK_T + N_MAX] = math.nan
    lx[X_BACK_A:X_BACK_A + N_MAX] = math.nan
    for i in (X_ANCHOR_A, X_ANCHOR_B, X_ANCHOR_AX, X_ANCHOR_AZ, X_ANCHOR_BX, X_ANCHOR_BZ,
              X_TENSION):
        lx[i] = -math.inf
    return lx


@njit
def _order(Y, LN):
    """Sort the riders on the line by position along a into LN[L_ORD:]; return how many."""
    n = int(LN[L_N])
    m = 0
    for i in range(n):
        if LN[L_ST + i] != ON:
            continue
        a = Y[i * N_Y + Y_A]
        j = m
        while j > 0 and Y[int(LN[L_ORD + j - 1]) * N_Y + Y_A] > a:
            LN[L_ORD + j] = LN[L_ORD + j - 1]
            j -= 1
        LN[L_ORD + j] = i
        m += 1
    LN[L_M] = m
    return m


@njit
def _massless(Y, P, LN, m):
    """Solve the elastic string through the m loads: tension, forces, supports; return T."""
    span, h = P[P_SPAN], P[P_H]
    total = 0.0
    xp, fp = 0.0, 0.0
    for q in range(m + 1):
        if q < m:
            i = int(LN[L_ORD + q])
            xn, fn = Y[i * N_Y + Y_A], Y[i * N_Y + Y_F]
        else:
            xn, fn = span, h
        total += math.hypot(xn - xp, fn - fp)
        xp, fp = xn, fn
    e = total - P[P_LEN]
    tension = P[P_EA] / P[P_LEN] * e if e > 0.0 else 0.0
    xp, fp = 0.0, 0.0
    for q in range(m):
        i = int(LN[L_ORD + q])
        a, f = Y[i * N_Y + Y_A], Y[i * N_Y + Y_F]
        if q + 1 < m:
            j = int(LN[L_ORD + q + 1])
            xn, fn = Y[j * N_Y + Y_A], Y[j * N_Y + Y_F]
        else:
            xn, fn = span, h
        l1 = math.hypot(xp - a, fp - f)
        l2 = math.hypot(xn - a, fn - f)
        inv1 = 1.0 / l1 if l1 > 0.0 else 0.0
        inv2 = 1.0 / l2 if l2 > 0.0 else 0.0
        LN[L_FA + i] = tension * ((xp - a) * inv1 + (xn - a) * inv2)
        LN[L_FF + i] = tension * ((fp - f) * inv1 + (fn - f) * inv2)
        LN[L_TEN + i] = tension
        if q == 0:
            # The cable's pull on A: toward the first load, world frame (z = -f).
            LN[L_AX] = a * inv1 * tension
            LN[L_AZ] = -f * inv1 * tension
        if q == m - 1:
            LN[L_BX] = (a - span) * inv2 * tension
            LN[L_BZ] = -(f - h) * inv2 * tension
        xp, fp = a, f
    if m == 0:
        chord = math.hypot(span, h)
        inv = tension / chord if chord > 0.0 else 0.0
        LN[L_AX], LN[L_AZ] = span * inv, -h * inv
        LN[L_BX], LN[L_BZ] = -span * inv, h * inv
    return tension


@njit
def _heavy(Y, P, LN, m):
    """Solve the catenary through the m loads: forces, tensions, supports; T_max or NaN."""
    if LN[L_WM] != m:  # another number of loads: the last solution is no warm start
        LN[L_WARM + 3 * m + 2] = 0.0
        LN[L_WM] = m
    for q in range(m):
        i = int(LN[L_ORD + q])
        LN[L_XS + q] = Y[i * N_Y + Y_A]
        LN[L_FS + q] = Y[i * N_Y + Y_F]
    w = P[P_MU] * P[P_G]
    L = P[P_LEN]
    if m == 1:
        # One load on the rope: today's one-load solve (catenary.py), the same equations
        # as catenary_n's for m = 1 by a faster block elimination.
        i = int(LN[L_ORD])
        t_max, fa1, ff1 = cat.trolley_force(Y[i * N_Y + Y_A], Y[i * N_Y + Y_F], P[P_SPAN],
                                            P[P_H], L, P[P_EA], w, LN, L_WARM1)
        if not math.isfinite(t_max):
            return math.nan
        o = L_WARM1
        LN[L_FA + i] = fa1
        LN[L_FF + i] = ff1
        LN[L_TEN + i] = math.hypot(LN[o + cat.W_H1], LN[o + cat.W_V1] + w * LN[o + cat.W_S1])
        LN[L_AX], LN[L_AZ] = LN[o + cat.W_H1], LN[o + cat.W_V1]
        LN[L_BX], LN[L_BZ] = LN[o + cat.W_H2], LN[o + cat.W_V2]
        return t_max
    xs = LN[L_XS:L_XS + N_MAX]
    fs = LN[L_FS:L_FS + N_MAX]
    if catn.solve(xs, fs, m, P[P_SPAN], P[P_H], L, P[P_EA], w, LN, L_WARM,
                  LN[L_SCRATCH:]) < 0:
        return math.nan
    fa = LN[L_CA:L_CA + N_MAX]   # scratch, overwritten by the contacts after
    ff = LN[L_CP:L_CP + N_MAX]
    t_max = catn.load_forces(LN, L_WARM, m, L, w, fa, ff)
    ten = LN[L_XS:L_XS + N_MAX]
    for q in range(m):
        i = int(LN[L_ORD + q])
        LN[L_FA + i] = fa[q]
        LN[L_FF + i] = ff[q]
    catn.load_tensions(LN, L_WARM, m, L, w, ten)
    for q in range(m):
        LN[L_TEN + int(LN[L_ORD + q])] = ten[q]
    ax, az, bx, bz = catn.support_forces(LN, L_WARM, m, L, w)
    LN[L_AX], LN[L_AZ], LN[L_BX], LN[L_BZ] = ax, az, bx, bz
    return t_max


@njit
def _contacts(Y, LN, m):
    """Fill the bumpers' forces along a and their dissipated power (half to each rider)."""
    n = int(LN[L_N])
    for i in range(n):
        LN[L_CA + i] = 0.0
        LN[L_CP + i] = 0.0
    k, alpha, dist = LN[L_K], LN[L_ALPHA], LN[L_DIST]
    for q in range(m - 1):
        j = int(LN[L_ORD + q])
        i = int(LN[L_ORD + q + 1])
        d = dist - (Y[i * N_Y + Y_A] - Y[j * N_Y + Y_A])
        if d <= 0.0:
            continue
        dd = Y[j * N_Y + Y_U] - Y[i * N_Y + Y_U]
        force = k * d * (1.0 + alpha * dd)
        if force < 0.0:
            force = 0.0  # a bumper never pulls
        pd = (force - k * d) * dd
        LN[L_CA + i] += force
        LN[L_CA + j] -= force
        LN[L_CP + i] += 0.5 * pd
        LN[L_CP + j] += 0.5 * pd


@njit
def _rider(t, Y, o, P, U, fa, ff, ca, cp, dY):
    """One rider's derivative into dY[o:o + N_Y], given its cable and contact forces.

    ``dynamics.rhs`` of the planar model with the cable's force (fa, ff) given and the
    contacts' force ca along a (its dissipated share cp in the work).
    """
    a, th = Y[o + Y_A], Y[o + Y_TH]
    u, v, om = Y[o + Y_U], Y[o + Y_V], Y[o + Y_OM]
    m, lp, k, mt, g = P[P_M], P[P_LP], P[P_K], P[P_MT], P[P_G]
    mtot = m + mt
    eps = P[P_EPS]
    coulomb = dyn.brake_force(t, U) + P[P_ROLL] * math.sqrt(fa * fa + ff * ff)
    denom = math.sqrt(u * u + v * v + eps * eps)
    c_lin = (coulomb / denom if denom > 0.0 else 0.0) + P[P_VISC]
    ra = -c_lin * u
    rf = -c_lin * v
    s = math.sin(th)
    c = math.cos(th)
    ub = u + lp * c * om
    vb = v - lp * s * om
    wind_a, _, wind_f = wind.wind_at(t, P, P_WIND_BLOCK)
    wa = ub - wind_a
    wf = vb - wind_f
    speed_rel = math.sqrt(wa * wa + wf * wf)
    half_rho_cda = 0.5 * P[P_RHO] * P[P_CDA]
    ga = -half_rho_cda * speed_rel * wa
    gf = -half_rho_cda * speed_rel * wf
    da, df, dpow = dev.device_totals(a, u, v, P)
    q1 = fa + ra + ga + da + ca + m * lp * om * om * s
    q2 = mtot * g + ff + rf + gf + df + m * lp * om * om * c
    if lp > 0.0:
        q3 = -m * g * lp * s + lp * (ga * c - gf * s)
        mc = m * lp * c
        ms = m * lp * s
        det = m * k * k + m * lp * lp * mt / mtot
        thdd = (q3 - (mc * q1 - ms * q2) / mtot) / det if det > 0.0 else math.nan
        add = (q1 - mc * thdd) / mtot
        fdd = (q2 + ms * thdd) / mtot
    else:
        thdd = 0.0
        add = q1 / mtot
        fdd = q2 / mtot
    dY[o + Y_A] = u
    dY[o + Y_F] = v
    dY[o + Y_TH] = om
    dY[o + Y_U] = add
    dY[o + Y_V] = fdd
    dY[o + Y_OM] = thdd
    dY[o + Y_WORK] = dpow + cp - (ra * u + rf * v + ga * ub + gf * vb)


@njit
def rhs(t, Y, PP, UU, LN, dY):
    """Write ``dY/dt`` of the fleet into dY; return the cable's largest tension (NaN: unsolved).

    A rider waiting on the platform or taken off the line does not move (its derivative is
    0) and is not on the cable.
    """
    n = int(LN[L_N])
    m = _order(Y, LN)
    P0 = PP[0]
    if P0[P_MU] > 0.0:
        t_max = _heavy(Y, P0, LN, m)
        if not math.isfinite(t_max):
            for i in range(dY.shape[0]):
                dY[i] = math.nan
            return math.nan
    else:
        t_max = _massless(Y, P0, LN, m)
    _contacts(Y, LN, m)
    for i in range(n):
        o = i * N_Y
        if LN[L_ST + i] != ON:
            for j in range(N_Y):
                dY[o + j] = 0.0
            LN[L_TEN + i] = 0.0
            continue
        _rider(t, Y, o, PP[i], UU[i], LN[L_FA + i], LN[L_FF + i], LN[L_CA + i],
               LN[L_CP + i], dY)
    LN[L_TMAX] = t_max
    return t_max


@njit
def energy(Y, PP, LN):
    """Return the fleet's mechanical energy: riders on the line, cable, bumpers, J.

    On a copy of the heavy cable's solution: reading the energy changes no later step.
    """
    n = int(LN[L_N])
    ln = LN.copy()
    m = _order(Y, ln)
    P0 = PP[0]
    total = 0.0
    for i in range(n):
        if ln[L_ST + i] != ON:
            continue
        y = Y[i * N_Y:(i + 1) * N_Y]
        P = PP[i]
        m_b, lp, mt, g = P[P_M], P[P_LP], P[P_MT], P[P_G]
        f = y[Y_F]
        total += (dyn.kinetic_energy(y, P) - mt * g * f - m_b * g * (f + lp * math.cos(y[Y_TH]))
                  + dev.device_potential(y[Y_A], P))
    if P0[P_MU] > 0.0:
        if not math.isfinite(_heavy(Y, P0, ln, m)):
            return math.nan
        w = P0[P_MU] * P0[P_G]
        if m == 1:
            i = int(ln[L_ORD])
            total += cat.cable_energy(Y[i * N_Y + Y_A], Y[i * N_Y + Y_F], P0[P_SPAN],
                                      P0[P_H], P0[P_LEN], P0[P_EA], w, ln, L_WARM1)
        else:
            total += catn.cable_energy(ln, L_WARM, m, P0[P_LEN], P0[P_EA], w,
                                       ln[L_FS:L_FS + N_MAX])
    else:
        _massless(Y, P0, ln, m)
        e = _stretch(Y, P0, ln, m)
        if e > 0.0:
            total += 0.5 * P0[P_EA] / P0[P_LEN] * e * e
    k, dist = ln[L_K], ln[L_DIST]
    for q in range(m - 1):
        d = dist - (Y[int(ln[L_ORD + q + 1]) * N_Y + Y_A] - Y[int(ln[L_ORD + q]) * N_Y + Y_A])
        if d > 0.0:
            total += 0.5 * k * d * d
    return total


@njit
def _stretch(Y, P, LN, m):
    """Return the massless rope's elongation through the m ordered loads (< 0: slack)."""
    total = 0.0
    xp, fp = 0.0, 0.0
    for q in range(m + 1):
        if q < m:
            i = int(LN[L_ORD + q])
            xn, fn = Y[i * N_Y + Y_A], Y[i * N_Y + Y_F]
        else:
            xn, fn = P[P_SPAN], P[P_H]
        total += math.hypot(xn - xp, fn - fp)
        xp, fp = xn, fn
    return total - P[P_LEN]


# --- the integrator -----------------------------------------------------------------------

@njit
def _stages(t, y, h, PP, UU, LN, K, y_new, tmp):
    n = y.shape[0]
    for s in range(1, N_STAGES):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * K[j, i]
            tmp[i] = y[i] + h * acc
        rhs(t + _C[s] * h, tmp, PP, UU, LN, K[s])
    for i in range(n):
        acc = 0.0
        for j in range(N_STAGES):
            acc += _B[j] * K[j, i]
        y_new[i] = y[i] + h * acc
    return rhs(t + h, y_new, PP, UU, LN, K[N_STAGES])


@njit
def _error_norm(K, h, y, y_new, rtol, atol, n_on):
    """Return the blended error norm, its mean over the states of the riders on the line."""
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
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * N_Y * max(n_on, 1))


@njit
def _dense_prepare(t, y, y_new, h, PP, UU, LN, K, F, tmp):
    n = y.shape[0]
    for e in range(N_STAGES_EXTENDED - N_STAGES - 1):
        s = N_STAGES + 1 + e
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _A_EXTRA[e, j] * K[j, i]
            tmp[i] = y[i] + h * acc
        rhs(t + _C_EXTRA[e] * h, tmp, PP, UU, LN, K[s])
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


# Gauges of a switch (what _dense_root finds the zero of).
G_POSITION, G_GAP, G_STRETCH = 0, 1, 2


@njit
def _gauge(z, kind, i, j, target, PP, LN):
    """Return a switch's gauge at z: a rider's a - target, a pair's gap, the stretch."""
    if kind == G_POSITION:
        return z[i * N_Y + Y_A] - target
    if kind == G_GAP:
        return z[j * N_Y + Y_A] - z[i * N_Y + Y_A] - LN[L_DIST]
    return _stretch(z, PP[0], LN, int(LN[L_M]))


@njit
def _dense_root(y, F, kind, i, j, target, PP, LN, out):
    """Return the x in [0, 1] where the interpolant's gauge crosses 0 (Illinois)."""
    itg._dense_eval(1.0, y, F, out)
    lo, g_lo = 0.0, _gauge(y, kind, i, j, target, PP, LN)
    hi, g_hi = 1.0, _gauge(out, kind, i, j, target, PP, LN)
    x = hi
    side = 0
    for _ in range(100):
        if g_hi == g_lo or hi - lo < 1e-14:
            break
        x = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        itg._dense_eval(x, y, F, out)
        g = _gauge(out, kind, i, j, target, PP, LN)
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
    itg._dense_eval(x, y, F, out)
    return x


@njit
def _switch_cut(t, y, y_new, h, PP, UU, LN, K, F, tmp, out, STARTS):
    """Return where in the step a force first switches, and whether F is built.

    A device engaging on any rider, two trolleys touching or parting, a massless rope going
    slack or taut: as ``integrator._switch_cut``.
    """
    n = int(LN[L_N])
    m = int(LN[L_M])
    x_cut = 1.0
    dense = False
    for r in range(n):
        if LN[L_ST + r] != ON:
            continue
        a0, a1 = y[r * N_Y + Y_A], y_new[r * N_Y + Y_A]
        lo, hi = min(a0, a1), max(a0, a1)
        eng = PP[r][dev.P_ENG]
        for d in range(dev.N_DEV):
            for q in (STARTS[r, d], STARTS[r, d] + eng):
                if lo < q < hi:
                    if not dense:
                        _dense_prepare(t, y, y_new, h, PP, UU, LN, K, F, tmp)
                        dense = True
                    x_cut = min(x_cut, _dense_root(y, F, G_POSITION, r, 0, q, PP, LN, out))
    for q in range(m - 1):
        i = int(LN[L_ORD + q])
        j = int(LN[L_ORD + q + 1])
        g0 = y[j * N_Y + Y_A] - y[i * N_Y + Y_A] - LN[L_DIST]
        g1 = y_new[j * N_Y + Y_A] - y_new[i * N_Y + Y_A] - LN[L_DIST]
        if (g0 > 0.0) != (g1 > 0.0):
            if not dense:
                _dense_prepare(t, y, y_new, h, PP, UU, LN, K, F, tmp)
                dense = True
            x_cut = min(x_cut, _dense_root(y, F, G_GAP, i, j, 0.0, PP, LN, out))
    P0 = PP[0]
    if P0[P_MU] == 0.0 and (_stretch(y, P0, LN, m) > 0.0) != (_stretch(y_new, P0, LN, m) > 0.0):
        if not dense:
            _dense_prepare(t, y, y_new, h, PP, UU, LN, K, F, tmp)
            dense = True
        x_cut = min(x_cut, _dense_root(y, F, G_STRETCH, 0, 0, 0.0, PP, LN, out))
    if x_cut < 1.0 - 1e-6 and x_cut * h > 1e-9 * max(1.0, abs(t)):
        return x_cut * (1.0 + 1e-7), dense
    return 1.0, dense


_GL_X = itg._GL_X
_GL_W = itg._GL_W


@njit
def _set_anchors(PP, LN):
    """Give each rider's warm block the line's support forces (its anchor figures read them)."""
    n = int(LN[L_N])
    for i in range(n):
        P = PP[i]
        P[P_WARM + cat.W_H1] = LN[L_AX]
        P[P_WARM + cat.W_V1] = LN[L_AZ]
        P[P_WARM + cat.W_H2] = LN[L_BX]
        P[P_WARM + cat.W_V2] = LN[L_BZ]
        P[P_WARM + cat.W_OK] = 1.0


@njit
def _fold_line(lx, t, z, LN):
    """Fold the line's figures at a sample: the closest approach, the supports, the tension."""
    m = int(LN[L_M])
    for q in range(m - 1):
        i = int(LN[L_ORD + q])
        j = int(LN[L_ORD + q + 1])
        gap = z[j * N_Y + Y_A] - z[i * N_Y + Y_A] - LN[L_DIST]
        if gap < lx[X_GAP_MIN]:
            lx[X_GAP_MIN] = gap
            lx[X_GAP_T] = t
            lx[X_GAP_A] = z[j * N_Y + Y_A]
            lx[X_GAP_I] = i
            lx[X_GAP_J] = j
    ax, az, bx, bz = LN[L_AX], LN[L_AZ], LN[L_BX], LN[L_BZ]
    lx[X_ANCHOR_A] = max(lx[X_ANCHOR_A], math.hypot(ax, az))
    lx[X_ANCHOR_B] = max(lx[X_ANCHOR_B], math.hypot(bx, bz))
    lx[X_ANCHOR_AX] = max(lx[X_ANCHOR_AX], abs(ax))
    lx[X_ANCHOR_AZ] = max(lx[X_ANCHOR_AZ], abs(az))
    lx[X_ANCHOR_BX] = max(lx[X_ANCHOR_BX], abs(bx))
    lx[X_ANCHOR_BZ] = max(lx[X_ANCHOR_BZ], abs(bz))
    lx[X_TENSION] = max(lx[X_TENSION], LN[L_TMAX])


@njit
def _fold_samples(EXT, lx, t, y, h, t_new, t_upto, PP, UU, LN, K, dense, STARTS, F, ys, dys):
    """Fold every sample time in (t, t_upto] of the step into each rider's and the line's."""
    n = int(LN[L_N])
    P0 = PP[0]
    ts = lx[X_SAMPLE_K] * SAMPLE_DT
    y_new = K[itg.R_Y_NEW]
    while ts <= t_upto:
        if ts == t_new:
            ys[:] = y_new
        else:
            if not dense:
                _dense_prepare(t, y, y_new, h, PP, UU, LN, K, F, dys)
                dense = True
            itg._dense_eval((ts - t) / h, y, F, ys)
        rhs(ts, ys, PP, UU, LN, dys)
        if P0[P_MU] > 0.0:
            _set_anchors(PP, LN)
        _fold_line(lx, ts, ys, LN)
        zone = P0[xt.P_LZ_START]
        for r in range(n):
            if LN[L_ST + r] != ON:
                continue
            a_r = ys[r * N_Y + Y_A]
            if (P0[xt.P_LZ_END] > zone and a_r >= zone
                    and not math.isfinite(lx[X_ZONE + r])):
                lx[X_ZONE + r] = ts
            if lx[X_TOUCHED + r] == 0.0 and not math.isfinite(lx[X_BACK_T + r]):
                lx[X_FREE_AMAX + r] = max(lx[X_FREE_AMAX + r], a_r)
                reach = zone if P0[xt.P_LZ_END] > zone else P0[P_SPAN]
                band = P0[xt.P_REST] * P0[xt.P_HOLD]
                if lx[X_FREE_AMAX + r] < reach and lx[X_FREE_AMAX + r] - a_r > band:
                    lx[X_BACK_T + r] = ts
                    lx[X_BACK_A + r] = lx[X_FREE_AMAX + r]
            o = r * N_Y
            # The cable's largest tension: a rider's max_tension_n and safety factor are
            # the line's while it rides (its trolley's own is readout's O_TENSION).
            _fold_rider_sample(EXT[r], ts, ys[o:o + N_Y], dys[o:o + N_Y], LN[L_TMAX], PP[r],
                               STARTS[r])
        lx[X_SAMPLE_K] += 1.0
        ts = lx[X_SAMPLE_K] * SAMPLE_DT
    return dense


@njit
def _fold_rider_sample(ext, t, y, dy, tension, P, starts):
    """Fold a rider's sample at ``t``: its peaks, the time above the level, the onset rate.

    The sample holds over the interval since the rider's last point (the right end's rule);
    the onset rate is the change of the rider's acceleration since the sample before, one
    onset window back (a window that would begin before the rider's first point has none).
    """
    acc, ax, ay, az = xt.fold_sample_point(ext, y, dy, tension, P, starts)
    dt = t - ext[xt.X.pt_t1]
    if acc > P[xt.P_LEVEL]:
        ext[xt.X.time_above_level] += dt
    if abs(dt - SAMPLE_DT) <= 1e-9 * SAMPLE_DT:
        onset = math.sqrt((ax - ext[xt.X.pt_ax]) ** 2 + (ay - ext[xt.X.pt_ay]) ** 2
                          + (az - ext[xt.X.pt_az]) ** 2) / dt
        ext[xt.X.onset_rate_max] = max(ext[xt.X.onset_rate_max], onset)
    ext[xt.X.pt_t1] = t
    ext[xt.X.pt_ax], ext[xt.X.pt_ay], ext[xt.X.pt_az] = ax, ay, az


@njit
def advance(y, t, t_end, h, PP, UU, LN, rtol, atol, max_steps, K, EXT, lx, STARTS):
    """Integrate the fleet ``y`` in place from t to t_end; return (status, t, h_next)."""
    n = y.shape[0]
    nr = int(LN[L_N])
    y_new = K[itg.R_Y_NEW]
    dy = K[itg.R_DY]
    ys = K[itg.R_YS]
    F = K[itg.R_F:itg.R_F + N_DENSE]
    # One rider's interpolant and a state of it (the path's read-outs take its block).
    F_r = np.empty((N_DENSE, N_Y))
    y_r = np.empty(N_Y)
    rhs(t, y, PP, UU, LN, K[0])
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
        m_on = _order(y, LN)
        _stages(t, y, h_try, PP, UU, LN, K, y_new, dy)
        err = _error_norm(K, h_try, y, y_new, rtol, atol, m_on)
        if not math.isfinite(err):
            err = 1e10
        if err > 1.0:
            h = h_try * max(0.2, 0.9 * err ** (-1.0 / 8.0))
            rejected = True
            lx[X_REJECTED] += 1.0
            continue
        _order(y, LN)
        cut, dense = _switch_cut(t, y, y_new, h_try, PP, UU, LN, K, F, dy, ys, STARTS)
        if cut < 1.0:
            h = h_try * cut
            continue
        factor = 10.0 if err == 0.0 else min(10.0, 0.9 * err ** (-1.0 / 8.0))
        if rejected:
            factor = min(1.0, factor)
        rejected = False
        lx[X_ACCEPTED] += 1.0
        t_new = t_end if last else t + h_try
        # Devices engaging and contacts starting in this step: their instants and speeds.
        for r in range(nr):
            if LN[L_ST + r] != ON:
                continue
            o = r * N_Y
            ext = EXT[r]
            for d in range(dev.N_DEV):
                pos = STARTS[r, d]
                if (y[o + Y_A] < pos <= y_new[o + Y_A] and math.isfinite(pos)
                        and not math.isfinite(ext[xt.X_DEV + xt.XD_N * d + xt.XD.entry_time])):
                    if not dense:
                        _dense_prepare(t, y, y_new, h_try, PP, UU, LN, K, F, dy)
                        dense = True
                    x = _dense_root(y, F, G_POSITION, r, 0, pos, PP, LN, ys)
                    xt.fold_engagement(ext, d, t + x * h_try, ys[o:o + N_Y], PP[r])
        m = int(LN[L_M])
        for q in range(m - 1):
            i = int(LN[L_ORD + q])
            j = int(LN[L_ORD + q + 1])
            g0 = y[j * N_Y + Y_A] - y[i * N_Y + Y_A] - LN[L_DIST]
            g1 = y_new[j * N_Y + Y_A] - y_new[i * N_Y + Y_A] - LN[L_DIST]
            if g0 > 0.0 and g1 <= 0.0:
                if not dense:
                    _dense_prepare(t, y, y_new, h_try, PP, UU, LN, K, F, dy)
                    dense = True
                x = _dense_root(y, F, G_GAP, i, j, 0.0, PP, LN, ys)
                c = int(lx[X_N_CONTACTS])
                if c < LX_CONTACTS:
                    b = X_CONTACTS + CONTACT_N * c
                    lx[b] = t + x * h_try
                    lx[b + 1] = ys[j * N_Y + Y_A]
                    lx[b + 2] = i
                    lx[b + 3] = j
                    lx[b + 4] = ys[i * N_Y + Y_U] - ys[j * N_Y + Y_U]
                lx[X_N_CONTACTS] += 1.0
                lx[X_TOUCHED + i] = 1.0
                lx[X_TOUCHED + j] = 1.0
        # The devices' dissipated work, per rider, at the Gauss-Legendre nodes.
        for r in range(nr):
            if LN[L_ST + r] != ON:
                continue
            o = r * N_Y
            first = math.inf
            for d in range(dev.N_DEV):
                first = min(first, STARTS[r, d])
            if max(y[o + Y_A], y_new[o + Y_A]) <= first:
                continue
            if not dense:
                _dense_prepare(t, y, y_new, h_try, PP, UU, LN, K, F, dy)
                dense = True
            for g in range(3):
                itg._dense_eval(_GL_X[g], y, F, ys)
                xt.fold_work(EXT[r], h_try, _GL_W[g], ys[o + Y_A], ys[o + Y_U], ys[o + Y_V],
                             PP[r])
        # What follows each rider's path, along the step's dense output (its block of it).
        for r in range(nr):
            if LN[L_ST + r] != ON:
                continue
            if not dense:
                _dense_prepare(t, y, y_new, h_try, PP, UU, LN, K, F, dy)
                dense = True
            o = r * N_Y
            F_r[:, :] = F[:, o:o + N_Y]
            xt.fold_path(EXT[r], t, h_try, y[o:o + N_Y], F_r, 1.0, y_new[o:o + N_Y], PP[r], y_r)
        dense = _fold_samples(EXT, lx, t, y, h_try, t_new, t_new, PP, UU, LN, K, dense, STARTS,
                              F, ys, dy)
        if last:
            h = max(h, h_try * factor)
        else:
            h = h_try * factor
        t = t_new
        y[:] = y_new
        K[0, :] = K[N_STAGES]
    return OK, t, h


@njit
def tick(y, PP, UU, LN, ctl, K, EXT, lx, STARTS, dy, commands):
    """Advance from ctl[C_T] to ctl[C_T_END] with each rider's brake command held.

    As ``integrator.tick``, with one command per rider (``commands``); on failure y is left
    as it was at the start.
    """
    t = ctl[itg.C_T]
    nr = int(LN[L_N])
    for r in range(nr):
        UU[r, dyn.U_CMD] = commands[r]
        UU[r, dyn.U_T0] = t
    y0 = K[itg.R_Y0]
    y0[:] = y
    status, t_new, h = advance(y, t, ctl[itg.C_T_END], ctl[itg.C_H], PP, UU, LN,
                               ctl[itg.C_RTOL], ctl[itg.C_ATOL], int(ctl[itg.C_MAX_STEPS]), K,
                               EXT, lx, STARTS)
    if status != OK:
        y[:] = y0
        ctl[itg.C_T_END] = t_new
        return status
    ctl[itg.C_T] = t_new
    ctl[itg.C_H] = h
    ctl[itg.C_TENSION] = rhs(t_new, y, PP, UU, LN, dy)
    if PP[0][P_MU] > 0.0:
        _set_anchors(PP, LN)
    for r in range(nr):
        UU[r, dyn.U_F0] = dyn.brake_force(t_new, UU[r])
        UU[r, dyn.U_T0] = t_new
    return status
