"""Equations of motion of a trolley on an elastic cable carrying a rigid-body pendulum.

Implements ``M(theta) q'' = Q`` of ``docs/model.md`` (the general form of the paper's (1), (10),
(16)-(18)) with ``q = (a, f, theta)``.  All kernels are numba-compiled scalar code over two
packed arrays, so that one right-hand-side evaluation costs well under a microsecond.

State vector ``y`` (float64[7])

=====  ==========  =======  ================================================================
index  symbol      unit     meaning
=====  ==========  =======  ================================================================
0      a           m        horizontal position of the trolley, from the upper support
1      f           m        vertical position of the trolley, DOWNWARD from the upper support
2      theta       rad      pendulum angle from the downward vertical (+ swings toward +a)
3      u = a'      m/s      horizontal velocity
4      v = f'      m/s      vertical velocity (positive downward)
5      omega       rad/s    pendulum angular velocity (Y_OM)
6      W           J        work done against all non-conservative forces since the start
                             (Y_WORK)
=====  ==========  =======  ================================================================

``E(y) + W`` is conserved exactly by the equations; its drift measures the integration error.

Packed parameters ``P`` (float64[N_P], from :func:`pack`) and the input ``U`` (float64[4]):
``U = (F0, F_cmd, tau, t0)``, the brake force at ``t0``, the commanded force held over the
step, and the actuator time constant; the actuator lag is solved exactly (see ``brake_force``).
After its ``N_P`` table slots ``P`` carries the catenary's warm start (``P_WARM``).
"""

import math

import numpy as np

from slide_sim.core import catenary as cat
from slide_sim.core import catenary3 as cat3
from slide_sim.core import devices as dev
from slide_sim.core import installation, slots, wind
from slide_sim.core._jit import njit
from slide_sim.core.slots import N_P, SLOT

# The packed parameter array P and its slots (see ``slots``); re-exported here.
P_SPAN = SLOT['cable.span']
P_H = SLOT['cable.height_difference']
P_LEN = SLOT['cable.length']
P_EA = SLOT['cable.axial_stiffness']
P_M = SLOT['body.mass']
P_LP = SLOT['body.pendulum_length']
P_K = SLOT['body.radius_of_gyration']
P_MT = SLOT['trolley.mass']
P_G = SLOT['gravity']
P_ROLL = SLOT['resistance.rolling']
P_VISC = SLOT['resistance.viscous']
P_CDA = SLOT['resistance.drag_area']
P_RHO = SLOT['resistance.air_density']
P_EPS = SLOT['resistance.smoothing_speed']
# Cable with weight: mu > 0 switches cable_force for the catenary (catenary.py),
# whose warm start lives in P after the table's slots.
P_MU = SLOT['cable.mass_per_length']
P_WARM = N_P

# Indices into the state vector y.
Y_A, Y_F, Y_TH, Y_U, Y_V, Y_OM, Y_WORK = range(7)
N_Y = 7
# The line in 3D: the lateral degrees of freedom follow the planar ones, so that a
# planar run keeps its layout (and its results) and a 3D run appends: the trolley's lateral
# position y, the rider's lateral swing phi, and their rates.
Y_Y, Y_PH, Y_UY, Y_OPH = range(7, 11)
N_Y3 = 11
# After the catenary's warm start: the crosswind's load on a cable with weight (the mean wind,
# or with an EOG the gust's peak on it: wind.cable_load), N per metre across the line
# (catenary3), then the wind's block (core/wind.py).
P_CABLE_Q = P_WARM + cat.N_WARM
P_WIND_BLOCK = P_CABLE_Q + 1
P_SIDE = SLOT['resistance.side_drag_area']

# Indices into the brake input U.
U_F0, U_CMD, U_TAU, U_T0 = range(4)
N_U = 4


def pack(params) -> np.ndarray:
    """Pack a :class:`slide_sim.core.params.Params` into the array the kernels read.

    The table's slots (:func:`slots.pack`), except that ``cable.length`` holds the
    unstretched length at the ride temperature, from the installation
    (``installation.unstretched_length``; the value itself at the defaults); the catenary's
    warm start (cold) follows the table's slots, then the cable's wind load
    (``wind.cable_load``) and the wind's block (``wind.block``).
    """
    packed = slots.pack(params)
    packed[P_LEN] = installation.unstretched_length(params)
    return np.concatenate((packed, cat.cold_warm_start(), [wind.cable_load(params)],
                           wind.block(params)))


