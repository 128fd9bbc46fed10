"""Everything a step publishes, read out of the state in one compiled call.

:func:`read` fills one float array (the ``O_*`` slots below) from the simulator's arrays: the
state in the ROS world frame (:func:`world_values`, which :meth:`State.world` reads too), the
cable tension and the applied brake force, the anchors' forces, the rider's acceleration,
the wind, the rider's pose in the trolley's frame (/tf) and every device's stroke, power
and force.  The per-step messages are patched from this array
(:mod:`slide_sim.messages.state`, :meth:`slide_sim.recording.cdr.Template.of_step`);
in Python the same read would cost more in calls than in arithmetic.

World frame (REP 103, z up): x = a toward the lower support, y lateral, z = -f.
"""

import math
import sys

from slide_sim.core import catenary as cat
from slide_sim.core import devices as dev
from slide_sim.core import dynamics as dyn
from slide_sim.core._jit import njit
from slide_sim.core.cable_readout import planar_support_forces
from slide_sim.core.wind import wind_at

# The slots of the read-out array. World (25): the trolley's position, velocity and
# orientation (x, y, z, w); the body's position, velocity, orientation and angular velocity;
# the swing angle theta and the lateral angle phi.
O_TROLLEY_POS, O_TROLLEY_VEL, O_TROLLEY_Q = 0, 3, 6
O_BODY_POS, O_BODY_VEL, O_BODY_Q, O_BODY_OMEGA = 10, 13, 16, 20
O_SWING, O_LATERAL = 23, 24
N_WORLD = 25
# The world vectors in the order of state.World's fields: (first slot, length).
WORLD_VECTORS = ((O_TROLLEY_POS, 3), (O_TROLLEY_VEL, 3), (O_TROLLEY_Q, 4), (O_BODY_POS, 3),
                 (O_BODY_VEL, 3), (O_BODY_Q, 4), (O_BODY_OMEGA, 3))
O_TENSION, O_BRAKE = 25, 26       # N: the cable tension, the brake force applied
O_UPPER, O_LOWER = 27, 30         # N: the cable's force on each support (x, y, z)
O_ACCEL = 33                      # m/s^2: the rider's (body's) acceleration (x, y, z)
O_WIND = 36                       # m/s: the wind the rider meets (x, y, z)
O_RIDER_POS, O_RIDER_Q = 39, 42   # the rider's pose in the trolley's frame (/tf)
# /tf's two transforms, 7 floats each: world -> trolley, trolley -> rider.
TF_SLOTS = (*range(O_TROLLEY_POS, O_TROLLEY_POS + 3), *range(O_TROLLEY_Q, O_TROLLEY_Q + 4),
            *range(O_RIDER_POS, O_RIDER_POS + 3), *range(O_RIDER_Q, O_RIDER_Q + 4))
O_ZERO = 46                       # always 0.0 (the messages' unused torques and rates)
O_DEVICES = 47                    # per device of devices.DEVICE_NAMES: stroke, power, force
N_OUT = O_DEVICES + 3 * dev.N_DEV


@njit
def _two_product(x, y):
    """Return ``(p, e)`` with ``p = fl(x * y)`` and ``p + e == x * y`` exactly (Dekker)."""
    p = x * y
    t = x * 134217729.0  # Veltkamp's split: 2**27 + 1
    xh = t - (t - x)
    xl = x - xh
    t = y * 134217729.0
    yh = t - (t - y)
    yl = y - yh
    return p, ((xh * yh - p) + xh * yl + xl * yh) + xl * yl


_DBL_MIN = sys.float_info.min


@njit
def hypot(a, b):
    """``sqrt(a*a + b*b)`` as CPython's ``math.hypot`` computes it, to the same bits.

    numba's hypot differs from CPython's in the last bit for about 1 pair in 200, which
    would change the recorded trolley orientation from one version to the next (and a
    recording made before would no longer reproduce to the bit). CPython's algorithm
    (Modules/mathmodule.c, ``vector_norm``): the squares scaled by a power of two, as exact
    double-length products, summed with compensation, then one differential correction.
    Checked against ``math.hypot`` in the tests: the same bits wherever the larger magnitude
    is a normal double; two subnormals (below 2.2e-308) may differ in their last bit.
    """
    x, y = abs(a), abs(b)
    biggest = max(x, y)
    if biggest == 0.0 or not biggest < math.inf or a != a or b != b:
        return math.hypot(a, b)
    exponent = math.frexp(biggest)[1]
    tiny = 1.0
    if exponent < -1023:  # subnormal: ldexp(1.0, -exponent) would overflow; CPython rescales
        x, y, tiny = x / _DBL_MIN, y / _DBL_MIN, _DBL_MIN
        exponent = math.frexp(biggest / _DBL_MIN)[1]
    scale = math.ldexp(1.0, -exponent)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (x * scale, y * scale):
        hi, lo = _two_product(v, v)
        total = csum + hi
        frac2 += (csum - total) + hi
        csum = total
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _two_product(-h, h)
    total = csum + hi
    frac2 += (csum - total) + hi
    csum = total
    frac1 += lo
    h += (csum - 1.0 + (frac1 + frac2)) / (2.0 * h)
    return tiny * (h / scale)


