"""The stretch of each ride the model is compared on: up to its first stop or impact.

Near an impact (a device's bottom-out, the end stop's face) or at the furthest point (where
the rider stops and rolls back), the simulated speed changes by metres per second for a small
change of the fitted values: a few points there would carry the whole fit, and whatever the
model misses of a hard contact would set the answer.  At rest a measured speed is noise
folded at 0 (speeds are >= 0), which no model of the ride fits.  By default each ride is
compared up to ``MARGIN_S`` before the trolley first reaches one of them in the line's model
at the current values; the ride's ``window:`` overrides it.  What is left out is said in the
ride's notes.
"""

import math

import numpy as np

from slide_sim.calibrate.trace import Query, simulate
from slide_sim.core import device_table

MARGIN_S = 0.5      # s before the impact (or the furthest point) the comparison ends
MARGIN_M = 1.0      # m before an impact position the comparison ends (rides by position)
REST_SPEED = 0.5    # m/s: slower, after moving, the trolley has come to rest
TURN_M = 2.0        # m back from the furthest point: the trolley has turned (not the
                    # to and fro of a light trolley under the rider's swing)


def _defaults() -> dict:
    from slide_sim.core.params import Params
    if not _DEFAULTS:
        _DEFAULTS.update(Params().physics())
    return _DEFAULTS


_DEFAULTS: dict = {}


def impacts(values: dict) -> list[tuple[float, str]]:
    """Return ``(position m, what)`` of every hard contact on the line, nearest first."""
    values = {**_defaults(), **values}
    out = []
    for d in device_table.DEVICES:
        if not values.get(f'{d.name}.enabled', False):
            continue
        pos, stroke = device_table.engagement(values, d)
        k = device_table.kind(d)
        if k.position is None:
            out.append((pos, f"the trolley meets the {d.title}'s face ({pos:.1f} m)"))
        elif k.stroked and k.stroke != 'end':
            out.append((pos + stroke, f'the {d.title} bottoms out ({pos + stroke:.1f} m)'))
    return sorted(out)


def cut_time(values: dict, rate: float, last: float) -> tuple[float, str] | None:
    """Return (time s, why) of the first impact, rest or turn up to ``last`` s, or None."""
    marks = impacts(values)
    tr = simulate(Query('window', values, 'trolley', 'speed', 'time', np.array([last]), rate))
    furthest = np.maximum.accumulate(tr.position)
    turned = np.flatnonzero(tr.position < furthest - TURN_M)
    t_turn = tr.t[turned[0]] if turned.size else math.inf
    best = (t_turn, f'the trolley stops and turns back ({furthest[-1]:.1f} m)')
    # Come to rest (after it has moved): at rest a speed is noise folded at 0 (speeds >= 0).
    moved = np.flatnonzero(tr.speed >= 2.0 * REST_SPEED)
    if moved.size:
        rest = np.flatnonzero((tr.speed < REST_SPEED) & (np.arange(len(tr.t)) > moved[0]))
        if rest.size and tr.t[rest[0]] < best[0]:
            best = (float(tr.t[rest[0]]), f'the trolley comes to rest '
                    f'({tr.position[rest[0]]:.1f} m)')
    for pos, why in marks:
        hit = np.flatnonzero(tr.position >= pos - MARGIN_M)
        if hit.size and tr.t[hit[0]] < best[0]:
            best = (float(tr.t[hit[0]]), why)
    return None if not math.isfinite(best[0]) else best


def apply(ev, x) -> bool:
    """Cut each ride without its own window before its first impact at ``x``; return changed.

    Cuts only: a point once left out stays out (the fit is repeated on what is left).
    """
    changed = False
    for ride in ev.rides:
        if ride.window is not None:
            continue
        values = ev.values(x, ride)
        if ride.at == 'position':
            marks = impacts(values)
            if not marks:
                continue
            pos, why = marks[0]
            stop, unit = pos - MARGIN_M, 'm'
        else:
            found = cut_time(values, ev.rate, float(np.max(ride.x)))
            if found is None:
                continue
            t, why = found
            stop, unit = t - MARGIN_S, 's'
        after = ev.abscissa(x, ride) > stop
        if not after.any() or after.all():
            continue
        ride.notes.append(f'{int(after.sum())} point(s) after {stop:.1f} {unit} left out: '
                          f'{why} there in the model (window: [FROM, TO] in the ride '
                          'compares them)')
        ride.keep(~after)
        changed = True
    return changed
