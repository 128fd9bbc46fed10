"""Braking devices at the end of the line and the end stop, as forces on the trolley (issue 12).

Five devices, each a parameter group of the declaration table and off unless a scenario
enables it (equations, parameters and sources: ``docs/model.md``, "Braking devices and the
end of the line"):

==============  ===========================================================================
name            model
==============  ===========================================================================
magnetic_brake  passive eddy-current brake on the stretch [start, end]
arrest          trolley-line arrest device (zipSTOP-like): line paid out against its own
                eddy brake through a ratio, retraction spring, bottoms out past the stroke
arrestor        spring or bungee arrestor with damping, bottoms out past the stroke
ead             emergency arrest device: a damped, preloaded spring before the end stop
end_stop        stiff buffer before the lower support, its stiffness unbounded at the support
==============  ===========================================================================

Every force is a function of the state (position and velocity), never of a latched flag, so
the adaptive integrator's error control sees a smooth (piecewise smooth, continuous) right-hand
side: "engaged" means "the trolley is past the engagement point", which is also what the real
devices do (the brake trolley of an arrest device waits at its reset position).  A device's
force splits into a conservative part ``-dV/da`` (springs, buffers; their energy ``V(a)`` goes
into the mechanical energy) and a dissipative part whose power ``pd >= 0`` goes into the
dissipated work ``W``, so that ``E + W`` stays an exact invariant.  Springs act along ``a``
(the potential is then a function of ``a`` alone); eddy brakes act against the velocity.

Every device function returns ``(F_a, F_f, V, pd, x, engaged)``: the force on the trolley
(components along ``a`` and ``f``), the stored energy, the dissipated power, the travel into
the device (stroke used) and 1.0 when engaged.
"""

import math

from slide_sim.core._jit import njit
from slide_sim.core.slots import SLOT

DEVICE_NAMES = ('magnetic_brake', 'arrest', 'arrestor', 'ead', 'end_stop')
N_DEV = len(DEVICE_NAMES)
DEV_MAGNETIC, DEV_ARREST, DEV_ARRESTOR, DEV_EAD, DEV_END_STOP = range(N_DEV)

# Columns of the readings array filled by device_readings().
R_FA, R_FF, R_V, R_PD, R_X, R_ENGAGED = range(6)
N_R = 6

# Half-width of the rounded corner where a push-only force lets go, N (see push_only).
CLIP_BAND = 1.0

# Indices of the fault choices ('none', 'absent', 'weakened', 'late') as packed in P.
FAULT_NONE, FAULT_ABSENT, FAULT_WEAKENED, FAULT_LATE = range(4)

P_SPAN = SLOT['cable.span']
P_ENG = SLOT['devices.engagement_distance']
P_KBOT = SLOT['devices.bottom_out_stiffness']

P_MB_ON = SLOT['magnetic_brake.enabled']
P_MB_START = SLOT['magnetic_brake.start']
P_MB_END = SLOT['magnetic_brake.end']
P_MB_FP = SLOT['magnetic_brake.peak_force']
P_MB_VC = SLOT['magnetic_brake.critical_speed']
P_MB_FAULT = SLOT['magnetic_brake.fault']

P_AR_ON = SLOT['arrest.enabled']
P_AR_POS = SLOT['arrest.engage_position']
P_AR_RATIO = SLOT['arrest.ratio']
P_AR_FP = SLOT['arrest.peak_force']
P_AR_VC = SLOT['arrest.critical_speed']
P_AR_STROKE = SLOT['arrest.stroke']
P_AR_P0 = SLOT['arrest.retraction_preload']
P_AR_K = SLOT['arrest.retraction_stiffness']
P_AR_FAULT = SLOT['arrest.fault']

P_SA_ON = SLOT['arrestor.enabled']
P_SA_POS = SLOT['arrestor.position']
P_SA_K = SLOT['arrestor.stiffness']
P_SA_P0 = SLOT['arrestor.preload']
P_SA_C = SLOT['arrestor.damping']
P_SA_STROKE = SLOT['arrestor.stroke']
P_SA_STIFF = SLOT['arrestor.stiffening']
P_SA_FAULT = SLOT['arrestor.fault']

