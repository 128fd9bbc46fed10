"""The cable with weight in three dimensions: each segment's catenary in its own tilted plane.

A crosswind loads the cable across the line by ``q = 1/2 rho C_d d |V_y| V_y`` per metre
(``cable.diameter``, ``cable.drag_coefficient``, the wind's component across the line: the mean
wind's, or with an extreme operating gust the gust's peak on it, ``wind.cable_load``), so the
load per unstretched metre is the constant vector ``w_vec = (0, q, w)`` in paper coordinates
``(a, y, f)`` (f down), of magnitude ``w_eff = sqrt(w^2 + q^2)`` along the unit vector ``g``.
A cable under a distributed load of one fixed direction hangs as a catenary in the plane
through its chord and that direction (the "blowout" of an overhead line, Irvine 1981, ch. 2),
so each segment, support to trolley, is the elastic catenary of ``core/catenary.py`` in its own
plane: "down" is ``g``, "across" the part of its chord perpendicular to ``g``.  The two planes
differ, but the equations of the planar solver couple the segments only through the shared
unstretched length and the tension's continuity at the trolley, both scalars, so the planar
solver solves the 3D cable on the segments unfolded into one virtual plane:

    z1 = (r - A).g,  x1 = |(r - A) - z1 g|,  x2 = |(r - B) - ((r - B).g) g|,
    a' = x1,  f' = z1,  span' = x1 + x2,  h' = B.g

and maps the forces back with each segment's own unit vector across (``u1``, ``u2``).  The
potential of the constant load ``-w_vec . r`` per metre is the planar solver's gravity along
``g``, so ``E + W`` stays an invariant (a live change of the wind or the air density changes
the load, and is external work, as every live change is).  With ``q = 0`` and the trolley in
the vertical plane ``g`` is down, ``u1 = u2 = x`` and the map is the identity (to a rounding
of ``span' = a + (span - a)``).  The load is constant over a run (the gust's peak held
quasi-statically); the turbulence acts on the rider alone.  docs/model.md, "The line in
three dimensions".
"""

import math

from slide_sim.core import catenary as cat
from slide_sim.core._jit import njit


@njit
def unfold(a, yl, f, span, h, w, q):
    """Return the virtual planar problem of the 3D cable at the trolley (a, y, f).

    ``(a', f', span', h', w_eff, u1a, u1y, u1f, u2a, u2y, u2f, gy, gf)``: the planar solver's
    arguments, each segment's unit vector across in paper coordinates (the virtual +x), and
    the load's direction ``g = (0, gy, gf)``.
    """
    w_eff = math.sqrt(w * w + q * q)
    gy, gf = q / w_eff, w / w_eff
    # Segment 1, from A = 0: depth along g and the part across it, signed as a is.
    z1 = yl * gy + f * gf
    p1a, p1y, p1f = a, yl - z1 * gy, f - z1 * gf
    x1 = math.sqrt(p1a * p1a + p1y * p1y + p1f * p1f)
    if a < 0.0:
        x1 = -x1
    if x1 != 0.0:
        u1a, u1y, u1f = p1a / x1, p1y / x1, p1f / x1
    else:
        u1a, u1y, u1f = 1.0, 0.0, 0.0
    # Segment 2, from B = (span, 0, h): its virtual +x points from B's side toward A's.
    da, df = a - span, f - h
    z2 = yl * gy + df * gf
    p2a, p2y, p2f = da, yl - z2 * gy, df - z2 * gf
    x2 = math.sqrt(p2a * p2a + p2y * p2y + p2f * p2f)
    if da > 0.0:
        x2 = -x2
    if x2 != 0.0:
        u2a, u2y, u2f = -p2a / x2, -p2y / x2, -p2f / x2
    else:
        u2a, u2y, u2f = 1.0, 0.0, 0.0
    return (x1, z1, x1 + x2, h * gf, w_eff, u1a, u1y, u1f, u2a, u2y, u2f, gy, gf)


