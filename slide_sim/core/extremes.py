"""The run's read-outs, folded in at every sample of the trajectory: one float array ``ext``.

The integrator (:func:`slide_sim.core.integrator.advance`) calls :func:`fold_sample` with the
state at each sample time, :func:`fold_engagement` and :func:`fold_arrival` at the located
instants and :func:`fold_work` at the quadrature nodes of each step; :mod:`slide_sim.core.loads`
turns the array into the summary.  Everything a designer signs with is named here for the
body it measures:

* **trolley**: the attachment point on the cable (``a, f`` and ``u, v``);
* **rider**: the body's centre of mass (``r_p = r + Lp (sin th, cos th)``);
* **combined**: the centre of mass of trolley and rider together,
  ``v_cm = (m_t v_trolley + m v_rider) / (m_t + m)``.  Only external forces change it, so it
  does not swing with the pendulum: it is the speed that carries the energy into a device, and
  the one the unprefixed speed figures and the criteria use.

The read-outs sample the trajectory on a fixed grid of times, ``t = k / integrator.sample_rate``
(:func:`fold_sample`), not at the integrator's accepted steps: the integrator evaluates its
dense output (Hairer's 7th-order interpolant of DOP853) at every grid time inside a step.  So a
ride integrated in one call and the same ride stepped in 6000 ticks give the same figures, to
the integrator's accuracy, and a recording at the same rate samples the same instants.
Peaks, the at-rest windows, the time above the acceleration level and the onset rate
(between consecutive samples) are grid figures.  Integrals are not sampled: each device's
dissipated work is integrated over every step (:func:`fold_work`, Gauss-Legendre on the
dense output).  Instants are located: the arrival at the lower support by the integrator
itself (:func:`fold_arrival`), a device's engagement in the dense output of the step that
crosses its position (:func:`fold_engagement`); passing the upper support is interpolated
between samples.
"""

import math

import numpy as np

from slide_sim.core import devices as dev
from slide_sim.core._jit import njit
from slide_sim.core.dynamics import (
    N_Y,
    N_Y3,
    P_H,
    P_LP,
    P_M,
    P_MT,
    P_SPAN,
    Y_A,
    Y_F,
    Y_OM,
    Y_PH,
    Y_TH,
    Y_U,
    Y_UY,
    Y_V,
    Y_Y,
    body_velocity3,
    hanger,
    kinetic_energy,
    kinetic_energy3,
    rider_acceleration,
    support_forces3,
)
from slide_sim.core.slots import SLOT
from slide_sim.core.units import STANDARD_GRAVITY

# Accelerations are quoted in units of standard gravity (ISO 80000-3), whatever the ride's g.
G0 = STANDARD_GRAVITY
P_REST = SLOT['devices.rest_speed']
P_LEVEL = SLOT['criteria.acceleration_level_g']
P_LZ_START = SLOT['landing.start']
P_LZ_END = SLOT['landing.end']
P_HOLD = SLOT['landing.hold_time']
P_SAMPLE_RATE = SLOT['integrator.sample_rate']
# Index of the mount choices as packed in P (params: lower_support, upper_support, foundation).
MOUNT_LOWER, MOUNT_UPPER, MOUNT_FOUNDATION = range(3)

# The scalar entries of ``ext``.
(X_SPEED, X_BODY_SPEED, X_CM_SPEED, X_TENSION, X_F, X_TH_MIN, X_TH_MAX, X_DECEL, X_BODY_DECEL,
 X_T_ARR, X_V_ARR, X_V_ARR_CM, X_V_ARR_BODY, X_SAG, X_KE, X_ACC_STEPS, X_REJ_STEPS,
 X_A_MAX, X_A_MIN_AFTER,
 X_REST_START, X_REST_LO, X_REST_HI, X_REST_A0, X_REST_T, X_REST_A,
 X_LZ_START, X_LZ_LO, X_LZ_HI, X_LZ_A0, X_LZ_T, X_LZ_A,
 X_PASS_T, X_PASS_V, X_PASS_VT, X_PASS_SIDE,
 X_ACC, X_ACC_X, X_ACC_Z, X_T_ABOVE, X_JERK, X_PREV_AX, X_PREV_AZ, X_PREV_T,
 X_AX, X_AZ, X_BX, X_BZ, X_ANCHOR_A, X_ANCHOR_B, X_STRUCT_A, X_STRUCT_B,
 X_PHI_MAX, X_Y_MAX, X_YB_MAX, X_ACC_LAT, X_PREV_AY, X_AY, X_BY) = range(58)