P_EAD_ON = SLOT['ead.enabled']
P_EAD_POS = SLOT['ead.position']
P_EAD_K = SLOT['ead.stiffness']
P_EAD_P0 = SLOT['ead.preload']
P_EAD_C = SLOT['ead.damping']
P_EAD_STROKE = SLOT['ead.stroke']
P_EAD_FAULT = SLOT['ead.fault']

P_ES_ON = SLOT['end_stop.enabled']
P_ES_CLEAR = SLOT['end_stop.clearance']
P_ES_K = SLOT['end_stop.stiffness']
P_ES_ALPHA = SLOT['end_stop.damping']

# The fault rows follow each group's 'fault' row in the table: fault, fault_factor,
# fault_distance (checked at import, so a reordered table fails loudly, not silently).
for _group in ('magnetic_brake', 'arrest', 'arrestor', 'ead'):
    assert SLOT[_group + '.fault_factor'] == SLOT[_group + '.fault'] + 1
    assert SLOT[_group + '.fault_distance'] == SLOT[_group + '.fault'] + 2


@njit
def eddy_coefficient(speed2, f_peak, v_c):
    """Eddy-current brake as a velocity coefficient: the force is ``-c v`` (vector).

    ``|F| = c |v| = 2 F_peak / (|v|/v_c + v_c/|v|)`` (Wouterse's approximation): linear,
    ``c = 2 F_peak / v_c``, well below ``v_c``; the peak ``F_peak`` at ``v_c``; falling as
    ``2 F_peak v_c / |v|`` far above.  Smooth in ``v`` and zero at rest: no holding force.
    """
    return 2.0 * f_peak * v_c / (speed2 + v_c * v_c)


@njit
def ramp(x, d):
    """Engagement ramp ``r(x)`` from 0 to 1 over ``0 <= x <= d``, and its integral ``R(x)``.

    The smoothstep ``r = s^2 (3 - 2 s)``, ``s = x/d``, has a continuous slope at both ends,
    so the forces it scales are C1 in position: the integrator's error estimate, which
    assumes a smooth right-hand side, stays honest across an engagement.
    """
    if x <= 0.0:
        return 0.0, 0.0
    if x < d:
        s = x / d
        return s * s * (3.0 - 2.0 * s), d * s * s * s * (1.0 - 0.5 * s)
    return 1.0, x - 0.5 * d


@njit
def push_only(force):
    """``max(force, 0)`` with its corner rounded over +-CLIP_BAND N (C1, and >= the force).

    A line or a buffer cannot pull; the rounded corner keeps the force C1 where a
    rebounding damper lets go.
    """
    if force >= CLIP_BAND:
        return force
    if force <= -CLIP_BAND:
        return 0.0
    return (force + CLIP_BAND) ** 2 / (4.0 * CLIP_BAND)


@njit
def fault(P, i_fault):
    """Return ``(present, strength, shift)`` of the device whose fault row is ``i_fault``."""
    kind = P[i_fault]
    if kind == FAULT_ABSENT:
        return False, 0.0, 0.0
    if kind == FAULT_WEAKENED:
        return True, P[i_fault + 1], 0.0
    if kind == FAULT_LATE:
        return True, 1.0, P[i_fault + 2]
    return True, 1.0, 0.0


@njit
def magnetic_brake(a, u, v, P):
    """Passive eddy-current brake on ``[start, end]``, ramped in over the engagement distance."""
    # A fault only delays a device, so short of its nominal start nothing acts.
    if P[P_MB_ON] == 0.0 or a <= P[P_MB_START]:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    present, s, shift = fault(P, P_MB_FAULT)
    if not present:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    lo = P[P_MB_START] + shift
    hi = P[P_MB_END] + shift
    x = a - lo
    if x <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    if a >= hi:
        return 0.0, 0.0, 0.0, 0.0, hi - lo, 0.0
    d = P[P_ENG]
    w = ramp(x, d)[0] * ramp(hi - a, d)[0]
    speed2 = u * u + v * v
    c = s * w * eddy_coefficient(speed2, P[P_MB_FP], P[P_MB_VC])
    return -c * u, -c * v, 0.0, c * speed2, x, 1.0