@njit
def trolley_force(a, yl, f, span, h, L, EA, w, q, ws, o):
    """Force of the heavy cable on the trolley at (a, y, f): ``(T_max, F_a, F_y, F_f)``.

    NaN when the catenary cannot be solved (the integrator reports a non-finite state).
    """
    (va, vf, vspan, vh, w_eff, u1a, u1y, u1f, u2a, u2y, u2f, gy, gf) = unfold(
        a, yl, f, span, h, w, q)
    if cat.solve(va, vf, vspan, vh, L, EA, w_eff, ws, o) < 0:
        return math.nan, math.nan, math.nan, math.nan
    H1, V01, H2, V02, s1 = (ws[o + cat.W_H1], ws[o + cat.W_V1], ws[o + cat.W_H2],
                            ws[o + cat.W_V2], ws[o + cat.W_S1])
    V11 = V01 + w_eff * s1
    V12 = V02 + w_eff * (L - s1)
    # Each segment pulls its end with -(H, V1) in its plane (virtual z up = -g).
    fa = -H1 * u1a - H2 * u2a
    fy = -H1 * u1y - H2 * u2y + (V11 + V12) * gy
    ff = -H1 * u1f - H2 * u2f + (V11 + V12) * gf
    t_r = math.sqrt(H1 * H1 + V11 * V11)
    t_a = math.sqrt(H1 * H1 + V01 * V01)
    t_b = math.sqrt(H2 * H2 + V02 * V02)
    return max(t_r, t_a, t_b), fa, fy, ff


@njit
def cable_energy(a, yl, f, span, h, L, EA, w, q, ws, o):
    """Return the load's potential (A at 0) plus the elastic energy of the 3D cable, J."""
    va, vf, vspan, vh, w_eff = unfold(a, yl, f, span, h, w, q)[:5]
    return cat.cable_energy(va, vf, vspan, vh, L, EA, w_eff, ws, o)


@njit
def support_forces(a, yl, f, span, h, w, q, ws, o):
    """Return the cable's forces on A and B from a solution in ``ws[o:]``, world (z up).

    ``(Ax, Ay, Az, Bx, By, Bz)``: each segment's end force ``H u + V0 (-g)`` at its support.
    """
    (_, _, _, _, _, u1a, u1y, u1f, u2a, u2y, u2f, gy, gf) = unfold(a, yl, f, span, h, w, q)
    H1, V01, H2, V02 = ws[o + cat.W_H1], ws[o + cat.W_V1], ws[o + cat.W_H2], ws[o + cat.W_V2]
    # Paper (a, y, f down) to world (x, y, z up): z = -f.
    return (H1 * u1a, H1 * u1y - V01 * gy, -(H1 * u1f - V01 * gf),
            H2 * u2a, H2 * u2y - V02 * gy, -(H2 * u2f - V02 * gf))


@njit
def fill_shape(pts, a, yl, f, span, h, L, EA, w, q, ws, o, n):
    """Fill ``pts`` (2n + 1, 3), world frame, with both segments from a solution in ``ws``."""
    (_, _, _, _, w_eff, u1a, u1y, u1f, u2a, u2y, u2f, gy, gf) = unfold(a, yl, f, span, h, w, q)
    s1 = ws[o + cat.W_S1]
    s2 = L - s1
    for i in range(n + 1):
        r = cat.segment(ws[o + cat.W_H1], ws[o + cat.W_V1], s1 * i / n, w_eff, EA)
        x, z = r[0], r[1]  # virtual: across, up (= -g)
        pts[i, 0] = x * u1a
        pts[i, 1] = x * u1y - z * gy
        pts[i, 2] = -(x * u1f - z * gf)
    for i in range(n):
        r = cat.segment(ws[o + cat.W_H2], ws[o + cat.W_V2], s2 * (n - 1 - i) / n, w_eff, EA)
        x, z = r[0], r[1]
        pts[n + 1 + i, 0] = span + x * u2a
        pts[n + 1 + i, 1] = x * u2y - z * gy
        pts[n + 1 + i, 2] = -(h + x * u2f - z * gf)
