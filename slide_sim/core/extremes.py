"""The run's read-outs, folded in at every sample of the trajectory: one float array ``ext``.

The integrator (:func:`slide_sim.core.integrator.advance`) calls :func:`fold_sample` with the
state at each sample time, :func:`fold_engagement` and :func:`fold_arrival` at the located
instants and :func:`fold_work` at the quadrature nodes of each step; :mod:`slide_sim.core.loads`
turns the array into the summary.  The array's slots are laid out from the figure table
(:mod:`slide_sim.core.figures`), where every figure is named for the body it measures:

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

from collections import namedtuple
import math

import numpy as np

from slide_sim.core import devices as dev
from slide_sim.core import figures
from slide_sim.core._jit import njit
from slide_sim.core.dynamics import (
    N_Y,
    N_Y3,
    P_G,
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

# The layout of ``ext``: first one slot per kernel figure of the figure table, in table
# order (:data:`slide_sim.core.figures.FIGURES`: its start value there), then the kernel's
# own scratch below, all named by ``X.<slot>``; then one block per device (``XD``, in
# ``devices.DEVICE_NAMES`` order), the clearance envelope, one block per obstacle (``XO``),
# and the state of the last sample.
SCRATCH = (
    ('ke_max', -math.inf),          # the largest kinetic energy: the energy drift's scale
    # The at-rest windows (_fold_window): where each began, the band of a since, a there.
    ('rest_start', math.nan), ('rest_lo', math.nan), ('rest_hi', math.nan),
    ('rest_a0', math.nan),
    ('landing_start', math.nan), ('landing_lo', math.nan), ('landing_hi', math.nan),
    ('landing_a0', math.nan),
    # The previous sample's rider acceleration, for the onset rate.
    ('prev_ax', math.nan), ('prev_ay', math.nan), ('prev_az', math.nan), ('prev_t', math.nan),
    # The sampling: the time and index of the last sample taken.
    ('sample_t', 0.0), ('sample_k', 0.0),
)
_SCALARS = figures.kernel_slots() + SCRATCH
X = namedtuple('Slots', [name for name, _ in _SCALARS])(*range(len(_SCALARS)))
_DEVICE = figures.kernel_slots('device')
XD = namedtuple('DeviceSlots', [name for name, _ in _DEVICE])(*range(len(_DEVICE)))
XD_N = len(_DEVICE)
X_DEV = len(_SCALARS)
# The clearance envelope: the rider's centre of mass, its least and largest y and z (world
# frame, z up) in each of N_BINS bins of x along the span (a bin a rider never reaches keeps
# +-inf).
N_BINS = 120
X_ENV = X_DEV + XD_N * dev.N_DEV
ENV_Y_MIN, ENV_Y_MAX, ENV_Z_MIN, ENV_Z_MAX = range(4)
# Per obstacle the least clearance of the rider to it and the rider's x then.
N_OBST = 3
_OBSTACLE = figures.kernel_slots('obstacle')
XO = namedtuple('ObstacleSlots', [name for name, _ in _OBSTACLE])(*range(len(_OBSTACLE)))
XO_N = len(_OBSTACLE)
OB_SLOTS = np.array([[SLOT[f'obstacle{i}.{key}'] for key in ('enabled', 'x', 'y', 'z',
                                                            'size_x', 'size_y', 'size_z')]
                     for i in range(1, N_OBST + 1)], dtype=np.int64)
P_RIDER_RADIUS = SLOT['obstacles.rider_radius']
X_CLEAR = X_ENV + 4 * N_BINS
# Then the state of the last sample taken (N_Y3 entries; a planar run uses the first N_Y).
X_SAMPLE_Y = X_CLEAR + XO_N * N_OBST
N_X = X_SAMPLE_Y + N_Y3
# The at-rest windows' slots, in the order _fold_window reads them.
W_REST = (X.rest_start, X.rest_lo, X.rest_hi, X.rest_a0, X.rest_time, X.rest_position)
W_LANDING = (X.landing_start, X.landing_lo, X.landing_hi, X.landing_a0, X.landing_rest_time,
             X.landing_rest_position)

# Side of a passed support in X.pass_side.
PASSED_LOWER, PASSED_UPPER = 1.0, -1.0


def new_extremes() -> np.ndarray:
    """Return an extremes array that has seen no state yet (a copy of one built at import)."""
    return _FRESH.copy()


def _fresh() -> np.ndarray:
    ext = np.zeros(N_X)
    ext[:X_DEV] = [start for _, start in _SCALARS]
    for d in range(dev.N_DEV):
        ext[X_DEV + XD_N * d:X_DEV + XD_N * (d + 1)] = [start for _, start in _DEVICE]
    for i in range(N_BINS):
        base = X_ENV + 4 * i
        ext[base + ENV_Y_MIN] = ext[base + ENV_Z_MIN] = np.inf
        ext[base + ENV_Y_MAX] = ext[base + ENV_Z_MAX] = -np.inf
    for i in range(N_OBST):
        ext[X_CLEAR + XO_N * i:X_CLEAR + XO_N * (i + 1)] = [start for _, start in _OBSTACLE]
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
        if clear < ext[X_CLEAR + XO_N * i + XO.clearance]:
            ext[X_CLEAR + XO_N * i + XO.clearance] = clear
            ext[X_CLEAR + XO_N * i + XO.clearance_x] = x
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
    ext[X.v_arrival_trolley] = vt
    ext[X.v_arrival_rider] = vb
    ext[X.v_arrival] = vcm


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
    ext[X.trolley_speed_max] = max(ext[X.trolley_speed_max], speed)
    ext[X.rider_speed_max] = max(ext[X.rider_speed_max], body_speed)
    ext[X.speed_max] = max(ext[X.speed_max], cm_speed)
    ext[X.tension_max] = max(ext[X.tension_max], tension)
    ext[X.f_max] = max(ext[X.f_max], y[Y_F])
    ext[X.theta_min] = min(ext[X.theta_min], th)
    ext[X.theta_max] = max(ext[X.theta_max], th)
    lateral = y.shape[0] > N_Y
    if speed > 1e-9:
        power = u * dy[Y_U] + v * dy[Y_V]
        if lateral:
            power += y[Y_UY] * dy[Y_UY]
        ext[X.trolley_decel_max] = max(ext[X.trolley_decel_max], -power / speed / g)
    if body_speed > 1e-9:
        # The rider's deceleration along its own path: -(r_p'' . r_p') / |r_p'|, world frame.
        ax, ay, az = acc3
        along = ax * ub - az * vb
        if lateral:
            along += ay * yb
        ext[X.rider_decel_max] = max(ext[X.rider_decel_max], -along / body_speed / g)
    if lateral:
        lp = P[P_LP]
        n = hanger(th, y[Y_PH])
        ext[X.swing_across_max] = max(ext[X.swing_across_max], abs(y[Y_PH]))
        ext[X.trolley_offset_max] = max(ext[X.trolley_offset_max], abs(y[Y_Y]))
        ext[X.rider_offset_max] = max(ext[X.rider_offset_max], abs(y[Y_Y] + lp * n[1]))
        ext[X.ke_max] = max(ext[X.ke_max], kinetic_energy3(y, P))
    else:
        ext[X.ke_max] = max(ext[X.ke_max], kinetic_energy(y, P))
    ext[X.sag_max] = max(ext[X.sag_max], y[Y_F] - y[Y_A] * P[P_H] / P[P_SPAN])
    sx, sy, sz = accelerometer(acc3, th, y[Y_PH] if lateral else 0.0, P[P_G])
    ext[X.accel_x_min] = min(ext[X.accel_x_min], sx / g)
    ext[X.accel_x_max] = max(ext[X.accel_x_max], sx / g)
    ext[X.accel_y_min] = min(ext[X.accel_y_min], sy / g)
    ext[X.accel_y_max] = max(ext[X.accel_y_max], sy / g)
    ext[X.accel_z_min] = min(ext[X.accel_z_min], sz / g)
    ext[X.accel_z_max] = max(ext[X.accel_z_max], sz / g)


@njit
def accelerometer(acc3, th, ph, gravity):
    """Return what an accelerometer at the rider's centre of mass reads, in the rider's axes.

    The specific force, the acceleration less gravity (world frame: ``a + (0, 0, g)``), in
    the axes of the body, which turns with the hanger (docs/model.md, "The rider's
    accelerometer"): x forward along the line, y to the rider's left, z up the body, from
    the centre of mass toward the attachment.  A rider hanging at rest reads (0, 0, g).
    """
    ax, ay, az = acc3
    az += gravity
    st, ct, sp, cp = math.sin(th), math.cos(th), math.sin(ph), math.cos(ph)
    x = ct * ax + st * az
    y = -sp * st * ax + cp * ay + sp * ct * az
    z = -cp * st * ax - sp * ay + cp * ct * az
    return x, y, z


@njit
def _fold_device(ext, d, row):
    """One device's largest stroke and force."""
    base = X_DEV + XD_N * d
    ext[base + XD.stroke_max] = max(ext[base + XD.stroke_max], row[dev.R_X])
    force = math.hypot(row[dev.R_FA], row[dev.R_FF])
    ext[base + XD.force_max] = max(ext[base + XD.force_max], force)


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
            ext[X_DEV + XD_N * d + XD.work] += weight * h * pd


@njit
def fold_engagement(ext, d, t, y, P):
    """Record device ``d``'s engagement at ``t`` (state ``y`` there), if it is the first."""
    base = X_DEV + XD_N * d
    if math.isfinite(ext[base + XD.entry_time]):
        return
    vt, vb, vcm, _, _, _ = velocities(y, P)
    ext[base + XD.entry_time] = t
    ext[base + XD.entry_speed_trolley] = vt
    ext[base + XD.entry_speed_rider] = vb
    ext[base + XD.entry_speed] = vcm


@njit
def _fold_window(ext, w, t, a, band, hold, allowed):
    """Advance one at-rest window (slots ``w``: start, lo, hi, a0, t, a); see below.

    The window restarts wherever the trolley has moved more than ``band`` since it began (or
    where ``allowed`` is false: outside the landing zone); a window that lasts ``hold``
    seconds is the first time at rest, kept in its t and a slots.
    """
    start, lo, hi, a0, t_rest, a_rest = w
    if not allowed:
        ext[start] = math.nan
        return
    if math.isfinite(ext[start]):
        ext[lo] = min(ext[lo], a)
        ext[hi] = max(ext[hi], a)
    if not math.isfinite(ext[start]) or ext[hi] - ext[lo] > band:
        ext[start] = t
        ext[lo] = a
        ext[hi] = a
        ext[a0] = a
    if not math.isfinite(ext[t_rest]) and t - ext[start] >= hold:
        ext[t_rest] = ext[start]
        ext[a_rest] = ext[a0]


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
    _fold_window(ext, W_REST, t, a, band, hold, True)
    lo, hi = P[P_LZ_START], P[P_LZ_END]
    _fold_window(ext, W_LANDING, t, a, band, hold, hi > lo and lo <= a <= hi)


@njit
def _fold_passed(ext, t0, y0, t, a, v1, span, P):
    """Record the first time the trolley goes beyond a support (lower: a > span, upper: a < 0).

    A run stopped at the located arrival ends a rounding error from ``span``; beyond 1e-9 of
    the span it has passed.
    """
    if math.isfinite(ext[X.pass_time]):
        return
    if a > span * (1.0 + 1e-9):
        if math.isfinite(ext[X.t_arrival]):  # located by the integrator, to its accuracy
            ext[X.pass_time] = ext[X.t_arrival]
            ext[X.pass_speed] = ext[X.v_arrival]
            ext[X.pass_speed_trolley] = ext[X.v_arrival_trolley]
            ext[X.pass_side] = PASSED_LOWER
            return
        edge, side = span, PASSED_LOWER
    elif a < 0.0:
        edge, side = 0.0, PASSED_UPPER
    else:
        return
    a0 = y0[Y_A]
    v0 = velocities(y0, P)
    s = (edge - a0) / (a - a0) if a != a0 else 1.0
    ext[X.pass_time] = t0 + s * (t - t0)
    ext[X.pass_speed] = v0[2] + s * (v1[2] - v0[2])
    ext[X.pass_speed_trolley] = v0[0] + s * (v1[0] - v0[0])
    ext[X.pass_side] = side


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
    if a > ext[X.a_max]:
        ext[X.a_max] = a
        ext[X.a_min_after] = a
    else:
        ext[X.a_min_after] = min(ext[X.a_min_after], a)
    _fold_rest(ext, t, a, P)
    _fold_passed(ext, t0, y0, t, a, v1, P[P_SPAN], P)
    ax, ay, az = acc3
    if y.shape[0] > N_Y:
        acc = math.sqrt(ax * ax + ay * ay + az * az) / g
        ext[X.accel_lateral_max] = max(ext[X.accel_lateral_max], abs(ay) / g)
    else:
        acc = math.sqrt(ax * ax + az * az) / g
    if acc > ext[X.accel_max]:
        ext[X.accel_max] = acc
        ext[X.accel_x_at_peak] = ax / g
        ext[X.accel_z_at_peak] = az / g
    if acc > P[P_LEVEL]:
        ext[X.time_above_level] += h
    if math.isfinite(ext[X.prev_t]) and t > ext[X.prev_t]:
        if y.shape[0] > N_Y:
            jerk = math.sqrt((ax - ext[X.prev_ax]) ** 2 + (ay - ext[X.prev_ay]) ** 2
                             + (az - ext[X.prev_az]) ** 2) / g / (t - ext[X.prev_t])
        else:
            jerk = math.hypot(ax - ext[X.prev_ax], az - ext[X.prev_az]) / g / (t - ext[X.prev_t])
        ext[X.onset_rate_max] = max(ext[X.onset_rate_max], jerk)
    ext[X.prev_ax] = ax
    ext[X.prev_ay] = ay
    ext[X.prev_az] = az
    ext[X.prev_t] = t
    _fold_envelope(ext, y, P)
    ext[X.anchor_a_x_max] = max(ext[X.anchor_a_x_max], abs(fax))
    ext[X.anchor_a_z_max] = max(ext[X.anchor_a_z_max], abs(faz))
    ext[X.anchor_b_x_max] = max(ext[X.anchor_b_x_max], abs(fbx))
    ext[X.anchor_b_z_max] = max(ext[X.anchor_b_z_max], abs(fbz))
    ext[X.anchor_a_y_max] = max(ext[X.anchor_a_y_max], abs(fay))
    ext[X.anchor_b_y_max] = max(ext[X.anchor_b_y_max], abs(fby))
    if y.shape[0] > N_Y:
        anchor_a = math.sqrt(fax * fax + fay * fay + faz * faz)
        anchor_b = math.sqrt(fbx * fbx + fby * fby + fbz * fbz)
        structure_a = math.sqrt(sax * sax + say * say + saz * saz)
        structure_b = math.sqrt(sbx * sbx + sby * sby + sbz * sbz)
    else:
        anchor_a = math.hypot(fax, faz)
        anchor_b = math.hypot(fbx, fbz)
        structure_a = math.hypot(sax, saz)
        structure_b = math.hypot(sbx, sbz)
    ext[X.anchor_a_max] = max(ext[X.anchor_a_max], anchor_a)
    ext[X.anchor_b_max] = max(ext[X.anchor_b_max], anchor_b)
    ext[X.structure_a_max] = max(ext[X.structure_a_max], structure_a)
    ext[X.structure_b_max] = max(ext[X.structure_b_max], structure_b)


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
    ext[X.sample_t] = t
    k = math.floor(t * P[P_SAMPLE_RATE])
    while sample_time(k, P) > t:
        k -= 1
    while sample_time(k, P) <= t:
        k += 1
    ext[X.sample_k] = k


@njit
def next_sample_time(ext, P):
    """Return the time of the next sample to take."""
    return sample_time(ext[X.sample_k], P)


@njit
def fold_sample(ext, t, y, dy, tension, P, starts):
    """Fold the state ``y`` at the sample time ``t`` (derivative ``dy``, tension) in.

    The interval since the previous sample folds into the totals and the windows
    (:func:`_fold_interval`), the state into the peaks (:func:`fold_state`).
    """
    n = y.shape[0]
    vel = velocities(y, P)
    acc3 = rider_acceleration(y, dy, P)
    _fold_interval(ext, ext[X.sample_t], ext[X_SAMPLE_Y:X_SAMPLE_Y + n], t, y, P, starts, vel,
                   acc3)
    _fold_peaks(ext, y, dy, tension, P, vel, acc3)
    ext[X_SAMPLE_Y:X_SAMPLE_Y + n] = y
    ext[X.sample_t] = t