# Per device, a block of XD_N entries from X_DEV + XD_N * device (``devices.DEVICE_NAMES``
# order): the engagement time, the trolley's, the combined and the rider's speed then, the
# largest stroke and force, and the dissipated work (:func:`fold_work`, over every step).
XD_T_ARR, XD_V_ARR, XD_V_CM, XD_V_BODY, XD_STROKE, XD_FORCE, XD_WORK = range(7)
XD_N = 7
X_DEV = X_BY + 1
# Then the clearance envelope: the rider's centre of mass, its least and largest y and z (world
# frame, z up) in each of N_BINS bins of x along the span (a bin a rider never reaches keeps
# +-inf).
N_BINS = 120
X_ENV = X_DEV + XD_N * dev.N_DEV
ENV_Y_MIN, ENV_Y_MAX, ENV_Z_MIN, ENV_Z_MAX = range(4)
# Then per obstacle the least clearance of the rider to it and the rider's x then.
N_OBST = 3
OB_SLOTS = np.array([[SLOT[f'obstacle{i}.{key}'] for key in ('enabled', 'x', 'y', 'z',
                                                            'size_x', 'size_y', 'size_z')]
                     for i in range(1, N_OBST + 1)], dtype=np.int64)
P_RIDER_RADIUS = SLOT['obstacles.rider_radius']
X_CLEAR = X_ENV + 4 * N_BINS
# Then the sampling: the time and index of the last sample taken and its state (N_Y3 entries;
# a planar run uses the first N_Y).
X_SAMPLE_T = X_CLEAR + 2 * N_OBST
X_SAMPLE_K = X_SAMPLE_T + 1
X_SAMPLE_Y = X_SAMPLE_K + 1
N_X = X_SAMPLE_Y + N_Y3

# Side of a passed support in X_PASS_SIDE.
PASSED_LOWER, PASSED_UPPER = 1.0, -1.0

_NAN_AT_START = (X_T_ARR, X_V_ARR, X_V_ARR_CM, X_V_ARR_BODY,
                 X_REST_START, X_REST_LO, X_REST_HI, X_REST_A0, X_REST_T, X_REST_A,
                 X_LZ_START, X_LZ_LO, X_LZ_HI, X_LZ_A0, X_LZ_T, X_LZ_A,
                 X_PASS_T, X_PASS_V, X_PASS_VT, X_PASS_SIDE, X_PREV_AX, X_PREV_AY, X_PREV_AZ,
                 X_PREV_T)
_ZERO_AT_START = (X_ACC_STEPS, X_REJ_STEPS, X_ACC, X_ACC_X, X_ACC_Z, X_T_ABOVE, X_JERK,
                  X_AX, X_AZ, X_BX, X_BZ, X_ANCHOR_A, X_ANCHOR_B, X_STRUCT_A, X_STRUCT_B,
                  X_DECEL, X_BODY_DECEL, X_PHI_MAX, X_Y_MAX, X_YB_MAX, X_ACC_LAT, X_AY, X_BY)


def new_extremes() -> np.ndarray:
    """Return an extremes array that has seen no state yet (a copy of one built at import)."""
    return _FRESH.copy()


def _fresh() -> np.ndarray:
    ext = np.full(N_X, -np.inf)
    ext[X_TH_MIN] = np.inf
    ext[X_A_MIN_AFTER] = np.inf
    ext[list(_NAN_AT_START)] = np.nan
    ext[list(_ZERO_AT_START)] = 0.0
    for d in range(dev.N_DEV):
        base = X_DEV + XD_N * d
        ext[base:base + XD_N] = 0.0
        ext[base + XD_T_ARR] = np.nan
        ext[base + XD_V_ARR] = np.nan
        ext[base + XD_V_CM] = np.nan
        ext[base + XD_V_BODY] = np.nan
    ext[X_CLEAR:X_CLEAR + 2 * N_OBST] = np.inf
    ext[X_SAMPLE_T:] = 0.0
    for i in range(N_BINS):
        base = X_ENV + 4 * i
        ext[base + ENV_Y_MIN] = ext[base + ENV_Z_MIN] = np.inf
        ext[base + ENV_Y_MAX] = ext[base + ENV_Z_MAX] = -np.inf
    return ext


_FRESH = _fresh()