@njit
def cable_force(a, f, P):
    """Cable tension and force on the trolley at (a, f), in vector form (model.md).

    Returns ``(T, F_a, F_f, L1, L2, e)`` with ``e = L1 + L2 - L`` the elongation and
    ``T = EA/L * max(e, 0)``: a slack cable carries nothing.  The force is
    ``T * ((A - r)/L1 + (B - r)/L2)``, which generalises unchanged to a lateral dimension.
    """
    d1a = -a
    d1f = -f
    d2a = P[P_SPAN] - a
    d2f = P[P_H] - f
    l1 = math.sqrt(d1a * d1a + d1f * d1f)
    l2 = math.sqrt(d2a * d2a + d2f * d2f)
    e = l1 + l2 - P[P_LEN]
    if e <= 0.0:
        return 0.0, 0.0, 0.0, l1, l2, e
    tension = P[P_EA] / P[P_LEN] * e
    # At a support itself the direction to it is undefined; its unit vector drops out.
    inv1 = 1.0 / l1 if l1 > 0.0 else 0.0
    inv2 = 1.0 / l2 if l2 > 0.0 else 0.0
    fa = tension * (d1a * inv1 + d2a * inv2)
    ff = tension * (d1f * inv1 + d2f * inv2)
    return tension, fa, ff, l1, l2, e


@njit
def brake_force(t, U):
    """Brake force at time t: first-order lag toward the command held since U[U_T0]."""
    tau = U[U_TAU]
    if tau <= 0.0:
        return U[U_CMD]
    return U[U_CMD] + (U[U_F0] - U[U_CMD]) * math.exp(-(t - U[U_T0]) / tau)


@njit
def rhs(t, y, P, U, dy):
    """Write ``dy/dt`` into ``dy`` and return the cable tension (planar, or 3D: ``rhs3``).

    Resistance at the trolley: the brake force and rolling friction (coefficient times the
    cable's normal force |F_cable|) act along ``-v / sqrt(|v|^2 + eps^2)``, a smooth stand-in
    for ``-v/|v|`` that stays bounded at rest; viscous damping acts along ``-v``.  Air drag
    ``-1/2 rho CdA |w| w`` acts at the body's centre of mass, with ``w`` its velocity relative
    to the wind.
    """
    if y.shape[0] > N_Y:
        return rhs3(t, y, P, U, dy)
    a, f, th = y[Y_A], y[Y_F], y[Y_TH]
    u, v, om = y[Y_U], y[Y_V], y[Y_OM]
    m, lp, k, mt, g = P[P_M], P[P_LP], P[P_K], P[P_MT], P[P_G]
    mtot = m + mt

    if P[P_MU] > 0.0:
        tension, fa, ff = cat.trolley_force(a, f, P[P_SPAN], P[P_H], P[P_LEN], P[P_EA],
                                            P[P_MU] * g, P, P_WARM)
    else:
        tension, fa, ff, _, _, _ = cable_force(a, f, P)

    # Resistance at the trolley.
    eps = P[P_EPS]
    coulomb = brake_force(t, U) + P[P_ROLL] * math.sqrt(fa * fa + ff * ff)
    denom = math.sqrt(u * u + v * v + eps * eps)
    # At rest with eps**2 underflowing, the direction is undefined: the smoothed force is 0.
    c_lin = (coulomb / denom if denom > 0.0 else 0.0) + P[P_VISC]
    ra = -c_lin * u
    rf = -c_lin * v

    # Body centre of mass velocity and the drag acting there.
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

    # Braking devices and the end stop (devices.py): all off unless a scenario sets them.
    da, df, dpow = dev.device_totals(a, u, v, P)

    q1 = fa + ra + ga + da + m * lp * om * om * s
    q2 = mtot * g + ff + rf + gf + df + m * lp * om * om * c
    if lp > 0.0:
        q3 = -m * g * lp * s + lp * (ga * c - gf * s)
        mc = m * lp * c
        ms = m * lp * s
        # Schur complement of the 2x2 translational block; > 0 when m_t > 0 or k > 0.
        det = m * k * k + m * lp * lp * mt / mtot
        # det > 0 for validated parameters; only an underflow could make it 0 (then: NaN,
        # which the integrator reports as a non-finite state instead of raising here).
        thdd = (q3 - (mc * q1 - ms * q2) / mtot) / det if det > 0.0 else math.nan
        add = (q1 - mc * thdd) / mtot
        fdd = (q2 + ms * thdd) / mtot
    else:
        thdd = 0.0
        add = q1 / mtot
        fdd = q2 / mtot

    dy[Y_A] = u
    dy[Y_F] = v
    dy[Y_TH] = om
    dy[Y_U] = add
    dy[Y_V] = fdd
    dy[Y_OM] = thdd
    dy[Y_WORK] = dpow - (ra * u + rf * v + ga * ub + gf * vb)
    return tension