@njit
def _qmul(x1, y1, z1, w1, x2, y2, z2, w2):
    return (w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2)


@njit
def path_pitch(a, f, span, h):
    """Pitch of the path tangent at the trolley (rad, about +y, positive nose down).

    The tangent is perpendicular to the cable force (the bisector of the two cable
    directions, the normal of the ellipse the trolley rides), pointing toward the lower
    support; on the straight chord the two unit vectors cancel and the chord gives it.
    """
    l1 = hypot(a, f)
    l2 = hypot(span - a, h - f)
    l1 = l1 if l1 != 0.0 else 1.0
    l2 = l2 if l2 != 0.0 else 1.0
    na, nf = -a / l1 + (span - a) / l2, -f / l1 + (h - f) / l2
    if abs(na) + abs(nf) < 1e-12:
        ta, tf = span, h
    elif nf >= 0.0:
        ta, tf = nf, -na
    else:
        ta, tf = -nf, na
    return math.atan2(tf, ta)


@njit
def _set3(out, o, x, y, z):
    out[o] = x
    out[o + 1] = y
    out[o + 2] = z


@njit
def _set4(out, o, q):
    out[o] = q[0]
    out[o + 1] = q[1]
    out[o + 2] = q[2]
    out[o + 3] = q[3]


@njit
def world_values(y, P, out):
    """Write the state in the world frame into ``out[:N_WORLD]`` (the ``O_*`` world slots).

    The trolley's orientation has its x axis along the path tangent (toward the lower
    support), the body's rotates its -z axis onto the hanger (from the attachment to the
    centre of mass); the body's angular velocity is that rotation's rate, world frame.
    Planar model: rotations about +y by an angle alpha are (0, sin(alpha / 2), 0,
    cos(alpha / 2)); the body's is by -theta (theta > 0 swings toward +x). The 3D model:
    docs/model.md, "The line in 3D".
    """
    span, h, lp = P[dyn.P_SPAN], P[dyn.P_H], P[dyn.P_LP]
    a, f, th = y[dyn.Y_A], y[dyn.Y_F], y[dyn.Y_TH]
    u, v, om = y[dyn.Y_U], y[dyn.Y_V], y[dyn.Y_OM]
    if y.shape[0] <= dyn.N_Y:
        st, ct = math.sin(th), math.cos(th)
        pitch = path_pitch(a, f, span, h)
        _set3(out, O_TROLLEY_POS, a, 0.0, -f)
        _set3(out, O_TROLLEY_VEL, u, 0.0, -v)
        _set4(out, O_TROLLEY_Q, (0.0, math.sin(0.5 * pitch), 0.0, math.cos(0.5 * pitch)))
        _set3(out, O_BODY_POS, a + lp * st, 0.0, -(f + lp * ct))
        # The body's velocity: the trolley's plus the swing's (state.body_velocity).
        _set3(out, O_BODY_VEL, u + lp * ct * om, 0.0, -(v - lp * st * om))
        _set4(out, O_BODY_Q, (0.0, math.sin(0.5 * -th), 0.0, math.cos(0.5 * -th)))
        _set3(out, O_BODY_OMEGA, 0.0, -om, 0.0)
        out[O_SWING] = th
        out[O_LATERAL] = 0.0
        return
    yl, ph, oph = y[dyn.Y_Y], y[dyn.Y_PH], y[dyn.Y_OPH]
    n = dyn.hanger(th, ph)
    ub, yb, vb = dyn.body_velocity3(y, P)
    # The path tangent: the chord's direction, less its part along the cable force (the
    # normal of the spheroid the trolley rides); yaw then pitch, no roll.
    l1 = math.sqrt(a * a + yl * yl + f * f)
    l2 = math.sqrt((span - a) ** 2 + yl * yl + (h - f) ** 2)
    l1 = l1 if l1 != 0.0 else 1.0
    l2 = l2 if l2 != 0.0 else 1.0
    nx, ny, nz = -a / l1 + (span - a) / l2, -yl / l1 - yl / l2, f / l1 - (h - f) / l2
    chord = hypot(span, h)
    cx, cy, cz = span / chord, 0.0, -h / chord
    norm = math.sqrt(nx * nx + ny * ny + nz * nz)
    if norm > 1e-12:
        nx, ny, nz = nx / norm, ny / norm, nz / norm
        dot = cx * nx + cy * ny + cz * nz
        cx, cy, cz = cx - dot * nx, cy - dot * ny, cz - dot * nz
    yaw = math.atan2(cy, cx)
    pitch = math.atan2(-cz, hypot(cx, cy))
    _set3(out, O_TROLLEY_POS, a, yl, -f)
    _set3(out, O_TROLLEY_VEL, u, y[dyn.Y_UY], -v)
    _set4(out, O_TROLLEY_Q, _qmul(0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw),
                                  0.0, math.sin(0.5 * pitch), 0.0, math.cos(0.5 * pitch)))
    _set3(out, O_BODY_POS, a + lp * n[0], yl + lp * n[1], -(f + lp * n[2]))
    _set3(out, O_BODY_VEL, ub, yb, -vb)
    # The body: R = R_y(-theta) R_x(phi) in the world frame; its rate (phi' cos theta,
    # -theta', phi' sin theta).
    _set4(out, O_BODY_Q, _qmul(0.0, math.sin(0.5 * -th), 0.0, math.cos(0.5 * -th),
                               math.sin(0.5 * ph), 0.0, 0.0, math.cos(0.5 * ph)))
    _set3(out, O_BODY_OMEGA, oph * math.cos(th), -om, oph * math.sin(th))
    out[O_SWING] = th
    out[O_LATERAL] = ph


