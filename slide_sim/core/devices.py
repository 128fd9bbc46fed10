"""Braking devices at the end of the line and the end stop, as forces on the trolley.

The devices are the entries of the one device table (``core/device_table.py``), each off
unless a scenario enables it; each is an instance of a kind, whose force law lives here
(equations, parameters and sources: ``docs/model.md``, "Braking devices and the end of the
line"):

============  ==================================================================  ===========
kind          law                                                                 devices
============  ==================================================================  ===========
eddy_stretch  passive eddy-current brake on the stretch [start, end]              magnetic_brake
line_arrest   trolley-line arrest device (zipSTOP-like): a line paid out against  arrest
              its own eddy brake through a ratio, retraction spring, bottoms out
spring        spring or bungee with damping on a line, bottoms out past the       arrestor, ead
              stroke
buffer        stiff buffer before the lower support, its stiffness unbounded at   end_stop
              the support
============  ==================================================================  ===========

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

import numpy as np

from slide_sim.core import device_table as table
from slide_sim.core._jit import njit
from slide_sim.core.slots import SLOT

DEVICE_NAMES = table.NAMES
N_DEV = len(DEVICE_NAMES)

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

# The device table (core/device_table.py) as the arrays the kernels read (compile-time
# constants for numba): per device its kind, the slots of its enabled and fault rows (-1:
# no faults) and of its kind's parameters, in the kind's row order (-1 pads).
KIND_NAMES = tuple(table.KINDS)
K_EDDY, K_LINE, K_SPRING, K_BUFFER = (KIND_NAMES.index(k) for k in
                                      ('eddy_stretch', 'line_arrest', 'spring', 'buffer'))
DEV_KIND = np.array([KIND_NAMES.index(d.kind) for d in table.DEVICES], dtype=np.int64)
DEV_ON = np.array([SLOT[f'{d.name}.enabled'] for d in table.DEVICES], dtype=np.int64)
DEV_FAULT = np.array([SLOT[f'{d.name}.fault'] if table.kind(d).faults else -1
                      for d in table.DEVICES], dtype=np.int64)
_WIDTH = max(len(k.rows) for k in table.KINDS.values())
DEV_PAR = np.array([[SLOT[f'{d.name}.{row[0]}'] for row in table.kind(d).rows]
                    + [-1] * (_WIDTH - len(table.kind(d).rows)) for d in table.DEVICES],
                   dtype=np.int64)
DEV_MOUNT = np.array([SLOT[f'{d.name}.mount'] for d in table.DEVICES], dtype=np.int64)

# The fault rows follow each device's 'fault' row (generated so; checked at import, so that a
# reordered table fails loudly, not silently).
for _d in table.DEVICES:
    if table.kind(_d).faults:
        assert SLOT[_d.name + '.fault_factor'] == SLOT[_d.name + '.fault'] + 1
        assert SLOT[_d.name + '.fault_distance'] == SLOT[_d.name + '.fault'] + 2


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
def push_only(force, r=1.0):
    """``max(force, 0)`` with its corner rounded over +-``r`` CLIP_BAND N (C1, >= the force).

    A line or a buffer cannot pull; the rounded corner keeps the force C1 where a
    rebounding damper lets go.  ``r`` is the device's engagement ramp (:func:`ramp`): the
    corner narrows to nothing as the device engages, so the force starts from 0 there (a
    corner of full width would start it at CLIP_BAND / 4: a step in the force).
    """
    band = CLIP_BAND * r
    if force >= band:
        return force
    if force <= -band:
        return 0.0
    return (force + band) ** 2 / (4.0 * band)


@njit
def fault(P, i_fault):
    """Return ``(present, strength, shift)`` of the device whose fault row is ``i_fault``.

    ``i_fault`` < 0: a device without faults (the end stop).
    """
    if i_fault < 0:
        return True, 1.0, 0.0
    kind = P[i_fault]
    if kind == FAULT_ABSENT:
        return False, 0.0, 0.0
    if kind == FAULT_WEAKENED:
        return True, P[i_fault + 1], 0.0
    if kind == FAULT_LATE:
        return True, 1.0, P[i_fault + 2]
    return True, 1.0, 0.0


_OFF = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@njit
def eddy_stretch(a, u, v, P, i_fault, s):
    """Passive eddy-current brake on ``[start, end]``, ramped in over the engagement distance.

    ``s``: the slots of the kind's rows (start, end, peak_force, critical_speed).
    """
    # A fault only delays a device, so short of its nominal start nothing acts.
    if a <= P[s[0]]:
        return _OFF
    present, strength, shift = fault(P, i_fault)
    if not present:
        return _OFF
    lo = P[s[0]] + shift
    hi = P[s[1]] + shift
    x = a - lo
    if x <= 0.0:
        return _OFF
    if a >= hi:
        return 0.0, 0.0, 0.0, 0.0, hi - lo, 0.0
    d = P[P_ENG]
    w = ramp(x, d)[0] * ramp(hi - a, d)[0]
    speed2 = u * u + v * v
    c = strength * w * eddy_coefficient(speed2, P[s[2]], P[s[3]])
    return -c * u, -c * v, 0.0, c * speed2, x, 1.0


@njit
def line_arrest(a, u, v, P, i_fault, s):
    """Trolley-line arrest device: ratio * F(ratio * v), retraction spring, bottom-out stop.

    ``s``: engage_position, ratio, peak_force, critical_speed, stroke, retraction_preload,
    retraction_stiffness.
    """
    if a <= P[s[0]]:  # a fault only delays a device
        return _OFF
    present, strength, shift = fault(P, i_fault)
    if not present:
        return _OFF
    x = a - (P[s[0]] + shift)
    if x <= 0.0:
        return _OFF
    r, big_r = ramp(x, P[P_ENG])
    ratio = P[s[1]]
    speed2 = u * u + v * v
    # The line runs at ratio * |v|; its brake force F(ratio |v|) reaches the trolley times
    # ratio.  As a coefficient on v: ratio^2 * c(ratio^2 |v|^2).
    c = strength * r * ratio * ratio * eddy_coefficient(ratio * ratio * speed2, P[s[2]],
                                                        P[s[3]])
    spring = strength * (P[s[5]] * r + P[s[6]] * x)
    energy = strength * (P[s[5]] * big_r + 0.5 * P[s[6]] * x * x)
    over = x - P[s[4]]
    if over > 0.0:  # bottomed out: the hard stop is structure, a fault does not weaken it
        spring += P[P_KBOT] * over
        energy += 0.5 * P[P_KBOT] * over * over
    return -c * u - spring, -c * v, energy, c * speed2, x, 1.0


@njit
def spring(a, u, P, i_fault, s):
    """Damped spring or bungee on a line: ``k x (1 + s (x/stroke)^2)`` + preload + damping.

    ``s``: position, stiffness, preload, damping, stroke, stiffening.  The line cannot push:
    the spring and damper force is clipped at 0 (``push_only``: a rider moving back faster
    than the damper lets it follow slackens the line); the clipped part is counted as
    dissipated, so the energy books stay exact.
    """
    position = P[s[0]]
    if a <= position:  # a fault only delays a device
        return _OFF
    present, strength, shift = fault(P, i_fault)
    if not present:
        return _OFF
    x = a - (position + shift)
    if x <= 0.0:
        return _OFF
    k, preload, damping, stroke, stiffening = P[s[1]], P[s[2]], P[s[3]], P[s[4]], P[s[5]]
    r, big_r = ramp(x, P[P_ENG])
    q = x / stroke
    elastic = strength * (preload * r + k * x * (1.0 + stiffening * q * q))
    energy = strength * (preload * big_r + 0.5 * k * x * x
                         + 0.25 * k * stiffening * x * x * q * q)
    total = push_only(elastic + strength * damping * r * u, r)
    bottom = 0.0
    over = x - stroke
    if over > 0.0:
        bottom = P[P_KBOT] * over
        energy += 0.5 * P[P_KBOT] * over * over
    return -(total + bottom), 0.0, energy, (total - elastic) * u, x, 1.0


@njit
def buffer(a, u, P, s):
    """Buffer at ``span - clearance``: ``K(d) = k d / (1 - d/c)``, Hunt-Crossley damped.

    ``s``: clearance, stiffness, damping.  ``K`` derives from ``V = k c^2 (-ln(1 - d/c) -
    d/c)``, which is unbounded as the penetration ``d`` reaches the clearance ``c``: with
    finite energy the trolley can never reach the lower support.  The damped force
    ``K(d) (1 + alpha d')`` is clipped at 0 by ``push_only`` (a buffer does not pull).
    Stages of a trial step beyond the support (rejected by the error control) see a large
    finite force rather than a singular one.
    """
    c = P[s[0]]
    x = a - (P[P_SPAN] - c)
    if x <= 0.0:
        return _OFF
    q = max(1.0 - x / c, 1e-12)
    k = P[s[1]]
    elastic = k * x / q
    energy = k * c * c * (-math.log(q) - x / c)
    total = push_only(elastic * (1.0 + P[s[2]] * u), ramp(x, P[P_ENG])[0])
    return -total, 0.0, energy, (total - elastic) * u, x, 1.0


@njit
def device_row(i, a, u, v, P):
    """Device ``i``'s ``(F_a, F_f, V, pd, x, engaged)`` now (zeros when it is off)."""
    if P[DEV_ON[i]] == 0.0:
        return _OFF
    kind = DEV_KIND[i]
    s = DEV_PAR[i]
    if kind == K_EDDY:
        return eddy_stretch(a, u, v, P, DEV_FAULT[i], s)
    if kind == K_LINE:
        return line_arrest(a, u, v, P, DEV_FAULT[i], s)
    if kind == K_SPRING:
        return spring(a, u, P, DEV_FAULT[i], s)
    return buffer(a, u, P, s)


@njit
def device_totals(a, u, v, P):
    """Sum of every device's force on the trolley and dissipated power: ``(F_a, F_f, pd)``.

    The enabled flags are tested first, so that a line without devices pays one comparison
    per device and right-hand side and nothing else.
    """
    fa = 0.0
    ff = 0.0
    pd = 0.0
    for i in range(N_DEV):
        if P[DEV_ON[i]] != 0.0:
            r = device_row(i, a, u, v, P)
            fa += r[0]
            ff += r[1]
            pd += r[3]
    return fa, ff, pd


@njit
def device_potential(a, P):
    """Energy stored in the devices' springs and buffers at position ``a``, J."""
    total = 0.0
    for i in range(N_DEV):
        total += device_row(i, a, 0.0, 0.0, P)[2]
    return total


@njit
def device_readings(a, u, v, P, out):
    """Fill ``out[N_DEV, N_R]`` with each device's force, energy, power, stroke and state."""
    for i in range(N_DEV):
        row = device_row(i, a, u, v, P)
        for j in range(N_R):
            out[i, j] = row[j]


@njit
def device_starts(P, out):
    """Fill ``out[N_DEV]`` with each device's engagement position along a (inf: off or absent)."""
    for i in range(N_DEV):
        out[i] = math.inf
        if P[DEV_ON[i]] == 0.0:
            continue
        if DEV_KIND[i] == K_BUFFER:
            out[i] = P[P_SPAN] - P[DEV_PAR[i, 0]]
            continue
        present, _, shift = fault(P, DEV_FAULT[i])
        if present:
            out[i] = P[DEV_PAR[i, 0]] + shift


def device_positions(params) -> dict[str, tuple[float, float]]:
    """Return each device's ``(engagement position, available stroke)`` along a, in m.

    Faults shift a late device; for a magnetic stretch the stroke is its length, for the end
    stop its clearance (``device_table.engagement``).  Used by the read-outs only.
    """
    return {d.name: table.engagement(params, d) for d in table.DEVICES}