@njit
def _fold_envelope(ext, y, P):
    """Fold the rider's centre of mass into the clearance envelope and the obstacles' clearance.

    An obstacle is a box (a point when its sizes are 0): the clearance is the distance from
    the rider's centre of mass to the box less ``obstacles.rider_radius`` (negative: a hit).
    """
    lp, span = P[P_LP], P[P_SPAN]
    if y.shape[0] > N_Y:
        n = hanger(y[Y_TH], y[Y_PH])
        x, yy, z = y[Y_A] + lp * n[0], y[Y_Y] + lp * n[1], -(y[Y_F] + lp * n[2])
    else:
        th = y[Y_TH]
        x, yy, z = y[Y_A] + lp * math.sin(th), 0.0, -(y[Y_F] + lp * math.cos(th))
    for i in range(N_OBST):
        o = OB_SLOTS[i]
        if P[o[0]] == 0.0:
            continue
        dx = max(abs(x - P[o[1]]) - 0.5 * P[o[4]], 0.0)
        dyy = max(abs(yy - P[o[2]]) - 0.5 * P[o[5]], 0.0)
        dz = max(abs(z - P[o[3]]) - 0.5 * P[o[6]], 0.0)
        clear = math.sqrt(dx * dx + dyy * dyy + dz * dz) - P[P_RIDER_RADIUS]
        if clear < ext[X_CLEAR + 2 * i]:
            ext[X_CLEAR + 2 * i] = clear
            ext[X_CLEAR + 2 * i + 1] = x
    if not 0.0 <= x < span:
        return
    base = X_ENV + 4 * int(x / span * N_BINS)
    ext[base + ENV_Y_MIN] = min(ext[base + ENV_Y_MIN], yy)
    ext[base + ENV_Y_MAX] = max(ext[base + ENV_Y_MAX], yy)
    ext[base + ENV_Z_MIN] = min(ext[base + ENV_Z_MIN], z)
    ext[base + ENV_Z_MAX] = max(ext[base + ENV_Z_MAX], z)


@njit
def velocities(y, P):
    """Return ``(trolley speed, rider speed, combined speed, rider (u, y', v))`` at ``y``, m/s.

    The rider's velocity in paper coordinates (a', y', f'): the trolley's plus the swing's.
    """
    m, mt = P[P_M], P[P_MT]
    if y.shape[0] > N_Y:
        u, uy, v = y[Y_U], y[Y_UY], y[Y_V]
        ub, yb, vb = body_velocity3(y, P)
        ucm = (mt * u + m * ub) / (mt + m)
        ycm = (mt * uy + m * yb) / (mt + m)
        vcm = (mt * v + m * vb) / (mt + m)
        return (math.sqrt(u * u + uy * uy + v * v), math.sqrt(ub * ub + yb * yb + vb * vb),
                math.sqrt(ucm * ucm + ycm * ycm + vcm * vcm), ub, yb, vb)
    u, v = y[Y_U], y[Y_V]
    lp, th, om = P[P_LP], y[Y_TH], y[Y_OM]
    ub = u + lp * math.cos(th) * om
    vb = v - lp * math.sin(th) * om
    ucm = (mt * u + m * ub) / (mt + m)
    vcm = (mt * v + m * vb) / (mt + m)
    return (math.sqrt(u * u + v * v), math.sqrt(ub * ub + vb * vb),
            math.sqrt(ucm * ucm + vcm * vcm), ub, 0.0, vb)


@njit
def fold_arrival(ext, y, P):
    """Record the speeds at the located arrival ``a = span`` (state ``y`` there)."""
    vt, vb, vcm, _, _, _ = velocities(y, P)
    ext[X_V_ARR] = vt
    ext[X_V_ARR_BODY] = vb
    ext[X_V_ARR_CM] = vcm


@njit
def fold_state(ext, y, dy, tension, P):
    """Fold the state ``y`` (with derivative ``dy`` and tension) into the extremes."""
    _fold_peaks(ext, y, dy, tension, P, velocities(y, P), rider_acceleration(y, dy, P))


