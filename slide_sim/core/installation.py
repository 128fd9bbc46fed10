"""The cable's installation: its unstretched length from a rigger's sag or tension, the start.

``cable.length`` is the unstretched length at ``cable.reference_temperature``; instead of it a
rigger's installation may define it: the unloaded mid-span sag (``cable.install_sag``, or
``cable.install_sag_ratio`` of the span) or the unloaded horizontal tension
(``cable.install_tension``), each solved by Brent's method over the unloaded elastic catenary
(``catenary.unloaded``).  The ride's temperature stretches it (``unstretched_length``).  The
static start with a heavy cable balances the weight vertically at ``a0`` (``static_start``).
Equations: ``docs/model.md``, "Cable with weight", "Temperature and installation".
"""

from functools import lru_cache
import math

import numpy as np

from slide_sim.core.catenary import (
    W_H1,
    W_H2,
    W_OK,
    W_S1,
    W_V1,
    W_V2,
    cold_warm_start,
    point_at,
    trolley_force,
    unloaded,
)
from slide_sim.core.roots import brentq


def _cable_constants(params):
    return (params['cable.span'], params['cable.height_difference'],
            params['cable.axial_stiffness'],
            params['cable.mass_per_length'] * params['gravity'])


def _checked_unloaded(span, h, length, ea, w):
    H, V0, n = unloaded(span, h, length, ea, w)
    if n < 0:
        raise ValueError(f'the unloaded catenary does not converge for L = {length!r} m')
    return H, V0


def mid_span_sag(span, h, length, ea, w) -> float:
    """Unloaded sag at mid-span below the chord, m (z up: chord height -h/2 minus the cable)."""
    H, V0 = _checked_unloaded(span, h, length, ea, w)
    _, z = point_at(H, V0, length, w, ea, 0.5 * span)
    return -0.5 * h - z


def _bracket_length(func, chord, what):
    """Bracket the root of func(L), increasing in L, from half the chord length upward."""
    lo = 0.5 * chord
    if func(lo) >= 0.0:
        raise ValueError(f'{what} is out of reach: even a cable half as long as the chord, '
                         'stretched to twice its length, does not get there')
    hi = chord
    for _ in range(200):
        if func(hi) > 0.0:
            return lo, hi
        lo, hi = hi, chord + 2.0 * (hi - chord) + 1e-3 * chord
    raise ValueError(f'{what} is out of reach: no cable length up to {hi!r} m gives it')


@lru_cache(maxsize=64)
def length_for_sag(span, h, ea, w, sag) -> float:
    """Unstretched length whose unloaded mid-span sag below the chord is ``sag`` (w > 0)."""
    chord = math.hypot(span, h)

    def excess(length):
        return mid_span_sag(span, h, length, ea, w) - sag

    lo, hi = _bracket_length(excess, chord, f'cable.install_sag = {sag!r} m')
    return brentq(excess, lo, hi, xtol=1e-13 * chord, rtol=1e-15, maxiter=200)


@lru_cache(maxsize=64)
def length_for_tension(span, h, ea, w, tension) -> float:
    """Unstretched length whose unloaded horizontal tension is ``tension`` N."""
    chord = math.hypot(span, h)

    def deficit(length):
        return tension - _checked_unloaded(span, h, length, ea, w)[0]

    if w == 0.0:
        # Massless: straight, T = EA (chord - L)/L, H = T span/chord.
        return chord / (1.0 + tension * chord / (ea * span))
    lo, hi = _bracket_length(deficit, chord, f'cable.install_tension = {tension!r} N')
    return brentq(deficit, lo, hi, xtol=1e-13 * chord, rtol=1e-15, maxiter=200)


def reference_length(params) -> float:
    """Unstretched length at the reference temperature, from the installation, m.

    ``cable.install_sag`` > 0 or ``cable.install_tension`` > 0 defines it (at most one of
    them, see ``params.check_joint``); otherwise ``cable.length`` does.
    """
    span, h, ea, w = _cable_constants(params)
    if params['cable.install_sag'] > 0.0:
        return length_for_sag(span, h, ea, w, params['cable.install_sag'])
    if params['cable.install_sag_ratio'] > 0.0:
        return length_for_sag(span, h, ea, w, params['cable.install_sag_ratio'] * span)
    if params['cable.install_tension'] > 0.0:
        return length_for_tension(span, h, ea, w, params['cable.install_tension'])
    return params['cable.length']


def unstretched_length(params) -> float:
    """Unstretched length at the ride temperature: ``L_ref (1 + alpha (T - T_ref))``, m.

    At the default temperatures (equal) this is exactly ``reference_length``.
    """
    length = reference_length(params)
    dt = params['cable.temperature'] - params['cable.reference_temperature']
    if dt == 0.0:
        return length
    return length * (1.0 + params['cable.thermal_expansion'] * dt)


