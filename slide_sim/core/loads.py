"""The run summary: what a designer reads off a run, from the read-outs the integrator kept.

The integrator folds every accepted step into ``ext`` (:mod:`slide_sim.core.extremes`); this
module turns it into the JSON-serialisable summary of ``Simulator.summary()`` and
``slide_sim simulate --json``, and judges the line's criteria on it
(:mod:`slide_sim.core.criteria`).

Every figure is named for the body it measures: ``trolley_...`` the attachment
point on the cable, ``rider_...`` the body's centre of mass, and unprefixed speeds that of the
combined centre of mass of trolley and rider, which only external forces change (it does not
swing with the pendulum).  Accelerations are always prefixed.
"""

import math
from typing import Any, NamedTuple

from slide_sim.core import criteria as crit
from slide_sim.core import devices as dev
from slide_sim.core import extremes as xt
from slide_sim.core import figures
from slide_sim.core.dynamics import Y_A
from slide_sim.core.units import KMH


class DeviceReading(NamedTuple):
    """One device's state now; forces on the trolley in the world frame (x = a, z up), N."""

    enabled: bool
    engaged: bool
    force_x: float
    force_z: float
    stroke: float            # travel into the device, m (for the end stop: the penetration)
    stroke_available: float  # m (magnetic brake: the stretch length; end stop: clearance)
    energy: float            # energy stored in its springs now, J
    power: float             # power it dissipates now, W


class Reading:
    """What a figure's ``value`` reads: the read-outs, the parameters, the final state.

    ``s`` holds the figures computed so far (flat keys, table order), so a derived figure can
    use those before it.
    """

    X, XD, XO = xt.X, xt.XD, xt.XO
    X_ENV, ENV_Z_MIN, N_BINS = xt.X_ENV, xt.ENV_Z_MIN, xt.N_BINS
    device_names = dev.DEVICE_NAMES
    obstacle_numbers = tuple(range(1, xt.N_OBST + 1))

    def __init__(self, ext, params, P, y, t, drift, scale, rest_point=None):
        self.ext, self.params, self.P, self.y, self.t = ext, params, P, y, t
        self.drift, self.scale = drift, scale
        # The loaded line's rest point, where a stranded rider settles (a static solve the
        # simulator knows how to make: Simulator.rest_point), asked only for a stranded rider.
        self.rest_point = rest_point or (lambda: None)
        self.vel = xt.velocities(y, P)
        self.position = float(y[Y_A])
        self.lateral = bool(len(y) > xt.N_Y)
        self.places = dev.device_positions(params)
        self.s: dict[str, Any] = {}

    def slot(self, i: int) -> float:
        return float(self.ext[i])

    def finite(self, i: int) -> float | None:
        value = self.ext[i]
        return float(value) if math.isfinite(value) else None

    def kmh(self, i: int) -> float | None:
        value = self.ext[i]
        return float(value) * KMH if math.isfinite(value) else None

    def device_base(self, d: str) -> int:
        return xt.X_DEV + xt.XD_N * dev.DEVICE_NAMES.index(d)

    def obstacle_base(self, i: int) -> int:
        return xt.X_CLEAR + xt.XO_N * (i - 1)


_ITEMS = {'device': dev.DEVICE_NAMES, 'obstacle': Reading.obstacle_numbers}


def _slot_value(r: Reading, f: figures.Figure):
    """Return a kernel figure's default value: its slot, in the row's unit."""
    i = getattr(r.X, f.slot)
    if f.unit == 'km/h':
        return r.kmh(i)
    if f.fold == 'first':
        return r.finite(i)
    return r.slot(i)


def _evaluate(r: Reading) -> dict[str, Any]:
    """Every figure of the table that the kernel and the run give, flat, in table order."""
    for f in figures.FIGURES:
        if f.source != 'run':
            continue
        if f.per is None:
            r.s[f.key] = f.value(r) if f.value is not None else _slot_value(r, f)
            continue
        for item in _ITEMS[f.per]:
            if f.only is None or f.only(item):
                r.s[f.key.format(item=item)] = f.value(r, item)
    return r.s


def nest(flat: dict[str, Any]) -> dict[str, Any]:
    """Return a flat summary with its dotted keys as nested dicts (the JSON's shape)."""
    out: dict[str, Any] = {}
    for key, value in flat.items():
        node = out
        *parents, leaf = key.split('.')
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    return out


def summary(ext, params, P, y, t: float, drift: float, scale: float,
            rest_point=None) -> dict[str, Any]:
    """Return the run summary from the read-outs ``ext`` at the state ``y`` and time ``t``.

    ``P`` is the packed parameter array of ``params``. ``drift`` is the relative energy
    drift and ``scale`` its energy scale (the simulator knows the energies). The figures are
    those of the table (:mod:`slide_sim.core.figures`) whose source is the run; the callers
    add theirs (``sim_time_s``, ``steps``, ...). The line's criteria are judged on them.
    ``rest_point()`` returns the loaded line's rest point (a stranded rider's low point).
    """
    flat = _evaluate(Reading(ext, params, P, y, t, drift, scale, rest_point))
    s = nest(flat)
    judged = crit.judge(crit.line_criteria(params), flat)
    s['criteria'] = judged
    s['criteria_pass'] = all(c['pass'] for c in judged.values())
    s['criteria_failed'] = [name for name, c in judged.items() if not c['pass']]
    return s


def passed_support_warning(summary: dict) -> str | None:
    """Return the warning for a trolley that left the line past a support, or None.

    Every entry point says it (the node's log, ``slide_sim simulate`` and ``report`` on
    stderr): the model of a real line ends at its supports.
    """
    passed = summary.get('passed_support') or {}
    if passed.get('time_s') is None:
        return None
    speed = passed.get('speed_kmh')
    return (f'the trolley passed the {passed["support"]} support at t = '
            f'{passed["time_s"]:.3f} s'
            + ('' if speed is None else f', at {speed:.2f} km/h (trolley and rider)')
            + '; the line ends there: what follows is outside the model of a real line')


def clearance_envelope(ext, span: float) -> dict[str, list]:
    """Return the rider's clearance envelope: per bin of x reached, its least and largest y, z.

    The rider's centre of mass, world frame (z up), in ``extremes.N_BINS`` bins of x along the
    span: ``x_m`` (the bin's centre), ``y_min_m``, ``y_max_m``, ``z_min_m``, ``z_max_m``.
    """
    out = {'x_m': [], 'y_min_m': [], 'y_max_m': [], 'z_min_m': [], 'z_max_m': []}
    width = span / xt.N_BINS
    for i in range(xt.N_BINS):
        base = xt.X_ENV + 4 * i
        if not math.isfinite(ext[base + xt.ENV_Z_MIN]):
            continue
        out['x_m'].append((i + 0.5) * width)
        out['y_min_m'].append(float(ext[base + xt.ENV_Y_MIN]))
        out['y_max_m'].append(float(ext[base + xt.ENV_Y_MAX]))
        out['z_min_m'].append(float(ext[base + xt.ENV_Z_MIN]))
        out['z_max_m'].append(float(ext[base + xt.ENV_Z_MAX]))
    return out