@njit
def _fold_peaks(ext, y, dy, tension, P, vel, acc3):
    """:func:`fold_state` given the state's ``velocities`` and rider acceleration."""
    u, v = y[Y_U], y[Y_V]
    speed, body_speed, cm_speed, ub, yb, vb = vel
    th = y[Y_TH]
    g = G0
    ext[X_SPEED] = max(ext[X_SPEED], speed)
    ext[X_BODY_SPEED] = max(ext[X_BODY_SPEED], body_speed)
    ext[X_CM_SPEED] = max(ext[X_CM_SPEED], cm_speed)
    ext[X_TENSION] = max(ext[X_TENSION], tension)
    ext[X_F] = max(ext[X_F], y[Y_F])
    ext[X_TH_MIN] = min(ext[X_TH_MIN], th)
    ext[X_TH_MAX] = max(ext[X_TH_MAX], th)
    lateral = y.shape[0] > N_Y
    if speed > 1e-9:
        power = u * dy[Y_U] + v * dy[Y_V]
        if lateral:
            power += y[Y_UY] * dy[Y_UY]
        ext[X_DECEL] = max(ext[X_DECEL], -power / speed / g)
    if body_speed > 1e-9:
        # The rider's deceleration along its own path: -(r_p'' . r_p') / |r_p'|, world frame.
        ax, ay, az = acc3
        along = ax * ub - az * vb
        if lateral:
            along += ay * yb
        ext[X_BODY_DECEL] = max(ext[X_BODY_DECEL], -along / body_speed / g)
    if lateral:
        lp = P[P_LP]
        n = hanger(th, y[Y_PH])
        ext[X_PHI_MAX] = max(ext[X_PHI_MAX], abs(y[Y_PH]))
        ext[X_Y_MAX] = max(ext[X_Y_MAX], abs(y[Y_Y]))
        ext[X_YB_MAX] = max(ext[X_YB_MAX], abs(y[Y_Y] + lp * n[1]))
        ext[X_KE] = max(ext[X_KE], kinetic_energy3(y, P))
    else:
        ext[X_KE] = max(ext[X_KE], kinetic_energy(y, P))
    ext[X_SAG] = max(ext[X_SAG], y[Y_F] - y[Y_A] * P[P_H] / P[P_SPAN])


@njit
def _fold_device(ext, d, row):
    """One device's largest stroke and force."""
    base = X_DEV + XD_N * d
    ext[base + XD_STROKE] = max(ext[base + XD_STROKE], row[dev.R_X])
    ext[base + XD_FORCE] = max(ext[base + XD_FORCE], math.hypot(row[dev.R_FA], row[dev.R_FF]))


@njit
def fold_work(ext, h, weight, a, u, v, P):
    """Add ``weight * h`` times each device's dissipated power at (a, u, v) to its work.

    The integrator calls it at the Gauss-Legendre nodes of each step it takes among the
    devices (the steps are cut where a device engages, so the power is smooth in each):
    the work is the integral of the power to the integrator's order, whatever the cut.
    """
    for d in range(dev.N_DEV):
        pd = dev.device_row(d, a, u, v, P)[dev.R_PD]
        if pd != 0.0:
            ext[X_DEV + XD_N * d + XD_WORK] += weight * h * pd


@njit
def fold_engagement(ext, d, t, y, P):
    """Record device ``d``'s engagement at ``t`` (state ``y`` there), if it is the first."""
    base = X_DEV + XD_N * d
    if math.isfinite(ext[base + XD_T_ARR]):
        return
    vt, vb, vcm, _, _, _ = velocities(y, P)
    ext[base + XD_T_ARR] = t
    ext[base + XD_V_ARR] = vt
    ext[base + XD_V_BODY] = vb
    ext[base + XD_V_CM] = vcm


@njit
def _fold_window(ext, i, t, a, band, hold, allowed):
    """Advance one at-rest window (entries from ``i``: start, lo, hi, a0, t, a); see below.

    The window restarts wherever the trolley has moved more than ``band`` since it began (or
    where ``allowed`` is false: outside the landing zone); a window that lasts ``hold``
    seconds is the first time at rest, kept in its t and a entries.
    """
    if not allowed:
        ext[i] = math.nan
        return
    if math.isfinite(ext[i]):
        ext[i + 1] = min(ext[i + 1], a)
        ext[i + 2] = max(ext[i + 2], a)
    if not math.isfinite(ext[i]) or ext[i + 2] - ext[i + 1] > band:
        ext[i] = t
        ext[i + 1] = a
        ext[i + 2] = a
        ext[i + 3] = a
    if not math.isfinite(ext[i + 4]) and t - ext[i] >= hold:
        ext[i + 4] = ext[i]
        ext[i + 5] = ext[i + 3]