@njit
def relative_pose(px, py, pz, qx, qy, qz, qw, bx, by, bz, rx, ry, rz, rw):
    """Return the pose ``(b, r)`` in the frame of the pose ``(p, q)``: 7 floats (xyz, xyzw).

    The translation is ``b - p`` rotated by the inverse of ``q``, the rotation ``q^-1 r``
    (unit quaternions): the ``trolley -> rider`` transform of /tf (``recording/tf.py``).
    """
    # v' = q^-1 (v, 0) q, with q^-1 = (-qx, -qy, -qz, qw).
    vx, vy, vz = bx - px, by - py, bz - pz
    ix, iy, iz, iw = -qx, -qy, -qz, qw
    ax, ay, az, aw = _qmul(ix, iy, iz, iw, vx, vy, vz, 0.0)
    lx, ly, lz, _ = _qmul(ax, ay, az, aw, -ix, -iy, -iz, iw)
    ox, oy, oz, ow = _qmul(ix, iy, iz, iw, rx, ry, rz, rw)
    return lx, ly, lz, ox, oy, oz, ow


@njit
def read(t, y, dy, P, U, tension, ws, readings, out):
    """Fill ``out`` (``N_OUT`` floats, the ``O_*`` slots) with everything a step publishes.

    ``dy`` is the derivative at the state (the rider's acceleration), ``tension`` the cable's
    now, ``ws`` a scratch of ``catenary.N_WARM`` and ``readings`` the devices' (N_DEV, N_R)
    scratch. Returns False if the cable could not be solved (``out``'s forces are then 0).
    """
    world_values(y, P, out)
    out[O_TENSION] = tension
    out[O_BRAKE] = U[dyn.U_F0]
    if y.shape[0] > dyn.N_Y:
        ok, forces = True, dyn.support_forces3(y, P)
    else:
        for i in range(cat.N_WARM):
            ws[i] = P[dyn.P_WARM + i]
        ok, forces = planar_support_forces(y, P, ws)
    _set3(out, O_UPPER, forces[0], forces[1], forces[2])
    _set3(out, O_LOWER, forces[3], forces[4], forces[5])
    ax, ay, az = dyn.rider_acceleration(y, dy, P)
    _set3(out, O_ACCEL, ax, ay, az)
    wa, wy, wf = wind_at(t, P, dyn.P_WIND_BLOCK)
    _set3(out, O_WIND, wa, wy, -wf)
    p, q, b, r = O_TROLLEY_POS, O_TROLLEY_Q, O_BODY_POS, O_BODY_Q
    rider = relative_pose(out[p], out[p + 1], out[p + 2], out[q], out[q + 1], out[q + 2],
                          out[q + 3], out[b], out[b + 1], out[b + 2], out[r], out[r + 1],
                          out[r + 2], out[r + 3])
    _set3(out, O_RIDER_POS, rider[0], rider[1], rider[2])
    _set4(out, O_RIDER_Q, (rider[3], rider[4], rider[5], rider[6]))
    out[O_ZERO] = 0.0
    dev.device_readings(y[dyn.Y_A], y[dyn.Y_U], y[dyn.Y_V], P, readings)
    for d in range(dev.N_DEV):
        o = O_DEVICES + 3 * d
        out[o] = readings[d, dev.R_X]
        out[o + 1] = readings[d, dev.R_PD]
        out[o + 2] = readings[d, dev.R_FA]
    return ok
