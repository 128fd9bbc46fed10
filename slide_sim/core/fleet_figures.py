"""The summary of several riders on one line: one summary per rider and the line's figures.

``riders[i]`` is rider i's summary with every figure a single rider has (the rows of
:data:`slide_sim.core.figures.FIGURES`, folded by the same kernels on its own state), except
that the cable and its supports carry every load: its tension and safety factor are the
cable's largest tension while it rides, its anchor figures the supports' with every rider on
the line (``figures.LINE_FIGURES``
names the line's own, at the top level).  The line's criteria (``criteria.fleet_criteria``)
judge the top level; ``criteria_pass`` holds only when every rider's and the line's pass.
"""

import math

import numpy as np

from slide_sim.core import catenary as cat
from slide_sim.core import catenary_n as catn
from slide_sim.core import criteria as crit
from slide_sim.core import dynamics as dyn
from slide_sim.core import fleet as fl
from slide_sim.core.units import KMH

# The one-rider figures that are the line's when several ride: replaced by the line's.
_LINE_KEYS = ('anchor_a_peak_force_n', 'anchor_b_peak_force_n', 'anchor_peak_force_n',
              'anchor_a_peak_x_n', 'anchor_a_peak_z_n', 'anchor_b_peak_x_n',
              'anchor_b_peak_z_n')