@njit
def arrest_device(a, u, v, P):
    """Trolley-line arrest device: ratio * F(ratio * v), retraction spring, bottom-out stop."""
    # A fault only delays a device, so short of its nominal start nothing acts.
    if P[P_AR_ON] == 0.0 or a <= P[P_AR_POS]:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    present, s, shift = fault(P, P_AR_FAULT)
    if not present:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    x = a - (P[P_AR_POS] + shift)
    if x <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    r, big_r = ramp(x, P[P_ENG])
    ratio = P[P_AR_RATIO]
    speed2 = u * u + v * v
    # The line runs at ratio * |v|; its brake force F(ratio |v|) reaches the trolley times
    # ratio.  As a coefficient on v: ratio^2 * c(ratio^2 |v|^2).
    c = s * r * ratio * ratio * eddy_coefficient(ratio * ratio * speed2, P[P_AR_FP], P[P_AR_VC])
    spring = s * (P[P_AR_P0] * r + P[P_AR_K] * x)
    energy = s * (P[P_AR_P0] * big_r + 0.5 * P[P_AR_K] * x * x)
    over = x - P[P_AR_STROKE]
    if over > 0.0:  # bottomed out: the hard stop is structure, a fault does not weaken it
        spring += P[P_KBOT] * over
        energy += 0.5 * P[P_KBOT] * over * over
    return -c * u - spring, -c * v, energy, c * speed2, x, 1.0


@njit
def spring_arrestor(a, u, on, i_fault, position, k, preload, damping, stroke, stiffening,
                    d, k_bottom, P):
    """Damped spring or bungee on a line: ``k x (1 + s (x/stroke)^2)`` + preload + damping.

    The line cannot push: the spring and damper force is clipped at 0 (``push_only``: a rider
    moving back faster than the damper lets it follow slackens the line); the clipped part is
    counted as dissipated, so the energy books stay exact.
    """
    if on == 0.0 or a <= position:  # a fault only delays a device
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    present, s, shift = fault(P, i_fault)
    if not present:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    x = a - (position + shift)
    if x <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    r, big_r = ramp(x, d)
    q = x / stroke
    elastic = s * (preload * r + k * x * (1.0 + stiffening * q * q))
    energy = s * (preload * big_r + 0.5 * k * x * x + 0.25 * k * stiffening * x * x * q * q)
    total = push_only(elastic + s * damping * r * u)
    bottom = 0.0
    over = x - stroke
    if over > 0.0:
        bottom = k_bottom * over
        energy += 0.5 * k_bottom * over * over
    return -(total + bottom), 0.0, energy, (total - elastic) * u, x, 1.0


@njit
def arrestor(a, u, P):
    """Evaluate the spring or bungee arrestor group ``arrestor.*``."""
    return spring_arrestor(a, u, P[P_SA_ON], P_SA_FAULT, P[P_SA_POS], P[P_SA_K], P[P_SA_P0],
                           P[P_SA_C], P[P_SA_STROKE], P[P_SA_STIFF], P[P_ENG], P[P_KBOT], P)


@njit
def ead(a, u, P):
    """Evaluate the emergency arrest device ``ead.*``: a linear damped spring arrestor."""
    return spring_arrestor(a, u, P[P_EAD_ON], P_EAD_FAULT, P[P_EAD_POS], P[P_EAD_K],
                           P[P_EAD_P0], P[P_EAD_C], P[P_EAD_STROKE], 0.0, P[P_ENG],
                           P[P_KBOT], P)