@njit
def _fold_rest(ext, t, a, P):
    """Track when the rider comes to rest, anywhere and in the landing zone.

    At rest means: over ``landing.hold_time`` the trolley moves along the line less than
    ``devices.rest_speed * landing.hold_time``, i.e. its mean speed over the hold is below
    the rest speed.  A mean over the hold, not the speed at an instant: a trolley that the
    rider's swing rocks to and fro about one place is at rest, one that creeps is not.
    """
    hold = P[P_HOLD]
    band = P[P_REST] * hold
    _fold_window(ext, X_REST_START, t, a, band, hold, True)
    lo, hi = P[P_LZ_START], P[P_LZ_END]
    _fold_window(ext, X_LZ_START, t, a, band, hold, hi > lo and lo <= a <= hi)


@njit
def _fold_passed(ext, t0, y0, t, a, v1, span, P):
    """Record the first time the trolley goes beyond a support (lower: a > span, upper: a < 0).

    A run stopped at the located arrival ends a rounding error from ``span``; beyond 1e-9 of
    the span it has passed.
    """
    if math.isfinite(ext[X_PASS_T]):
        return
    if a > span * (1.0 + 1e-9):
        if math.isfinite(ext[X_T_ARR]):  # located by the integrator, to its accuracy
            ext[X_PASS_T] = ext[X_T_ARR]
            ext[X_PASS_V] = ext[X_V_ARR_CM]
            ext[X_PASS_VT] = ext[X_V_ARR]
            ext[X_PASS_SIDE] = PASSED_LOWER
            return
        edge, side = span, PASSED_LOWER
    elif a < 0.0:
        edge, side = 0.0, PASSED_UPPER
    else:
        return
    a0 = y0[Y_A]
    v0 = velocities(y0, P)
    s = (edge - a0) / (a - a0) if a != a0 else 1.0
    ext[X_PASS_T] = t0 + s * (t - t0)
    ext[X_PASS_V] = v0[2] + s * (v1[2] - v0[2])
    ext[X_PASS_VT] = v0[0] + s * (v1[0] - v0[0])
    ext[X_PASS_SIDE] = side