def check_own_weight(params, length, H, V0, w) -> None:
    """Refuse a cable whose own weight alone pulls its supports beyond its breaking load.

    Such a cable cannot hang (a tiny ``cable.install_tension`` asks for one kilometres long:
    1 N on the 12 mm rope over 600 m is a 3.5e9 m cable); the elastic catenary still has a
    solution, which would run to a meaningless ride.  Raises ValueError with the figures.
    """
    t_support = max(math.hypot(H, V0), math.hypot(H, V0 + w * length))
    mbl = params['cable.breaking_load']
    if t_support > mbl:
        if params['cable.install_tension'] > 0.0:
            given = f'cable.install_tension = {params["cable.install_tension"]!r} N'
        elif params['cable.install_sag'] > 0.0:
            given = f'cable.install_sag = {params["cable.install_sag"]!r} m'
        else:
            given = f'cable.length = {params["cable.length"]!r} m'
        raise ValueError(f'{given} makes an unloaded cable {length:.6g} m long whose own '
                         f'weight pulls its supports with {t_support:.4g} N, beyond '
                         f'cable.breaking_load = {mbl!r} N: no such cable hangs')


def unloaded_split(span, h, length, ea, w, a0) -> np.ndarray:
    """Return a warm-start block: the unloaded cable, split at the point above ``a0``.

    Segment 1 is the unloaded cable from A to the unstretched coordinate ``s`` where it
    passes ``a0``; segment 2, from B, is the rest with its forces reversed.  With the trolley
    at that point and no weight this is the solution itself, so the static start's search
    (which begins there) starts from an exact solution instead of the massless guess, which
    misses on a slack cable with the trolley near a support (a0 = 1 m on a 900 m
    cable over 600 m).
    """
    H, V0 = _checked_unloaded(span, h, length, ea, w)
    s, _ = point_at(H, V0, length, w, ea, a0)
    ws = cold_warm_start()
    ws[W_H1], ws[W_V1] = H, V0
    ws[W_H2], ws[W_V2] = -H, -(V0 + w * length)
    ws[W_S1] = s
    ws[W_OK] = 1.0
    return ws


def static_start(params) -> tuple[float, float]:
    """Solve the static start with a heavy cable: ``(f0, T0)`` at ``a0`` with vertical balance.

    As for the massless cable (paper eq. 13b) only the vertical force balances; the
    horizontal one is released at t = 0.  At the unloaded cable's height the cable pulls with
    0; below it the upward pull grows monotonically, so Brent's method finds the root.  Each
    trial position is reached by a continuation from the nearest solution found so far,
    starting at the unloaded cable (:func:`unloaded_split`).  ``T0`` is the largest tension
    along the cable.
    """
    span, h, ea, w = _cable_constants(params)
    length = unstretched_length(params)
    a0 = params['initial.position']
    weight = (params['body.mass'] + params['trolley.mass']) * params['gravity']
    H, V0 = _checked_unloaded(span, h, length, ea, w)
    check_own_weight(params, length, H, V0, w)
    _, z = point_at(H, V0, length, w, ea, a0)
    f_cable = -z
    known = [(f_cable, unloaded_split(span, h, length, ea, w, a0))]

    def solved(f):
        # A continuation: from the nearest solution found so far (the unloaded cable at
        # first) to f, in more and shorter steps until each converges from the last.
        f_near, ws_near = min(known, key=lambda k: abs(k[0] - f))
        for parts in (1, 2, 4, 8, 16, 32, 64, 128):
            ws = np.array(ws_near)
            for j in range(1, parts + 1):
                fj = f if j == parts else f_near + (f - f_near) * j / parts
                t, _, ff = trolley_force(a0, fj, span, h, length, ea, w, ws, 0)
                if not math.isfinite(t):
                    break
            else:
                known.append((f, ws))
                return t, ff, ws
        raise ValueError(f'the catenary cannot be solved with the trolley at a0 = {a0!r} m, '
                         f'f = {f!r} m (the unloaded cable hangs at f = {f_cable!r} m there)')

    def excess(f):
        return -solved(f)[1] - weight

    step = max(1e-3, 1e-6 * length)
    hi = f_cable + step
    for _ in range(200):
        if excess(hi) > 0.0:
            break
        step *= 2.0
        hi = f_cable + step
    else:
        raise ValueError(f'no static start found below the unloaded cable at a0 = {a0!r} m')
    lo = hi - step if step > 1e-3 else f_cable
    f0 = brentq(excess, lo, hi, xtol=1e-13, rtol=1e-15, maxiter=200)
    t0 = solved(f0)[0]
    return f0, t0
