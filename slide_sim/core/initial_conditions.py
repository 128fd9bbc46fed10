"""Static initial position and tension of the trolley: the paper's equations (12) and (13b).

Given a0, find f0 and T0 > 0 with the body at rest:

* (12)  L1(f0) + L2(f0) - L - T0 L / EA = 0           (elastic length)
* (13b) W - T0 f0 / L1 - T0 (f0 - h) / L2 = 0          (vertical equilibrium; the paper
  prints "+" before the last term, vertical balance needs "-")

Eliminating T0 = (EA/L) e(f0) with e = L1 + L2 - L leaves one equation
``g(f) = (EA/L) e(f) S(f) - W = 0`` with ``S = de/df = f/L1 + (f - h)/L2``.  Both ``e`` and
``S`` increase with ``f`` (``e`` is convex in ``f``), and a tension root needs ``e > 0`` and
``S > 0``.  On ``f > f*``, the larger of the chord point (S = 0) and the point where the cable
becomes taut (e = 0), ``g`` rises monotonically from ``-W`` to infinity, so the physical root
is unique and is bracketed for Brent's method.  The compression roots of the paper's Fig. 2
lie outside that interval and are never returned.
"""

import math

from slide_sim.core import installation
from slide_sim.core.params import total_weight
from slide_sim.core.roots import brentq


class InitialConditionError(ValueError):
    """No physical (tension) initial state exists for the given parameters."""


def _lengths(a0, f, span, h):
    return math.hypot(a0, f), math.hypot(span - a0, f - h)


def solve_initial(params) -> tuple[float, float]:
    """Return ``(f0, T0)`` for ``params`` (a :class:`slide_sim.core.params.Params`).

    Raises :class:`InitialConditionError` when no tension root exists, or when extreme
    values (a subnormal length, an overflowing stiffness) leave no finite one to find.
    """
    try:
        return _solve(params)
    except InitialConditionError:
        raise
    except (ValueError, ArithmeticError) as exc:
        raise InitialConditionError(
            f'the initial state cannot be solved for these parameters ({exc}); check '
            'cable.length, cable.axial_stiffness, the masses and gravity for extreme values'
            ) from None


def _solve(params) -> tuple[float, float]:
    if params['cable.mass_per_length'] > 0.0:
        return installation.static_start(params)  # a cable with weight (model.md)
    span = params['cable.span']
    h = params['cable.height_difference']
    length = installation.unstretched_length(params)  # = cable.length at the defaults
    ea = params['cable.axial_stiffness']
    a0 = params['initial.position']
    weight = total_weight(params)
    stiff = ea / length

    def elongation(f):
        l1, l2 = _lengths(a0, f, span, h)
        return l1 + l2 - length

    def slope(f):
        l1, l2 = _lengths(a0, f, span, h)
        return f / l1 + (f - h) / l2

    def residual(f):
        return stiff * elongation(f) * slope(f) - weight

    f_chord = a0 * h / span  # S(f_chord) = 0: the trolley on the straight chord
    scale = max(length, math.hypot(span, h))
    if elongation(f_chord) >= 0.0:
        f_low = f_chord  # cable no longer than the chord: taut at any f
    else:
        # e(f_chord) < 0 < e(f_chord + L): find where the slack cable becomes taut.
        f_low = brentq(elongation, f_chord, f_chord + 2.0 * scale, xtol=1e-15, rtol=1e-15,
                       maxiter=500)
    if residual(f_low) > 0.0:
        # Only when W == 0 would g(f*) be >= 0; the validated parameters exclude that.
        raise InitialConditionError(
            f'no tension root of (12)-(13b) above f = {f_low!r} m: the weight W = {weight!r} N '
            'must be positive')
    f_high = f_low + max(1e-6, 1e-9 * scale)
    for _ in range(200):
        if residual(f_high) > 0.0:
            break
        f_high = f_low + 2.0 * (f_high - f_low)
    else:
        raise InitialConditionError(
            f'no tension root of (12)-(13b) found between f = {f_low!r} and {f_high!r} m for '
            f'a0 = {a0!r} m; check cable.length, cable.axial_stiffness and the masses')
    f0 = brentq(residual, f_low, f_high, xtol=1e-14, rtol=1e-15, maxiter=500)
    t0 = stiff * elongation(f0)
    if not (math.isfinite(f0) and math.isfinite(t0) and t0 > 0.0):
        raise InitialConditionError(
            f'the initial tension is not positive (f0 = {f0!r} m, T0 = {t0!r} N) for '
            f'a0 = {a0!r} m; a cable cannot push, so there is no static start here')
    return f0, t0