@njit
def kinetic_energy(y, P):
    """Kinetic energy of trolley and body, in J."""
    u, v, om, th = y[Y_U], y[Y_V], y[Y_OM], y[Y_TH]
    m, lp, k, mt = P[P_M], P[P_LP], P[P_K], P[P_MT]
    ub = u + lp * math.cos(th) * om
    vb = v - lp * math.sin(th) * om
    return 0.5 * mt * (u * u + v * v) + 0.5 * m * (ub * ub + vb * vb) + 0.5 * m * k * k * om * om


@njit
def energy(y, P):
    """Total mechanical energy: kinetic + gravitational + elastic (model.md), in J."""
    if y.shape[0] > N_Y:
        return energy3(y, P)
    m, lp, mt, g = P[P_M], P[P_LP], P[P_MT], P[P_G]
    f = y[Y_F]
    potential = -mt * g * f - m * g * (f + lp * math.cos(y[Y_TH]))
    if P[P_MU] > 0.0:
        # On a copy of the warm start: reading the energy never changes the next step.
        ws = P[P_WARM:P_WARM + cat.N_WARM].copy()
        elastic = cat.cable_energy(y[Y_A], f, P[P_SPAN], P[P_H], P[P_LEN], P[P_EA],
                                   P[P_MU] * g, ws, 0)
    else:
        _, _, _, _, _, e = cable_force(y[Y_A], f, P)
        elastic = 0.5 * P[P_EA] / P[P_LEN] * e * e if e > 0.0 else 0.0
    # The devices' springs store energy on either cable (the heavy cable's branch
    # once returned without it, and E + W drifted wherever a device spring worked).
    return kinetic_energy(y, P) + potential + elastic + dev.device_potential(y[Y_A], P)


@njit
def body_acceleration(y, dy, P):
    """Acceleration of the body's centre of mass in the world frame (x = a, z = -f), m/s^2.

    ``r_p'' = r'' + Lp (cos th th'' - sin th th'^2, -sin th th'' - cos th th'^2)`` in (a, f),
    from ``r_p = r + Lp (sin th, cos th)``; the kinematic acceleration, gravity not included.
    """
    lp, th, om = P[P_LP], y[Y_TH], y[Y_OM]
    s = math.sin(th)
    c = math.cos(th)
    acc_a = dy[Y_U] + lp * (c * dy[Y_OM] - s * om * om)
    acc_f = dy[Y_V] - lp * (s * dy[Y_OM] + c * om * om)
    return acc_a, -acc_f


@njit
def anchor_forces(a, f, P):
    """Return the cable's forces on the supports A and B, world frame: ``(Ax, Az, Bx, Bz)``, N.

    Massless: the tension along the cable from each support toward the trolley,
    ``T (r - A)/L1`` and ``T (r - B)/L2``, with ``z = -f``. With weight: the segments' end
    forces of the catenary solved at the last evaluation of the right-hand side (its warm
    start in P: inside the integrator that is the state just accepted).
    """
    if P[P_MU] > 0.0:
        o = P_WARM
        return P[o + cat.W_H1], P[o + cat.W_V1], P[o + cat.W_H2], P[o + cat.W_V2]
    tension, _, _, l1, l2, _ = cable_force(a, f, P)
    if tension == 0.0:
        return 0.0, 0.0, 0.0, 0.0
    inv1 = tension / l1 if l1 > 0.0 else 0.0
    inv2 = tension / l2 if l2 > 0.0 else 0.0
    return a * inv1, -f * inv1, (a - P[P_SPAN]) * inv2, -(f - P[P_H]) * inv2


