"""The run's read-outs, folded in along the continuous ride: one float array ``ext``.

The integrator (:func:`slide_sim.core.integrator.advance`) hands over every accepted step with
its dense output (Hairer's 7th-order interpolant of DOP853): :func:`fold_path` and
:func:`fold_point` fold the step into the read-outs, :func:`fold_engagement` and
:func:`fold_arrival` the located instants, :func:`fold_work` the quadrature nodes of each
step; :mod:`slide_sim.core.loads` turns the array into the summary.  The array's slots are
laid out from the figure table (:mod:`slide_sim.core.figures`), where every figure is named
for the body it measures:

* **trolley**: the attachment point on the cable (``a, f`` and ``u, v``);
* **rider**: the body's centre of mass (``r_p = r + Lp (sin th, cos th)``);
* **combined**: the centre of mass of trolley and rider together,
  ``v_cm = (m_t v_trolley + m v_rider) / (m_t + m)``.  Only external forces change it, so it
  does not swing with the pendulum: it is the speed that carries the energy into a device, and
  the one the unprefixed speed figures and the criteria use.

The figures are properties of the continuous ride, not of a grid of samples, so a ride
integrated in one call and the same ride cut into ticks of any length give the same figures
to the integrator's accuracy.  By fold rule (the figure table's ``fold``):

* ``max`` / ``min`` (the peaks of :data:`PEAKS`, per device and per obstacle): every step's
  end is a point of the ride; where the sequence of points has a local extreme that could
  beat the peak so far, the extreme is located in the dense output of the two steps around
  it by Brent's bounded search (to 1e-6 of the bracket), and every point it evaluates is
  folded too.  The trolley's furthest position and the rollback after it, the clearance
  envelope's bins and the at-rest windows follow the path itself (:func:`fold_path`): the
  extremes of ``a`` where ``u`` changes sign, the bins' edges where the rider crosses them,
  the rider's highest and lowest points where its vertical velocity changes sign;
* ``sum``: the devices' dissipated work is integrated over every step (Gauss-Legendre on
  the dense output), the time above the acceleration level between the located crossings of
  the level; the step counts count;
* ``first``: instants are located: the arrival at the lower support by the integrator, a
  device's engagement, passing a support and the start of the first at-rest window in the
  dense output;
* ``at_peak``: taken at the located peak of the figure it belongs to.

The onset rate is the largest change of the rider's acceleration over ``ONSET_WINDOW``
(10 ms), per second: ``max_t |a(t) - a(t - w)| / w`` over every window inside the ride, not
only those on a grid.  The integrator keeps the dense output of its last ``N_RING`` steps for
it (:func:`push_step`), so ``a(t - w)`` is read in the step that holds ``t - w``.
"""

from collections import namedtuple
import math

import numpy as np