def _finite(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _collisions(lx) -> list[dict]:
    n = int(min(lx[fl.X_N_CONTACTS], fl.LX_CONTACTS))
    out = []
    for c in range(n):
        b = fl.X_CONTACTS + fl.CONTACT_N * c
        out.append({'time_s': float(lx[b]), 'position_m': float(lx[b + 1]),
                    'riders': [int(lx[b + 2]), int(lx[b + 3])],
                    'relative_speed_kmh': float(lx[b + 4]) * KMH})
    return out


def _stranded(lx, riders, collisions) -> dict:
    """Return the first rider stranded short of the landing zone; does the next reach it.

    Stranded: before it first touched another rider, it turned back short of the landing
    zone (of the lower support on a line without one), rolling back more than the at-rest
    band (``devices.rest_speed`` times ``landing.hold_time``), as a single rider's
    ``stranded`` says; ``position_m`` is where it turned back, ``time_s`` when the roll-back
    passed the band. The next rider may reach it and push it on, so this is read before any
    contact, not at the end. The next reaches it: the two touch after that.
    """
    for i in range(len(riders)):
        when = lx[fl.X_BACK_T + i]
        if not math.isfinite(when):
            continue
        nxt = i + 1 if i + 1 < len(riders) else None
        reaches = None
        if nxt is not None:
            reaches = any(sorted(c['riders']) == [i, nxt] and c['time_s'] >= when
                          for c in collisions)
        return {'rider': i, 'position_m': float(lx[fl.X_BACK_A + i]), 'time_s': float(when),
                'next_rider': nxt, 'next_reaches': reaches}
    return {'rider': None, 'position_m': None, 'time_s': None, 'next_rider': None,
            'next_reaches': None}


def summary(sim) -> dict:
    """Return the line's summary of the fleet simulator ``sim`` (see the module)."""
    lx = sim._LX
    p = sim.params
    riders = [sim.rider_summary(i) for i in range(sim.rider_count)]
    line = {
        'anchor_a_peak_force_n': _finite(lx[fl.X_ANCHOR_A]),
        'anchor_b_peak_force_n': _finite(lx[fl.X_ANCHOR_B]),
        'anchor_a_peak_x_n': _finite(lx[fl.X_ANCHOR_AX]),
        'anchor_a_peak_z_n': _finite(lx[fl.X_ANCHOR_AZ]),
        'anchor_b_peak_x_n': _finite(lx[fl.X_ANCHOR_BX]),
        'anchor_b_peak_z_n': _finite(lx[fl.X_ANCHOR_BZ]),
    }
    line['anchor_peak_force_n'] = max((v for v in (line['anchor_a_peak_force_n'],
                                                   line['anchor_b_peak_force_n'])
                                       if v is not None), default=None)
    for r in riders:
        for key in _LINE_KEYS:
            r[key] = line[key]
    tension = _finite(lx[fl.X_TENSION])
    collisions = _collisions(lx)
    drift, scale = sim.energy_drift()
    gap = _finite(lx[fl.X_GAP_MIN])
    s = {
        'rider_count': sim.rider_count,
        'riders': riders,
        'collisions': collisions,
        'collision_count': int(lx[fl.X_N_CONTACTS]),
        'min_gap_m': gap,
        'min_gap_time_s': _finite(lx[fl.X_GAP_T]) if gap is not None else None,
        'min_gap_position_m': _finite(lx[fl.X_GAP_A]) if gap is not None else None,
        'min_gap_riders': ([int(lx[fl.X_GAP_I]), int(lx[fl.X_GAP_J])] if gap is not None
                           else None),
        'max_tension_n': tension,
        'cable_safety_factor': (p['cable.breaking_load'] / tension if tension else None),
        **line,
        'stranded': _stranded(lx, riders, collisions),
        'release_times_s': [float(t) for t in sim._release],
        'energy_drift_rel': drift,
        'energy_scale_j': scale,
        'booked_energy_j': sim.booked_energy,
        'dissipated_work_j': sim.dissipated_work(),
        'initial_tension_n': sim.initial_tension,
        'sim_time_s': sim.t,
        'accepted_steps': int(lx[fl.X_ACCEPTED]),
        'rejected_steps': int(lx[fl.X_REJECTED]),
    }
    flat = crit.flatten({k: v for k, v in s.items() if k != 'riders'})
    judged = crit.judge(crit.fleet_criteria(p), flat)
    s['criteria'] = judged
    failed = [name for name, c in judged.items() if not c['pass']]
    for i, r in enumerate(riders):
        failed += [f'riders[{i}].{name}' for name in r['criteria_failed']]
    s['criteria_failed'] = failed
    s['criteria_pass'] = not failed
    return s


def cable_shape(sim, n: int = 32) -> np.ndarray:
    """Return the cable now, A -> each load in order -> B: ``(n (m + 1) + 1, 3)`` points.

    World frame (x toward B, z up): straight segments, or the catenary's, ``n`` points each,
    equally spaced in unstretched length (catenary) or along the chord (massless).
    """
    ln = sim._LN.copy()
    P0 = sim._PP[0]
    fl.rhs(sim.t, sim._Y, sim._PP, sim._UU, ln, np.empty_like(sim._dY))
    m = int(ln[fl.L_M])
    xs = [0.0] + [float(sim._Y[int(ln[fl.L_ORD + q]) * dyn.N_Y + dyn.Y_A]) for q in range(m)] \
        + [float(P0[dyn.P_SPAN])]
    zs = [0.0] + [-float(sim._Y[int(ln[fl.L_ORD + q]) * dyn.N_Y + dyn.Y_F]) for q in range(m)] \
        + [-float(P0[dyn.P_H])]
    pts = np.zeros((n * (m + 1) + 1, 3))
    k = np.arange(n + 1) / n
    w = P0[dyn.P_MU] * P0[dyn.P_G]
    if w > 0.0:  # the N-load solution (with one load the kernel solves it its own way)
        if ln[fl.L_WM] != m:
            ln[fl.L_WARM + 3 * m + 2] = 0.0
        fs = -np.array(zs[1:-1])
        if catn.solve(np.array(xs[1:-1]), fs, m, P0[dyn.P_SPAN], P0[dyn.P_H], P0[dyn.P_LEN],
                      P0[dyn.P_EA], w, ln, fl.L_WARM, ln[fl.L_SCRATCH:]) < 0:
            raise ValueError('the cable with its weight cannot be solved through the '
                             'riders where they are now')
    for seg in range(m + 1):
        rows = slice(seg * n, seg * n + n + 1)
        if w > 0.0:
            length = (float(ln[fl.L_WARM + 2 * (m + 1) + seg]) if seg < m
                      else catn.split(ln, fl.L_WARM, m, P0[dyn.P_LEN]))
            H, V0 = ln[fl.L_WARM + 2 * seg], ln[fl.L_WARM + 2 * seg + 1]
            for j, frac in enumerate(k):
                X, Z = cat.segment(H, V0, frac * length, w, P0[dyn.P_EA])[:2] if frac > 0.0 \
                    else (0.0, 0.0)
                pts[seg * n + j, 0] = xs[seg] + X
                pts[seg * n + j, 2] = zs[seg] + Z
        else:
            pts[rows, 0] = xs[seg] + k * (xs[seg + 1] - xs[seg])
            pts[rows, 2] = zs[seg] + k * (zs[seg + 1] - zs[seg])
    return pts