# --- The line in three dimensions (docs/model.md, "The line in 3D") ---------------
# Paper coordinates (a, y, f), f down; the rider's hanger points along
#     n = (cos(phi) sin(theta), sin(phi), cos(phi) cos(theta)),
# so phi = 0 is the planar model; the body's inertia is isotropic (radius of gyration k about
# every axis through its centre of mass), so its rotational energy is m k^2 (theta'^2 +
# phi'^2) / 2 and the lateral equations need no gyroscopic terms.

@njit
def cable_force3(a, yl, f, P):
    """Return the massless cable's tension and force at (a, y, f): ``(T, Fa, Fy, Ff, ...)``.

    ``T (e1 + e2)`` with e1, e2 the unit vectors from the trolley to A and to B: the spheroid
    ``L1 + L2 = L (1 + T/EA)`` with foci A and B is the surface the trolley rides.
    """
    d1a, d1y, d1f = -a, -yl, -f
    d2a, d2y, d2f = P[P_SPAN] - a, -yl, P[P_H] - f
    l1 = math.sqrt(d1a * d1a + d1y * d1y + d1f * d1f)
    l2 = math.sqrt(d2a * d2a + d2y * d2y + d2f * d2f)
    e = l1 + l2 - P[P_LEN]
    if e <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, l1, l2, e
    tension = P[P_EA] / P[P_LEN] * e
    inv1 = 1.0 / l1 if l1 > 0.0 else 0.0
    inv2 = 1.0 / l2 if l2 > 0.0 else 0.0
    return (tension, tension * (d1a * inv1 + d2a * inv2), tension * (d1y * inv1 + d2y * inv2),
            tension * (d1f * inv1 + d2f * inv2), l1, l2, e)


@njit
def hanger(th, ph):
    """Return the hanger's direction n and its derivatives by theta and phi: 9 floats (a, y, f)."""
    st, ct, sp, cp = math.sin(th), math.cos(th), math.sin(ph), math.cos(ph)
    return (cp * st, sp, cp * ct,            # n
            cp * ct, 0.0, -cp * st,          # dn/dtheta
            -sp * st, cp, -sp * ct)          # dn/dphi


@njit
def body_velocity3(y, P):
    """Return the body's centre of mass velocity (a', y', f') in 3D."""
    lp = P[P_LP]
    n = hanger(y[Y_TH], y[Y_PH])
    om, oph = y[Y_OM], y[Y_OPH]
    return (y[Y_U] + lp * (n[3] * om + n[6] * oph), y[Y_UY] + lp * (n[4] * om + n[7] * oph),
            y[Y_V] + lp * (n[5] * om + n[8] * oph))