from slide_sim.core import devices as dev
from slide_sim.core import figures
from slide_sim.core._jit import njit
from slide_sim.core.dense import (
    G_A,
    G_RIDER_VX,
    G_RIDER_VY,
    G_RIDER_VZ,
    G_RIDER_X,
    G_STATE,
    G_U,
    dense_eval,
    rider_position,
    rider_velocity,
    root_on,
)
from slide_sim.core.dynamics import (
    N_Y,
    N_Y3,
    P_G,
    P_H,
    P_LP,
    P_M,
    P_MT,
    P_SPAN,
    P_WARM,
    Y_A,
    Y_F,
    Y_OM,
    Y_OPH,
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
    rhs,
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
# Index of the mount choices as packed in P (params: lower_support, upper_support, foundation).
MOUNT_LOWER, MOUNT_UPPER, MOUNT_FOUNDATION = range(3)
# The window of the onset rate, s: the change of the rider's acceleration over it, per second
# (a jerk filtered over 10 ms, as the 100 Hz samples it was read on before).
ONSET_WINDOW = 0.01
# The steps whose dense output the integrator keeps (the onset rate reads 10 ms back; a
# step of the last N_RING is at least that far back unless they average < 0.16 ms).
N_RING = 64
RING_META = 6  # per kept step: its start, length and the brake input over it (4)
# The located peaks: to this fraction of the bracket of two steps (the value's error is of
# order its square times the bracket's drop: 1e-8 of it); a peak that others are taken at
# (at_peak: the acceleration's components, an obstacle's x) to 1e-8, where the value's time
# is all there is.
PEAK_XTOL = 1e-4
AT_PEAK_XTOL = 1e-8

# The kernel's max and min figures that follow the path instead of a point (fold_path).
PATH_PEAKS = ('a_max', 'a_min_after')


def _peaks(per):
    """Return the slots of the table's max and min figures of the kind ``per`` (table order).

    Each is a value of a point of the ride (:func:`_values` gives it) folded by its figure's
    rule; the planar (per None) ones end with ke_max, the kernel's own (the energy's scale).
    """
    names = tuple(f.slot for f in figures.FIGURES
                  if f.fold in ('max', 'min') and f.per == per and f.slot not in PATH_PEAKS)
    return names + ('ke_max',) if per is None else names


PEAKS = _peaks(None)
DEVICE_PEAKS = _peaks('device')
OBSTACLE_PEAKS = _peaks('obstacle')

# The layout of ``ext``: first one slot per kernel figure of the figure table, in table
# order (:data:`slide_sim.core.figures.FIGURES`: its start value there), then the kernel's
# own scratch below, all named by ``X.<slot>``; then one block per device (``XD``, in
# ``devices.DEVICE_NAMES`` order), the clearance envelope, one block per obstacle (``XO``),
# and the last two points' peaks (the local extremes' test).
SCRATCH = (
    ('ke_max', -math.inf),          # the largest kinetic energy: the energy drift's scale
    # The at-rest windows (_window): where each began, the band of a since, a there.
    ('rest_start', math.nan), ('rest_lo', math.nan), ('rest_hi', math.nan),
    ('rest_a0', math.nan),
    ('landing_start', math.nan), ('landing_lo', math.nan), ('landing_hi', math.nan),
    ('landing_a0', math.nan),
    # The points folded so far (0, 1, 2: more), the times of the last two.
    ('pt_n', 0.0), ('pt_t1', math.nan), ('pt_t2', math.nan),
    # The rider's acceleration at the last point, g (an onset window that begins there).
    ('pt_ax', 0.0), ('pt_ay', 0.0), ('pt_az', 0.0),
    # The steps kept since the ride's first point (ring_n), and that point's time.
    ('ring_n', 0.0), ('ride_t0', 0.0),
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

# The peaks' vector: PEAKS, then the devices', then the obstacles'; where each folds in ext
# and by which rule (+1: max, -1: min).
V = namedtuple('Peaks', PEAKS)(*range(len(PEAKS)))
VD = namedtuple('DevicePeaks', DEVICE_PEAKS)(*range(len(DEVICE_PEAKS)))
V_DEV = len(PEAKS)
V_OBST = V_DEV + len(DEVICE_PEAKS) * dev.N_DEV
NV = V_OBST + len(OBSTACLE_PEAKS) * N_OBST
# The values taken at a peak (at_peak): the rider's acceleration components where its
# magnitude peaks, the rider's x where each obstacle's clearance is least.
E_AX, E_AZ, E_AY, E_OBST = 0, 1, 2, 3
N_EXTRA = E_OBST + N_OBST
X_PV1 = X_CLEAR + XO_N * N_OBST     # the peaks at the last point
X_PV2 = X_PV1 + NV                  # ... and at the one before
X_RING = X_PV2 + NV                 # the kept steps' start, length and brake input
# Scratch of a point's peaks and at-peak values, twice (the step's end, and the points that
# locating a peak evaluates): views of ext, so that a step allocates nothing.
X_BUF = X_RING + RING_META * N_RING
N_BUF = NV + N_EXTRA
N_X = X_BUF + 2 * N_BUF


def _rules():
    """Return the peaks' slots in ext and their signs (+1: max, -1: min), from the table."""
    rule = {f.slot: f.fold for f in figures.FIGURES if f.slot is not None}
    rule['ke_max'] = 'max'
    slots, signs = [], []
    for name in PEAKS:
        slots.append(getattr(X, name))
        signs.append(rule[name])
    for d in range(dev.N_DEV):
        for name in DEVICE_PEAKS:
            slots.append(X_DEV + XD_N * d + getattr(XD, name))
            signs.append(rule[name])
    for i in range(N_OBST):
        for name in OBSTACLE_PEAKS:
            slots.append(X_CLEAR + XO_N * i + getattr(XO, name))
            signs.append(rule[name])
    return (np.array(slots, dtype=np.int64),
            np.array([1.0 if s == 'max' else -1.0 for s in signs]))


PK_SLOT, PK_SIGN = _rules()
# The peaks that are a state component (or its magnitude), whose extremes lie where the
# component's rate crosses 0: the component of each peak (-1: none), and each component's rate.
STATE_OF = np.full(NV, -1, dtype=np.int64)
STATE_OF[V.theta_min] = STATE_OF[V.theta_max] = Y_TH
STATE_OF[V.f_max] = Y_F
STATE_OF[V.swing_across_max] = Y_PH
STATE_OF[V.trolley_offset_max] = Y_Y
STATE_RATE = np.zeros(N_Y3, dtype=np.int64)
STATE_RATE[Y_TH], STATE_RATE[Y_F], STATE_RATE[Y_PH], STATE_RATE[Y_Y] = Y_OM, Y_V, Y_OPH, Y_UY
# The at-rest windows' slots, in the order _window reads them.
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
def _values(y, dy, tension, P, starts, vals, extra):
    """Fill ``vals`` with the peaks of the state ``y`` (derivative ``dy``, tension) (:data:`V`).

    A figure without a value at this state (a deceleration at rest) reads -inf.  The onset
    rate is left at -inf: :func:`_onset` gives it.  ``extra`` takes the at-peak values.
    """
    vals[:] = math.nan  # a peak that is not given a value here never folds
    g = G0
    lateral = y.shape[0] > N_Y
    speed, body_speed, cm_speed, ub, yb, vb = velocities(y, P)
    ax, ay, az = rider_acceleration(y, dy, P)
    th = y[Y_TH]
    vals[V.trolley_speed_max] = speed
    vals[V.rider_speed_max] = body_speed
    vals[V.speed_max] = cm_speed
    vals[V.tension_max] = tension
    vals[V.f_max] = y[Y_F]
    vals[V.theta_min] = th
    vals[V.theta_max] = th
    vals[V.trolley_decel_max] = -math.inf
    if speed > 1e-9:
        power = y[Y_U] * dy[Y_U] + y[Y_V] * dy[Y_V]
        if lateral:
            power += y[Y_UY] * dy[Y_UY]
        vals[V.trolley_decel_max] = -power / speed / g
    vals[V.rider_decel_max] = -math.inf
    if body_speed > 1e-9:
        # The rider's deceleration along its own path: -(r_p'' . r_p') / |r_p'|, world frame.
        along = ax * ub - az * vb
        if lateral:
            along += ay * yb
        vals[V.rider_decel_max] = -along / body_speed / g
    if lateral:
        lp = P[P_LP]
        n = hanger(th, y[Y_PH])
        vals[V.swing_across_max] = abs(y[Y_PH])
        vals[V.trolley_offset_max] = abs(y[Y_Y])
        vals[V.rider_offset_max] = abs(y[Y_Y] + lp * n[1])
        vals[V.ke_max] = kinetic_energy3(y, P)
        acc = math.sqrt(ax * ax + ay * ay + az * az) / g
        vals[V.accel_lateral_max] = abs(ay) / g
    else:
        vals[V.swing_across_max] = 0.0
        vals[V.trolley_offset_max] = 0.0
        vals[V.rider_offset_max] = 0.0
        vals[V.ke_max] = kinetic_energy(y, P)
        acc = math.sqrt(ax * ax + az * az) / g
        vals[V.accel_lateral_max] = 0.0
    vals[V.sag_max] = y[Y_F] - y[Y_A] * P[P_H] / P[P_SPAN]
    sx, sy, sz = accelerometer((ax, ay, az), th, y[Y_PH] if lateral else 0.0, P[P_G])
    vals[V.accel_x_min] = sx / g
    vals[V.accel_x_max] = sx / g
    vals[V.accel_y_min] = sy / g
    vals[V.accel_y_max] = sy / g
    vals[V.accel_z_min] = sz / g
    vals[V.accel_z_max] = sz / g
    vals[V.accel_max] = acc
    extra[E_AX] = ax / g
    extra[E_AZ] = az / g
    extra[E_AY] = ay / g
    vals[V.onset_rate_max] = -math.inf
    # Structure loads: the cable's force on each support plus the reactions of the devices
    # mounted there, taken to ADD to the cable's pull (an upper bound, docs/model.md): on the
    # lower support in the direction the device pulls the trolley (a braking line redirected
    # to a unit on the tower), on the upper support opposite to it (a line from the top).
    fax, fay, faz, fbx, fby, fbz = support_forces3(y, P)
    sax, say, saz, sbx, sby, sbz = fax, fay, faz, fbx, fby, fbz
    a = y[Y_A]
    first = starts[0]
    for d in range(1, dev.N_DEV):
        first = min(first, starts[d])
    for d in range(dev.N_DEV):
        base = V_DEV + len(DEVICE_PEAKS) * d
        vals[base + VD.stroke_max] = 0.0
        vals[base + VD.force_max] = 0.0
    # Short of the first device every reading is zero: most of a ride costs nothing here.
    if a > first:
        for d in range(dev.N_DEV):
            row = dev.device_row(d, a, y[Y_U], y[Y_V], P)
            base = V_DEV + len(DEVICE_PEAKS) * d
            vals[base + VD.stroke_max] = row[dev.R_X]
            vals[base + VD.force_max] = math.hypot(row[dev.R_FA], row[dev.R_FF])
            mount = P[dev.DEV_MOUNT[d]]
            if mount == MOUNT_LOWER:  # world frame: force on the trolley (F_a, -F_f)
                sbx += row[dev.R_FA]
                sbz -= row[dev.R_FF]
            elif mount == MOUNT_UPPER:
                sax -= row[dev.R_FA]
                saz += row[dev.R_FF]
    vals[V.anchor_a_x_max] = abs(fax)
    vals[V.anchor_a_z_max] = abs(faz)
    vals[V.anchor_b_x_max] = abs(fbx)
    vals[V.anchor_b_z_max] = abs(fbz)
    vals[V.anchor_a_y_max] = abs(fay)
    vals[V.anchor_b_y_max] = abs(fby)
    vals[V.anchor_a_max] = math.sqrt(fax * fax + fay * fay + faz * faz)
    vals[V.anchor_b_max] = math.sqrt(fbx * fbx + fby * fby + fbz * fbz)
    vals[V.structure_a_max] = math.sqrt(sax * sax + say * say + saz * saz)
    vals[V.structure_b_max] = math.sqrt(sbx * sbx + sby * sby + sbz * sbz)
    # An obstacle is a box (a point when its sizes are 0): the clearance is the distance from
    # the rider's centre of mass to the box less ``obstacles.rider_radius`` (negative: a hit).
    x, yy, z = rider_position(y, P)
    for i in range(N_OBST):
        o = OB_SLOTS[i]
        extra[E_OBST + i] = x
        if P[o[0]] == 0.0:
            vals[V_OBST + len(OBSTACLE_PEAKS) * i] = math.inf
            continue
        dx = max(abs(x - P[o[1]]) - 0.5 * P[o[4]], 0.0)
        dyy = max(abs(yy - P[o[2]]) - 0.5 * P[o[5]], 0.0)
        dz = max(abs(z - P[o[3]]) - 0.5 * P[o[6]], 0.0)
        vals[V_OBST + len(OBSTACLE_PEAKS) * i] = (math.sqrt(dx * dx + dyy * dyy + dz * dz)
                                                  - P[P_RIDER_RADIUS])


@njit
def _fold_values(ext, vals, extra):
    """Fold one point's peaks into the peaks so far (and the at-peak values with them)."""
    for i in range(NV):
        slot = PK_SLOT[i]
        if PK_SIGN[i] * vals[i] > PK_SIGN[i] * ext[slot]:
            ext[slot] = vals[i]
            if i == V.accel_max:
                ext[X.accel_x_at_peak] = extra[E_AX]
                ext[X.accel_z_at_peak] = extra[E_AZ]
            elif i >= V_OBST:
                ext[X_CLEAR + XO_N * (i - V_OBST) + XO.clearance_x] = extra[E_OBST + i - V_OBST]


@njit
def fold_sample_point(ext, y, dy, tension, P, starts):
    """Fold the state ``y`` (derivative ``dy``, tension) into the peaks as one point, alone.

    The point's peaks (:func:`_values`) fold as they are, without locating the extremes
    between points (which evaluates :func:`rhs`, one rider's): several riders on one line
    fold their point figures on a grid of their coupled ride.  Returns the rider's
    acceleration there, g: its magnitude and its (x, y, z) components.
    """
    vals = ext[X_BUF:X_BUF + NV]
    extra = ext[X_BUF + NV:X_BUF + N_BUF]
    _values(y, dy, tension, P, starts, vals, extra)
    _fold_values(ext, vals, extra)
    return vals[V.accel_max], extra[E_AX], extra[E_AY], extra[E_AZ]


@njit
def push_step(ext, ring, t0, h, y0, F, U):
    """Keep the step from (t0, y0) of length h (interpolant F, brake input U) in the ring."""
    j = int(ext[X.ring_n]) % N_RING
    nr = ring.shape[0] // N_RING
    m = F.shape[0]
    ring[j * nr:j * nr + m, :] = F
    ring[j * nr + m, :] = y0
    base = X_RING + RING_META * j
    ext[base] = t0
    ext[base + 1] = h
    for i in range(4):
        ext[base + 2 + i] = U[i]
    ext[X.ring_n] += 1.0


@njit
def _kept(ext, back):
    """Return the ring slot of the step ``back`` steps before the newest one (0: it)."""
    return (int(ext[X.ring_n]) - 1 - back) % N_RING


@njit
def _state_at(tau, ext, ring, out):
    """Put the state at time ``tau`` (in a kept step) in ``out``; return its step's slot."""
    n = min(int(ext[X.ring_n]), N_RING)
    j = _kept(ext, 0)
    for back in range(n):
        j = _kept(ext, back)
        if tau >= ext[X_RING + RING_META * j]:
            break
    nr = ring.shape[0] // N_RING
    base = X_RING + RING_META * j
    x = min(1.0, max(0.0, (tau - ext[base]) / ext[base + 1]))
    dense_eval(x, ring[j * nr + nr - 1], ring[j * nr:j * nr + nr - 1], out)
    return j


@njit
def _brake(ext, j):
    """Return the brake input over the kept step ``j`` (a view of ext)."""
    base = X_RING + RING_META * j + 2
    return ext[base:base + 4]


@njit
def _onset(tau, extra, ext, ring, P, S):
    """Return the onset rate of the window ending at ``tau`` (acceleration there in extra).

    -inf for a window that would begin before the ride's first point.
    """
    w = ONSET_WINDOW
    t = tau - w
    if t < ext[X.ride_t0] - 1e-9 * w:
        return -math.inf
    g = G0
    if abs(t - ext[X.pt_t1]) <= 1e-12 * max(1.0, abs(t)):
        # The window begins at the last point (ticks of 10 ms): its acceleration is kept.
        ax, ay, az = ext[X.pt_ax] * g, ext[X.pt_ay] * g, ext[X.pt_az] * g
    else:
        j = _state_at(t, ext, ring, S[2])
        rhs(t, S[2], P, _brake(ext, j), S[3])
        ax, ay, az = rider_acceleration(S[2], S[3], P)
    return math.sqrt((extra[E_AX] * g - ax) ** 2 + (extra[E_AY] * g - ay) ** 2
                     + (extra[E_AZ] * g - az) ** 2) / w / g


@njit
def _fold_bin(ext, x, yy, z, P):
    """Fold the rider's (y, z) at x into its bin of the clearance envelope (both, on an edge)."""
    span = P[P_SPAN]
    if not 0.0 <= x <= span:
        return
    w = span / N_BINS
    k = int(x / w)
    for i in (k - 1, k):
        if 0 <= i < N_BINS and i * w <= x <= (i + 1) * w:
            base = X_ENV + 4 * i
            ext[base + ENV_Y_MIN] = min(ext[base + ENV_Y_MIN], yy)
            ext[base + ENV_Y_MAX] = max(ext[base + ENV_Y_MAX], yy)
            ext[base + ENV_Z_MIN] = min(ext[base + ENV_Z_MIN], z)
            ext[base + ENV_Z_MAX] = max(ext[base + ENV_Z_MAX], z)


@njit
def _fold_bin_at(ext, z, P):
    x, yy, zz = rider_position(z, P)
    _fold_bin(ext, x, yy, zz, P)


@njit
def _held(ext, w, t, hold):
    """Record the window ``w`` as the first at rest if it has lasted ``hold`` by ``t``."""
    start, _, _, a0, t_rest, a_rest = w
    if not math.isfinite(ext[t_rest]) and t - ext[start] >= hold:
        ext[t_rest] = ext[start]
        ext[a_rest] = ext[a0]


@njit
def _window(ext, w, band, hold, zoned, zlo, zhi, t0, h, y0, F, P, xa, aa, xb, ab, out):
    """Advance an at-rest window along a piece of the step over which ``a`` is monotone.

    The window (slots ``w``: start, lo, hi, a0, t, a) restarts where the trolley has moved
    more than ``band`` since it began (located: where ``a`` reaches the band's edge); a window
    ``zoned`` holds only inside [zlo, zhi] (the landing zone) and starts where the trolley
    enters it.  One that lasts ``hold`` seconds is the first time at rest.
    """
    start, lo, hi, a0, _, _ = w
    x, a = xa, aa
    for _ in range(10000):
        if zoned and not zlo <= a <= zhi:
            ext[start] = math.nan
            if a < zlo <= ab:
                edge = zlo
            elif a > zhi >= ab:
                edge = zhi
            else:
                return
            x = root_on(y0, F, G_A, edge, P, x, xb, out)
            a = edge
        if not math.isfinite(ext[start]):
            ext[start] = t0 + x * h
            ext[lo] = ext[hi] = ext[a0] = a
        xe, ae, leaves = xb, ab, False
        if zoned and not zlo <= ab <= zhi:
            edge = zhi if ab > zhi else zlo
            xe = root_on(y0, F, G_A, edge, P, x, xb, out)
            ae, leaves = edge, True
        up = ae > a
        edge = ext[lo] + band if up else ext[hi] - band
        if (up and ae > edge) or (not up and ae < edge):
            xk = root_on(y0, F, G_A, edge, P, x, xe, out)
            _held(ext, w, t0 + xk * h, hold)
            if xk <= x:  # no progress (a band of zero): restart at the piece's end
                xk, edge = xe, ae
            elif (xe - xk) * h < hold:
                # The windows that start and break again before the piece ends last less
                # than the hold: none is at rest; start at the last break directly.
                n = math.ceil(abs(ae - edge) / band) - 1
                if n >= 1:
                    edge += n * band if up else -n * band
                    xk = root_on(y0, F, G_A, edge, P, xk, xe, out)
            ext[start] = t0 + xk * h
            ext[lo] = ext[hi] = ext[a0] = edge
            x, a = xk, edge
            if x >= xb:
                return
            continue
        ext[lo] = min(ext[lo], ae)
        ext[hi] = max(ext[hi], ae)
        _held(ext, w, t0 + xe * h, hold)
        if leaves:
            ext[start] = math.nan
        return


@njit
def _a_piece(ext, t0, h, y0, F, P, xa, aa, xb, ab, out):
    """Fold a piece of the step over which the trolley's ``a`` is monotone, from xa to xb."""
    if ab > ext[X.a_max]:
        ext[X.a_max] = ab
        ext[X.a_min_after] = ab
    else:
        ext[X.a_min_after] = min(ext[X.a_min_after], ab)
    if not math.isfinite(ext[X.pass_time]):
        span = P[P_SPAN]
        # A run stopped at the located arrival ends a rounding error from ``span``; beyond
        # 1e-9 of the span it has passed.
        if ab > span * (1.0 + 1e-9):
            if math.isfinite(ext[X.t_arrival]):  # located by the integrator, to its accuracy
                ext[X.pass_time] = ext[X.t_arrival]
                ext[X.pass_speed] = ext[X.v_arrival]
                ext[X.pass_speed_trolley] = ext[X.v_arrival_trolley]
                ext[X.pass_side] = PASSED_LOWER
            else:
                _passed(ext, t0, h, y0, F, P, xa, xb, span, PASSED_LOWER, out)
        elif ab < 0.0:
            _passed(ext, t0, h, y0, F, P, xa, xb, 0.0, PASSED_UPPER, out)
    hold = P[P_HOLD]
    band = P[P_REST] * hold
    _window(ext, W_REST, band, hold, False, 0.0, 0.0, t0, h, y0, F, P, xa, aa, xb, ab, out)
    lo, hi = P[P_LZ_START], P[P_LZ_END]
    if hi > lo:
        _window(ext, W_LANDING, band, hold, True, lo, hi, t0, h, y0, F, P, xa, aa, xb, ab,
                out)
    else:
        ext[X.landing_start] = math.nan


@njit
def _passed(ext, t0, h, y0, F, P, xa, xb, edge, side, out):
    """Record the first time the trolley goes beyond a support (located in the step)."""
    x = root_on(y0, F, G_A, edge, P, xa, xb, out)
    v = velocities(out, P)
    ext[X.pass_time] = t0 + x * h
    ext[X.pass_speed] = v[2]
    ext[X.pass_speed_trolley] = v[0]
    ext[X.pass_side] = side


@njit
def _crosses(g0, g1):
    return (g0 < 0.0) != (g1 < 0.0) and g0 != 0.0 and g1 != 0.0


@njit
def fold_path(ext, t0, h, y0, F, x_end, y_end, P, out):
    """Fold what follows the path over the step from (t0, y0), of length h, to x_end of it.

    ``F`` is the step's interpolant, ``y_end`` the state at its end (x_end), ``out`` scratch.
    The trolley's position along the line in pieces over which it is monotone (split where
    ``u`` changes sign): the furthest position and the rollback, passing a support, the
    at-rest windows.  The rider's centre of mass in pieces monotone in x: each edge of the
    envelope's bins it crosses, and its highest and lowest points (where its vertical
    velocity, or across the line its lateral one, changes sign) into their bins.
    """
    xa, aa = 0.0, y0[Y_A]
    if _crosses(y0[Y_U], y_end[Y_U]):
        xr = root_on(y0, F, G_U, 0.0, P, 0.0, x_end, out)
        ar = out[Y_A]
        _a_piece(ext, t0, h, y0, F, P, xa, aa, xr, ar, out)
        xa, aa = xr, ar
    _a_piece(ext, t0, h, y0, F, P, xa, aa, x_end, y_end[Y_A], out)
    # The clearance envelope.
    v0 = rider_velocity(y0, P)
    v1 = rider_velocity(y_end, P)
    for kind, g0, g1 in ((G_RIDER_VZ, v0[2], v1[2]), (G_RIDER_VY, v0[1], v1[1])):
        if _crosses(g0, g1):
            root_on(y0, F, kind, 0.0, P, 0.0, x_end, out)
            _fold_bin_at(ext, out, P)
    xa, pa = 0.0, rider_position(y0, P)[0]
    xb, pb = x_end, rider_position(y_end, P)[0]
    if _crosses(v0[0], v1[0]):
        xr = root_on(y0, F, G_RIDER_VX, 0.0, P, 0.0, x_end, out)
        pr = rider_position(out, P)[0]
        _fold_bin_at(ext, out, P)
        _edges(ext, y0, F, P, xa, pa, xr, pr, out)
        xa, pa = xr, pr
    _edges(ext, y0, F, P, xa, pa, xb, pb, out)
    _fold_bin_at(ext, y_end, P)


@njit
def _edges(ext, y0, F, P, xa, pa, xb, pb, out):
    """Fold the rider where it crosses the bins' edges on a piece monotone in its x."""
    w = P[P_SPAN] / N_BINS
    lo, hi = min(pa, pb), max(pa, pb)
    k0 = max(1, int(math.floor(lo / w)) + 1)
    k1 = min(N_BINS - 1, int(math.ceil(hi / w)) - 1)
    for k in range(k0, k1 + 1):
        edge = k * w
        if lo < edge < hi:
            root_on(y0, F, G_RIDER_X, edge, P, xa, xb, out)
            _, yy, z = rider_position(out, P)
            _fold_bin(ext, edge, yy, z, P)


@njit
def _point_at(tau, ext, ring, P, starts, S, vals, extra, onset):
    """Evaluate and fold the point of the ride at time ``tau`` (in a kept step)."""
    j = _state_at(tau, ext, ring, S[0])
    tension = rhs(tau, S[0], P, _brake(ext, j), S[1])
    _values(S[0], S[1], tension, P, starts, vals, extra)
    if onset:
        vals[V.onset_rate_max] = _onset(tau, extra, ext, ring, P, S)
    _fold_values(ext, vals, extra)


@njit
def _refine(i, a, b, ext, ring, P, starts, S, vals, extra):
    """Locate the extreme of peak ``i`` over the times [a, b] (Brent's bounded search).

    Every point evaluated is a point of the ride: all peaks fold it.
    """
    s = PK_SIGN[i]
    onset = i == V.onset_rate_max
    width = b - a
    gm = 0.5 * (3.0 - math.sqrt(5.0))
    xtol = AT_PEAK_XTOL if i == V.accel_max or i >= V_OBST else PEAK_XTOL
    sqrt_eps = 1.5e-8 if xtol > 1e-7 else 1e-10
    lo, hi = 0.0, 1.0
    fulc = lo + gm * (hi - lo)
    nfc = xf = fulc
    rat = e = 0.0
    _point_at(a + xf * width, ext, ring, P, starts, S, vals, extra, onset)
    fx = -s * vals[i]
    ffulc = fnfc = fx
    xm = 0.5 * (lo + hi)
    tol1 = sqrt_eps * abs(xf) + xtol / 3.0
    tol2 = 2.0 * tol1
    for _ in range(60):
        if abs(xf - xm) <= tol2 - 0.5 * (hi - lo):
            break
        golden = True
        if abs(e) > tol1:
            golden = False
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            p = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            r = e
            e = rat
            if abs(p) < abs(0.5 * q * r) and p > q * (lo - xf) and p < q * (hi - xf):
                rat = p / q
                x = xf + rat
                if x - lo < tol2 or hi - x < tol2:
                    rat = tol1 if xm >= xf else -tol1
            else:
                golden = True
        if golden:
            e = (lo - xf) if xf >= xm else (hi - xf)
            rat = gm * e
        step = max(abs(rat), tol1)
        x = xf + (step if rat >= 0.0 else -step)
        _point_at(a + x * width, ext, ring, P, starts, S, vals, extra, onset)
        fu = -s * vals[i]
        if not math.isfinite(fu):
            fu = math.inf
        if fu <= fx:
            if x >= xf:
                lo = xf
            else:
                hi = xf
            fulc, ffulc = nfc, fnfc
            nfc, fnfc = xf, fx
            xf, fx = x, fu
        else:
            if x < xf:
                lo = x
            else:
                hi = x
            if fu <= fnfc or nfc == xf:
                fulc, ffulc = nfc, fnfc
                nfc, fnfc = x, fu
            elif fu <= ffulc or fulc == xf or fulc == nfc:
                fulc, ffulc = x, fu
        xm = 0.5 * (lo + hi)
        tol1 = sqrt_eps * abs(xf) + xtol / 3.0
        tol2 = 2.0 * tol1


@njit
def _level_crossing(x0, x1, level, t0, h, y0, F, U, P, S):
    """Return where in [x0, x1] of the step the rider's acceleration crosses ``level`` (g)."""
    lo, hi = x0, x1
    g_lo = _accel_at(lo, level, t0, h, y0, F, U, P, S)
    g_hi = _accel_at(hi, level, t0, h, y0, F, U, P, S)
    x = hi
    side = 0
    for _ in range(100):
        if g_hi == g_lo or hi - lo < 1e-13:
            break
        x = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        g = _accel_at(x, level, t0, h, y0, F, U, P, S)
        if g == 0.0:
            break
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
    return x


@njit
def _accel_at(x, level, t0, h, y0, F, U, P, S):
    dense_eval(x, y0, F, S[0])
    rhs(t0 + x * h, S[0], P, U, S[1])
    ax, ay, az = rider_acceleration(S[0], S[1], P)
    return math.sqrt(ax * ax + ay * ay + az * az) / G0 - level


@njit
def _state_extreme(comp, ext, ring, x_end, y1, P, starts, S, vals, extra, two):
    """Locate the extreme of a peak that is a state component where its rate crosses 0.

    ``comp`` is the component whose rate is the component STATE_RATE[comp] (theta and
    omega, f and v ...): its root in the dense output of this step or the last is the
    extreme; the point there folds.  False if the rate does not change sign over them.
    """
    rate = STATE_RATE[comp]
    nr = ring.shape[0] // N_RING
    j, k = _kept(ext, 0), _kept(ext, 1)
    y0, F = ring[j * nr + nr - 1], ring[j * nr:j * nr + nr - 1]
    py0, pF = ring[k * nr + nr - 1], ring[k * nr:k * nr + nr - 1]
    r0 = py0[rate] if two else y0[rate]
    r1, r2 = y0[rate], y1[rate]
    if (r1 < 0.0) != (r2 < 0.0) and r1 != 0.0:
        x = root_on(y0, F, G_STATE + rate, 0.0, P, 0.0, x_end, S[0])
        base = X_RING + RING_META * j
    elif two and (r0 < 0.0) != (r1 < 0.0) and r0 != 0.0:
        x = root_on(py0, pF, G_STATE + rate, 0.0, P, 0.0, 1.0, S[0])
        base = X_RING + RING_META * k
    else:
        return False
    _point_at(ext[base] + x * ext[base + 1], ext, ring, P, starts, S, vals, extra, False)
    return True


@njit
def fold_point(ext, ring, x_end, t1, y1, dy1, tension1, warm, P, U, starts, S):
    """Fold the point (t1, y1) at the fraction x_end of the newest kept step (the ring's).

    The time above the acceleration level since the last point (its crossings located),
    then the local extremes of the last point (between the points before and after it) that
    could beat the peaks so far, located by :func:`_refine` in this step and the last one,
    then the point itself.  ``U`` is the brake input over the step, ``S`` four rows of
    scratch.  ``dy1`` and ``tension1`` are the right-hand side there and ``warm`` the cable's
    warm start after it (the anchors read it), from the integrator's step; a ``dy1`` of NaN
    asks for them again.  The integrator calls it after :func:`push_step` and
    :func:`fold_path`.
    """
    nr = ring.shape[0] // N_RING
    j = _kept(ext, 0)
    y0, F = ring[j * nr + nr - 1], ring[j * nr:j * nr + nr - 1]
    t0, h = ext[X_RING + RING_META * j], ext[X_RING + RING_META * j + 1]
    cur = ext[X_BUF:X_BUF + NV]
    cur_extra = ext[X_BUF + NV:X_BUF + N_BUF]
    vals = ext[X_BUF + N_BUF:X_BUF + N_BUF + NV]
    extra = ext[X_BUF + N_BUF + NV:X_BUF + 2 * N_BUF]
    if math.isnan(dy1[0]):
        tension = rhs(t1, y1, P, U, S[1])
    else:
        tension = tension1
        S[1, :] = dy1
        P[P_WARM:P_WARM + warm.shape[0]] = warm
    _values(y1, S[1], tension, P, starts, cur, cur_extra)
    cur[V.onset_rate_max] = _onset(t1, cur_extra, ext, ring, P, S)
    pv1 = ext[X_PV1:X_PV1 + NV]
    pv2 = ext[X_PV2:X_PV2 + NV]
    # The time above the level, between the crossings of the level in the step.
    level = P[P_LEVEL]
    acc0, acc1 = pv1[V.accel_max], cur[V.accel_max]
    if (acc0 > level) != (acc1 > level):
        xc = _level_crossing(0.0, x_end, level, t0, h, y0, F, U, P, S)
        ext[X.time_above_level] += (x_end - xc) * h if acc1 > level else xc * h
    elif acc1 > level:
        ext[X.time_above_level] += t1 - t0
    # The local extremes at the last point.
    t_last = ext[X.pt_t1]
    two = ext[X.pt_n] >= 2.0 and ext[X.ring_n] >= 2.0
    a = ext[X.pt_t2] if two else t_last
    for i in range(NV):
        s = PK_SIGN[i]
        g1 = s * pv1[i]
        if not math.isfinite(g1):
            continue
        g2 = s * cur[i]
        if two:
            g0 = s * pv2[i]
            if g1 < g0 or g1 < g2 or (g1 == g0 and g1 == g2):
                continue
            # A smooth maximum between the neighbours exceeds g1 by less than the larger
            # drop to a neighbour (a parabola's by a quarter of it at most).
            if not g1 + max(g1 - g0, g1 - g2) > s * ext[PK_SLOT[i]]:
                continue
        else:  # the ride's first point: a peak at the start, or in the first step
            if g1 < g2 or not g1 + (g1 - g2) > s * ext[PK_SLOT[i]]:
                continue
        comp = STATE_OF[i]
        if comp >= 0 and _state_extreme(comp, ext, ring, x_end, y1, P, starts, S, vals, extra,
                                        two):
            continue
        _refine(i, a, t1, ext, ring, P, starts, S, vals, extra)
    _fold_values(ext, cur, cur_extra)
    pv2[:] = pv1
    pv1[:] = cur
    ext[X.pt_t2] = t_last
    ext[X.pt_t1] = t1
    ext[X.pt_ax], ext[X.pt_az], ext[X.pt_ay] = cur_extra[E_AX], cur_extra[E_AZ], cur_extra[E_AY]
    ext[X.pt_n] = min(ext[X.pt_n] + 1.0, 2.0)


@njit
def start(ext, t, y, dy, tension, P, starts):
    """Fold the first point of a ride at ``t`` (a reset, or a new entry speed)."""
    vals = ext[X_BUF:X_BUF + NV]
    extra = ext[X_BUF + NV:X_BUF + N_BUF]
    _values(y, dy, tension, P, starts, vals, extra)
    _fold_values(ext, vals, extra)
    ext[X_PV1:X_PV1 + NV] = vals
    ext[X.pt_t1] = t
    ext[X.pt_ax], ext[X.pt_az], ext[X.pt_ay] = extra[E_AX], extra[E_AZ], extra[E_AY]
    ext[X.pt_n] = 1.0
    ext[X.ring_n] = 0.0
    ext[X.ride_t0] = t
    ext[X.a_max] = y[Y_A]
    ext[X.a_min_after] = y[Y_A]
    _fold_bin_at(ext, y, P)