@njit
def end_stop(a, u, P):
    """Buffer at ``span - clearance``: ``K(d) = k d / (1 - d/c)``, Hunt-Crossley damped.

    ``K`` derives from ``V = k c^2 (-ln(1 - d/c) - d/c)``, which is unbounded as the
    penetration ``d`` reaches the clearance ``c``: with finite energy the trolley can never
    reach the lower support.  The damped force ``K(d) (1 + alpha d')`` is clipped at 0 by
    ``push_only`` (a buffer does not pull).  Stages of a trial step beyond the support
    (rejected by the error control) see a large finite force rather than a singular one.
    """
    if P[P_ES_ON] == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    c = P[P_ES_CLEAR]
    x = a - (P[P_SPAN] - c)
    if x <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    q = max(1.0 - x / c, 1e-12)
    k = P[P_ES_K]
    elastic = k * x / q
    energy = k * c * c * (-math.log(q) - x / c)
    total = push_only(elastic * (1.0 + P[P_ES_ALPHA] * u))
    return -total, 0.0, energy, (total - elastic) * u, x, 1.0


@njit
def device_totals(a, u, v, P):
    """Sum of every device's force on the trolley and dissipated power: ``(F_a, F_f, pd)``.

    The enabled flags are tested here, before any call, so that a line without devices
    pays five comparisons per right-hand side and nothing else.
    """
    fa = 0.0
    ff = 0.0
    pd = 0.0
    if P[P_MB_ON] != 0.0:
        r = magnetic_brake(a, u, v, P)
        fa += r[0]
        ff += r[1]
        pd += r[3]
    if P[P_AR_ON] != 0.0:
        r = arrest_device(a, u, v, P)
        fa += r[0]
        ff += r[1]
        pd += r[3]
    if P[P_SA_ON] != 0.0:
        r = arrestor(a, u, P)
        fa += r[0]
        pd += r[3]
    if P[P_EAD_ON] != 0.0:
        r = ead(a, u, P)
        fa += r[0]
        pd += r[3]
    if P[P_ES_ON] != 0.0:
        r = end_stop(a, u, P)
        fa += r[0]
        pd += r[3]
    return fa, ff, pd


@njit
def device_potential(a, P):
    """Energy stored in the devices' springs and buffers at position ``a``, J."""
    return (arrest_device(a, 0.0, 0.0, P)[2] + arrestor(a, 0.0, P)[2] + ead(a, 0.0, P)[2]
            + end_stop(a, 0.0, P)[2])


@njit
def device_rows(a, u, v, P):
    """Each device's ``(F_a, F_f, V, pd, x, engaged)``, in ``DEVICE_NAMES`` order (a tuple)."""
    return (magnetic_brake(a, u, v, P), arrest_device(a, u, v, P), arrestor(a, u, P),
            ead(a, u, P), end_stop(a, u, P))


@njit
def device_readings(a, u, v, P, out):
    """Fill ``out[N_DEV, N_R]`` with each device's force, energy, power, stroke and state."""
    rows = device_rows(a, u, v, P)
    for i in range(N_DEV):
        for j in range(N_R):
            out[i, j] = rows[i][j]


def device_positions(params) -> dict[str, tuple[float, float]]:
    """Return each device's ``(engagement position, available stroke)`` along a, in m.

    Faults shift a late device; for the magnetic brake the stroke is the stretch length,
    for the end stop the clearance.  Used by the read-outs (and the summary) only.
    """
    out = {}
    for name, pos_key, stroke_key in (('magnetic_brake', 'magnetic_brake.start', None),
                                      ('arrest', 'arrest.engage_position', 'arrest.stroke'),
                                      ('arrestor', 'arrestor.position', 'arrestor.stroke'),
                                      ('ead', 'ead.position', 'ead.stroke')):
        shift = params[name + '.fault_distance'] if params[name + '.fault'] == 'late' else 0.0
        stroke = (params['magnetic_brake.end'] - params['magnetic_brake.start']
                  if stroke_key is None else params[stroke_key])
        out[name] = (params[pos_key] + shift, stroke)
    out['end_stop'] = (params['cable.span'] - params['end_stop.clearance'],
                       params['end_stop.clearance'])
    return out