@njit
def rhs3(t, y, P, U, dy):
    """``dy/dt`` of the 3D model into ``dy``; returns the cable tension (model.md, "3D").

    ``M q'' = Q`` for q = (a, y, f, theta, phi), solved by the Schur complement of the
    translational block ``(m_t + m) I``: the rotational block left is diagonal,
    ``diag(m Lp^2 (m_t/M) cos^2 phi + m k^2, m Lp^2 (m_t/M) + m k^2)``.
    """
    a, f, th, yl, ph = y[Y_A], y[Y_F], y[Y_TH], y[Y_Y], y[Y_PH]
    u, v, om, uy, oph = y[Y_U], y[Y_V], y[Y_OM], y[Y_UY], y[Y_OPH]
    m, lp, k, mt, g = P[P_M], P[P_LP], P[P_K], P[P_MT], P[P_G]
    mtot = m + mt
    if P[P_MU] > 0.0:
        tension, fa, fy, ff = cat3.trolley_force(a, yl, f, P[P_SPAN], P[P_H], P[P_LEN],
                                                 P[P_EA], P[P_MU] * g, P[P_CABLE_Q], P, P_WARM)
    else:
        tension, fa, fy, ff, _, _, _ = cable_force3(a, yl, f, P)

    # Resistance at the trolley, against its velocity (3D).
    eps = P[P_EPS]
    coulomb = brake_force(t, U) + P[P_ROLL] * math.sqrt(fa * fa + fy * fy + ff * ff)
    denom = math.sqrt(u * u + uy * uy + v * v + eps * eps)
    c_lin = (coulomb / denom if denom > 0.0 else 0.0) + P[P_VISC]
    ra, ry, rf = -c_lin * u, -c_lin * uy, -c_lin * v

    # The body: its velocity, the wind relative to it and the drag there (frontal area along
    # the line and vertically, the side area across).
    n = hanger(th, ph)
    ub = u + lp * (n[3] * om + n[6] * oph)
    yb = uy + lp * (n[4] * om + n[7] * oph)
    vb = v + lp * (n[5] * om + n[8] * oph)
    wind_a, wind_y, wind_f = wind.wind_at(t, P, P_WIND_BLOCK)
    wa, wy, wf = ub - wind_a, yb - wind_y, vb - wind_f
    speed_rel = math.sqrt(wa * wa + wy * wy + wf * wf)
    half = 0.5 * P[P_RHO] * speed_rel
    ga, gy, gf = -half * P[P_CDA] * wa, -half * P[P_SIDE] * wy, -half * P[P_CDA] * wf

    # The devices act along the line (a, f), as in the planar model.
    da, df, dpow = dev.device_totals(a, u, v, P)

    # All the forces, and the quadratic (velocity) part c of n'' = J q_angles'' + c.
    sa, sy, sf = fa + ra + ga + da, fy + ry + gy, mtot * g + ff + rf + gf + df
    st, ct, sp, cp = math.sin(th), math.cos(th), math.sin(ph), math.cos(ph)
    c_a = -cp * st * (om * om + oph * oph) - 2.0 * sp * ct * om * oph
    c_y = -sp * oph * oph
    c_f = -cp * ct * (om * om + oph * oph) + 2.0 * sp * st * om * oph
    if lp > 0.0:
        share = m * lp * lp * mt / mtot
        a_th = share * cp * cp + m * k * k
        a_ph = share + m * k * k
        # b = Lp J^T (m g e_f + G) - (m Lp / M) J^T F - m Lp^2 (m_t / M) J^T c
        pa, py, pf = ga, gy, m * g + gf
        qa = sa * m * lp / mtot + share * c_a
        qy = sy * m * lp / mtot + share * c_y
        qf = sf * m * lp / mtot + share * c_f
        b_th = lp * (n[3] * pa + n[5] * pf) - (n[3] * qa + n[5] * qf)
        b_ph = lp * (n[6] * pa + n[7] * py + n[8] * pf) - (n[6] * qa + n[7] * qy + n[8] * qf)
        thdd = b_th / a_th if a_th > 0.0 else math.nan
        phdd = b_ph / a_ph if a_ph > 0.0 else math.nan
        ml = m * lp
        add = (sa - ml * (n[3] * thdd + n[6] * phdd + c_a)) / mtot
        ydd = (sy - ml * (n[7] * phdd + c_y)) / mtot
        fdd = (sf - ml * (n[5] * thdd + n[8] * phdd + c_f)) / mtot
    else:
        thdd = phdd = 0.0
        add, ydd, fdd = sa / mtot, sy / mtot, sf / mtot

    dy[Y_A] = u
    dy[Y_F] = v
    dy[Y_TH] = om
    dy[Y_U] = add
    dy[Y_V] = fdd
    dy[Y_OM] = thdd
    dy[Y_Y] = uy
    dy[Y_PH] = oph
    dy[Y_UY] = ydd
    dy[Y_OPH] = phdd
    dy[Y_WORK] = dpow - (ra * u + ry * uy + rf * v + ga * ub + gy * yb + gf * vb)
    return tension