@njit
def _fold_interval(ext, t0, y0, t, y, P, starts, v1, acc3):
    """Fold the interval from the sample (t0, y0) to the sample (t, y) into the read-outs.

    ``v1`` and ``acc3`` are the new state's ``velocities`` and rider acceleration; ``starts``
    the devices' engagement positions (:func:`slide_sim.core.devices.device_starts`).
    """
    a = y[Y_A]
    h = t - t0
    g = G0
    first = starts[0]
    for d in range(1, dev.N_DEV):
        first = min(first, starts[d])
    fax, fay, faz, fbx, fby, fbz = support_forces3(y, P)
    # Structure loads: the cable's force on each support plus the reactions of the devices
    # mounted there, taken to ADD to the cable's pull (an upper bound, docs/model.md): on the
    # lower support in the direction the device pulls the trolley (a braking line redirected
    # to a unit on the tower), on the upper support opposite to it (a line from the top).
    sax, say, saz, sbx, sby, sbz = fax, fay, faz, fbx, fby, fbz
    # Short of the first device every reading is zero: most of a ride costs nothing here.
    if a > first:
        for d in range(dev.N_DEV):
            row = dev.device_row(d, a, y[Y_U], y[Y_V], P)
            _fold_device(ext, d, row)
            mount = P[dev.DEV_MOUNT[d]]
            if mount == MOUNT_LOWER:  # world frame: force on the trolley (F_a, -F_f)
                sbx += row[dev.R_FA]
                sbz -= row[dev.R_FF]
            elif mount == MOUNT_UPPER:
                sax -= row[dev.R_FA]
                saz += row[dev.R_FF]
    if a > ext[X_A_MAX]:
        ext[X_A_MAX] = a
        ext[X_A_MIN_AFTER] = a
    else:
        ext[X_A_MIN_AFTER] = min(ext[X_A_MIN_AFTER], a)
    _fold_rest(ext, t, a, P)
    _fold_passed(ext, t0, y0, t, a, v1, P[P_SPAN], P)
    ax, ay, az = acc3
    if y.shape[0] > N_Y:
        acc = math.sqrt(ax * ax + ay * ay + az * az) / g
        ext[X_ACC_LAT] = max(ext[X_ACC_LAT], abs(ay) / g)
    else:
        acc = math.sqrt(ax * ax + az * az) / g
    if acc > ext[X_ACC]:
        ext[X_ACC] = acc
        ext[X_ACC_X] = ax / g
        ext[X_ACC_Z] = az / g
    if acc > P[P_LEVEL]:
        ext[X_T_ABOVE] += h
    if math.isfinite(ext[X_PREV_T]) and t > ext[X_PREV_T]:
        if y.shape[0] > N_Y:
            jerk = math.sqrt((ax - ext[X_PREV_AX]) ** 2 + (ay - ext[X_PREV_AY]) ** 2
                             + (az - ext[X_PREV_AZ]) ** 2) / g / (t - ext[X_PREV_T])
        else:
            jerk = math.hypot(ax - ext[X_PREV_AX], az - ext[X_PREV_AZ]) / g / (t - ext[X_PREV_T])
        ext[X_JERK] = max(ext[X_JERK], jerk)
    ext[X_PREV_AX] = ax
    ext[X_PREV_AY] = ay
    ext[X_PREV_AZ] = az
    ext[X_PREV_T] = t
    _fold_envelope(ext, y, P)
    ext[X_AX] = max(ext[X_AX], abs(fax))
    ext[X_AZ] = max(ext[X_AZ], abs(faz))
    ext[X_BX] = max(ext[X_BX], abs(fbx))
    ext[X_BZ] = max(ext[X_BZ], abs(fbz))
    ext[X_AY] = max(ext[X_AY], abs(fay))
    ext[X_BY] = max(ext[X_BY], abs(fby))
    if y.shape[0] > N_Y:
        ext[X_ANCHOR_A] = max(ext[X_ANCHOR_A], math.sqrt(fax * fax + fay * fay + faz * faz))
        ext[X_ANCHOR_B] = max(ext[X_ANCHOR_B], math.sqrt(fbx * fbx + fby * fby + fbz * fbz))
        ext[X_STRUCT_A] = max(ext[X_STRUCT_A], math.sqrt(sax * sax + say * say + saz * saz))
        ext[X_STRUCT_B] = max(ext[X_STRUCT_B], math.sqrt(sbx * sbx + sby * sby + sbz * sbz))
    else:
        ext[X_ANCHOR_A] = max(ext[X_ANCHOR_A], math.hypot(fax, faz))
        ext[X_ANCHOR_B] = max(ext[X_ANCHOR_B], math.hypot(fbx, fbz))
        ext[X_STRUCT_A] = max(ext[X_STRUCT_A], math.hypot(sax, saz))
        ext[X_STRUCT_B] = max(ext[X_STRUCT_B], math.hypot(sbx, sbz))


@njit
def sample_time(k, P):
    """Return the time of sample ``k``, ``k / integrator.sample_rate``, as a tick's end is."""
    return k * (1.0 / P[P_SAMPLE_RATE])


@njit
def start_samples(ext, t, y, dy, tension, P):
    """Take the first sample at ``t`` (a reset, or a new entry speed) and aim at the next."""
    fold_state(ext, y, dy, tension, P)
    n = y.shape[0]
    ext[X_SAMPLE_Y:X_SAMPLE_Y + n] = y
    ext[X_SAMPLE_T] = t
    k = math.floor(t * P[P_SAMPLE_RATE])
    while sample_time(k, P) > t:
        k -= 1
    while sample_time(k, P) <= t:
        k += 1
    ext[X_SAMPLE_K] = k


@njit
def next_sample_time(ext, P):
    """Return the time of the next sample to take."""
    return sample_time(ext[X_SAMPLE_K], P)


@njit
def fold_sample(ext, t, y, dy, tension, P, starts):
    """Fold the state ``y`` at the sample time ``t`` (derivative ``dy``, tension) in.

    The interval since the previous sample folds into the totals and the windows
    (:func:`_fold_interval`), the state into the peaks (:func:`fold_state`).
    """
    n = y.shape[0]
    vel = velocities(y, P)
    acc3 = rider_acceleration(y, dy, P)
    _fold_interval(ext, ext[X_SAMPLE_T], ext[X_SAMPLE_Y:X_SAMPLE_Y + n], t, y, P, starts, vel,
                   acc3)
    _fold_peaks(ext, y, dy, tension, P, vel, acc3)
    ext[X_SAMPLE_Y:X_SAMPLE_Y + n] = y
    ext[X_SAMPLE_T] = t
