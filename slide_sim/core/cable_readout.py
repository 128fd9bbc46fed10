"""The cable as the node and the analysis read it: the anchors' forces and the cable's shape.

Python, between ticks, on a copy of the catenary's warm start (reading never changes the next
step).  Massless: the tension along the straight segments; with weight: the catenary
segments solved at the state (``core/catenary.py``).
"""

import numpy as np

from slide_sim.core import catenary3 as cat3
from slide_sim.core import dynamics as dyn
from slide_sim.core._jit import njit
from slide_sim.core.catenary import N_WARM, W_H1, W_H2, W_S1, W_V1, W_V2, segment, solve


def _solution(y, P):
    """(span, h, L, EA, w, H1, V01, H2, V02, s1) at the state y, from a copy of P's warm start.

    A copy, so that reading the cable between ticks never changes the next step's start (a
    recording reproduced headless stays bit-identical).
    """
    span, h, length, ea = P[dyn.P_SPAN], P[dyn.P_H], P[dyn.P_LEN], P[dyn.P_EA]
    w = P[dyn.P_MU] * P[dyn.P_G]
    ws = _warm_copy(P)
    a, f = y[dyn.Y_A], y[dyn.Y_F]
    if w > 0.0 and len(y) > dyn.N_Y:  # the 3D cable: the segments unfolded (catenary3)
        va, vf, vspan, vh, w_eff = cat3.unfold(a, y[dyn.Y_Y], f, span, h, w,
                                               P[dyn.P_CABLE_Q])[:5]
        if solve(va, vf, vspan, vh, length, ea, w_eff, ws, 0) < 0:
            raise ValueError(f'the catenary cannot be solved at a = {a!r} m, '
                             f'y = {y[dyn.Y_Y]!r} m, f = {f!r} m')
    elif w > 0.0 and solve(a, f, span, h, length, ea, w, ws, 0) < 0:
        raise ValueError(unsolved(y))
    return span, h, length, ea, w, ws


def _warm_copy(P) -> np.ndarray:
    """Return a copy of the catenary's warm start in ``P`` (reading never changes a step)."""
    return np.array(P[dyn.P_WARM:dyn.P_WARM + N_WARM])


def support_forces(y, P) -> tuple[np.ndarray, np.ndarray]:
    """Return the cable's forces on the anchors A and B, N, as world vectors (x, y, z).

    World frame as in model.md: ``x = a`` toward B, ``y = 0``, ``z = -f`` (up).  With weight:
    the segments' end forces ``(H1, 0, V0_1)`` at A and ``(H2, 0, V0_2)`` at B; massless:
    ``T`` along each straight segment.  Their sum is minus the cable's pull on the trolley
    minus the cable's weight.
    """
    if len(y) > dyn.N_Y:  # the 3D model
        span, h, length, ea, w, ws = _solution(y, P)
        a, f = float(y[dyn.Y_A]), float(y[dyn.Y_F])
        forces = (cat3.support_forces(a, float(y[dyn.Y_Y]), f, span, h, w, P[dyn.P_CABLE_Q],
                                      ws, 0) if w > 0.0 else dyn.support_forces3(y, P))
        return np.array(forces[:3]), np.array(forces[3:])
    ok, forces = planar_support_forces(y, P, _warm_copy(P))
    if not ok:
        raise ValueError(unsolved(y))
    return np.array(forces[:3]), np.array(forces[3:])


def unsolved(y) -> str:
    """Say that the catenary cannot be solved at the state ``y`` (a read-out's error)."""
    return f'the catenary cannot be solved at a = {y[dyn.Y_A]!r} m, f = {y[dyn.Y_F]!r} m'


@njit
def planar_support_forces(y, P, ws):
    """Return the planar cable's forces on A and B, world frame: ``(ok, (Ax, ..., Bz))``.

    With weight: the end forces ``(H1, 0, V0_1)`` at A and ``(H2, 0, V0_2)`` at B of the
    catenary solved at the state, from ``ws``, which the caller fills with a copy of the warm
    start (reading never changes the next step); ``ok`` is False if it cannot be solved.
    Massless: the tension along each straight segment.
    """
    span, h = P[dyn.P_SPAN], P[dyn.P_H]
    w = P[dyn.P_MU] * P[dyn.P_G]
    a, f = y[dyn.Y_A], y[dyn.Y_F]
    if w > 0.0:
        if solve(a, f, span, h, P[dyn.P_LEN], P[dyn.P_EA], w, ws, 0) < 0:
            return False, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        return True, (ws[W_H1], 0.0, ws[W_V1], ws[W_H2], 0.0, ws[W_V2])
    tension, _, _, l1, l2, _ = dyn.cable_force(a, f, P)
    k1 = tension * (1.0 / l1 if l1 > 0.0 else 0.0)
    k2 = tension * (1.0 / l2 if l2 > 0.0 else 0.0)
    return True, (k1 * a, k1 * 0.0, k1 * -f, k2 * (a - span), k2 * 0.0, k2 * (h - f))


@njit
def _fill_shape(pts, ws, length, w, ea, span, h, n):
    """Fill the polyline of both segments, equally spaced in unstretched length (one call)."""
    s1 = ws[W_S1]
    s2 = length - s1
    for i in range(n + 1):
        r = segment(ws[W_H1], ws[W_V1], s1 * i / n, w, ea)
        pts[i, 0] = r[0]
        pts[i, 2] = r[1]
    for i in range(n):
        r = segment(ws[W_H2], ws[W_V2], s2 * (n - 1 - i) / n, w, ea)
        pts[n + 1 + i, 0] = span + r[0]
        pts[n + 1 + i, 2] = -h + r[1]


def shape_points(y, P, n: int = 32) -> np.ndarray:
    """Return the cable's shape, a polyline A -> trolley -> B: float array (2n + 1, 3).

    ``n`` points per segment, equally spaced in unstretched length (the catenary) or along
    the straight segment (massless), in the frame of :func:`support_forces`.
    """
    span, h, length, ea, w, ws = _solution(y, P)
    a, f = float(y[dyn.Y_A]), float(y[dyn.Y_F])
    k = np.arange(n + 1) / n
    pts = np.zeros((2 * n + 1, 3))
    if w > 0.0 and len(y) > dyn.N_Y:
        yl = float(y[dyn.Y_Y])
        cat3.fill_shape(pts, a, yl, f, span, h, length, ea, w, P[dyn.P_CABLE_Q], ws, 0, n)
        pts[n] = (a, yl, -f)
        return pts
    if w > 0.0:
        _fill_shape(pts, ws, length, w, ea, span, h, n)
        # The trolley itself (to the solver's tolerance it is the segments' shared end).
        pts[n] = (a, 0.0, -f)
        return pts
    pts[:n + 1, 0] = k * a
    pts[:n + 1, 2] = -k * f
    pts[n:, 0] = a + k * (span - a)
    pts[n:, 2] = -f + k * (f - h)
    if len(y) > dyn.N_Y:  # the 3D model: both segments swing out to the trolley's y
        yl = float(y[dyn.Y_Y])
        pts[:n + 1, 1] = k * yl
        pts[n:, 1] = (1.0 - k) * yl
    return pts