@njit
def kinetic_energy3(y, P):
    """Kinetic energy of the 3D model, J: the trolley's, the body's and its rotation's."""
    m, k, mt = P[P_M], P[P_K], P[P_MT]
    u, uy, v = y[Y_U], y[Y_UY], y[Y_V]
    ub, yb, vb = body_velocity3(y, P)
    return (0.5 * mt * (u * u + uy * uy + v * v) + 0.5 * m * (ub * ub + yb * yb + vb * vb)
            + 0.5 * m * k * k * (y[Y_OM] ** 2 + y[Y_OPH] ** 2))


@njit
def energy3(y, P):
    """Total mechanical energy of the 3D model, J (model.md, "3D")."""
    m, lp, mt, g = P[P_M], P[P_LP], P[P_MT], P[P_G]
    kinetic = kinetic_energy3(y, P)
    f = y[Y_F]
    fp = f + lp * math.cos(y[Y_PH]) * math.cos(y[Y_TH])
    if P[P_MU] > 0.0:
        # The load's potential and the elastic energy, on a copy of the warm start.
        ws = P[P_WARM:P_WARM + cat.N_WARM].copy()
        elastic = cat3.cable_energy(y[Y_A], y[Y_Y], f, P[P_SPAN], P[P_H], P[P_LEN], P[P_EA],
                                    P[P_MU] * g, P[P_CABLE_Q], ws, 0)
    else:
        _, _, _, _, _, _, e = cable_force3(y[Y_A], y[Y_Y], f, P)
        elastic = 0.5 * P[P_EA] / P[P_LEN] * e * e if e > 0.0 else 0.0
    return kinetic - mt * g * f - m * g * fp + elastic + dev.device_potential(y[Y_A], P)


@njit
def body_acceleration3(y, dy, P):
    """Return the body's centre of mass acceleration in the world frame (x, y, z up), m/s^2."""
    lp = P[P_LP]
    n = hanger(y[Y_TH], y[Y_PH])
    th, ph, om, oph = y[Y_TH], y[Y_PH], y[Y_OM], y[Y_OPH]
    st, ct, sp, cp = math.sin(th), math.cos(th), math.sin(ph), math.cos(ph)
    c_a = -cp * st * (om * om + oph * oph) - 2.0 * sp * ct * om * oph
    c_y = -sp * oph * oph
    c_f = -cp * ct * (om * om + oph * oph) + 2.0 * sp * st * om * oph
    thdd, phdd = dy[Y_OM], dy[Y_OPH]
    acc_a = dy[Y_U] + lp * (n[3] * thdd + n[6] * phdd + c_a)
    acc_y = dy[Y_UY] + lp * (n[4] * thdd + n[7] * phdd + c_y)
    acc_f = dy[Y_V] + lp * (n[5] * thdd + n[8] * phdd + c_f)
    return acc_a, acc_y, -acc_f


@njit
def rider_acceleration(y, dy, P):
    """Return the rider's acceleration, world frame ``(x, y, z)``, m/s^2, in either model."""
    if y.shape[0] > N_Y:
        return body_acceleration3(y, dy, P)
    ax, az = body_acceleration(y, dy, P)
    return ax, 0.0, az


@njit
def support_forces3(y, P):
    """Return the cable's forces on A and B, world frame: ``(Ax, Ay, Az, Bx, By, Bz)``.

    The planar model's are :func:`anchor_forces` with y = 0; the 3D massless cable pulls each
    support along its straight segment toward the trolley.
    """
    if y.shape[0] <= N_Y:
        ax, az, bx, bz = anchor_forces(y[Y_A], y[Y_F], P)
        return ax, 0.0, az, bx, 0.0, bz
    a, yl, f = y[Y_A], y[Y_Y], y[Y_F]
    if P[P_MU] > 0.0:
        # The segments' end forces of the solution at the last evaluation of the rhs.
        return cat3.support_forces(a, yl, f, P[P_SPAN], P[P_H], P[P_MU] * P[P_G],
                                   P[P_CABLE_Q], P, P_WARM)
    tension, _, _, _, l1, l2, _ = cable_force3(a, yl, f, P)
    if tension == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    inv1 = tension / l1 if l1 > 0.0 else 0.0
    inv2 = tension / l2 if l2 > 0.0 else 0.0
    return (a * inv1, yl * inv1, -f * inv1, (a - P[P_SPAN]) * inv2, yl * inv2,
            -(f - P[P_H]) * inv2)
