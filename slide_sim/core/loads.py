"""What a designer reads off a run at the end of the line: devices, rider loads, anchors, criteria.

The integrator keeps the raw extremes at every accepted step (``integrator.X_*``); this module
turns them into the JSON-serialisable part of ``Simulator.summary()`` and checks each design
criterion (``criteria.*`` parameters) as ``{'value': ..., 'limit': ..., 'pass': bool}``.
Limits, their defaults and their sources: ``docs/model.md``, "Designer read-outs".
"""

import math
from typing import Any, NamedTuple

from slide_sim.core import devices as dev
from slide_sim.core import integrator as itg
from slide_sim.core.dynamics import Y_A, Y_U, Y_V

KMH = 3.6
# Devices whose stroke ends in a hard stop: using more than the stroke fails the criterion.
STROKED = ('arrest', 'arrestor', 'ead')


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


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _criterion(value, limit, ok: bool) -> dict[str, Any]:
    return {'value': value, 'limit': limit, 'pass': bool(ok)}


def end_of_line_summary(ext, params, y, t: float, max_tension: float) -> dict[str, Any]:
    """Return the end-of-line summary entries from the extremes ``ext`` of a run."""
    places = dev.device_positions(params)
    devices = {}
    first, first_t = None, math.inf
    for i, name in enumerate(dev.DEVICE_NAMES):
        base = itg.X_DEV + itg.XD_N * i
        t_arr = _finite(ext[base + itg.XD_T_ARR])
        v_arr = _finite(ext[base + itg.XD_V_ARR])
        position, available = places[name]
        stroke = float(ext[base + itg.XD_STROKE])
        entry = {
            'enabled': bool(params[name + '.enabled']),
            'fault': params[name + '.fault'] if name != 'end_stop' else 'none',
            'position_m': position,
            'arrival_time_s': t_arr,
            'arrival_speed_kmh': v_arr * KMH if v_arr is not None else None,
            'max_stroke_m': stroke,
            'stroke_available_m': available,
            'peak_force_n': float(ext[base + itg.XD_FORCE]),
            'work_j': float(ext[base + itg.XD_WORK]),
        }
        if name in STROKED:
            entry['bottomed_out'] = stroke > available
        devices[name] = entry
        if t_arr is not None and t_arr < first_t and name != 'end_stop':
            first, first_t = name, t_arr
    speed = math.hypot(y[Y_U], y[Y_V])
    rest_speed = params['devices.rest_speed']
    at_rest = speed <= rest_speed
    breaking = params['cable.breaking_load']
    safety = breaking / max_tension if max_tension > 0.0 else None
    impact = devices['end_stop']['arrival_speed_kmh']
    a_max = float(ext[itg.X_A_MAX])
    out = {
        'devices': devices,
        'first_device': first,
        'first_device_arrival_speed_kmh': devices[first]['arrival_speed_kmh'] if first else None,
        'end_stop_impact_speed_kmh': impact,
        'max_position_m': a_max,
        'rollback_m': a_max - float(ext[itg.X_A_MIN_AFTER]),
        'final_position_m': float(y[Y_A]),
        'final_speed_kmh': speed * KMH,
        'rest_time_s': float(ext[itg.X_T_MOVING]) if at_rest else None,
        'rider_peak_acceleration_g': float(ext[itg.X_ACC]),
        'rider_peak_acceleration_x_g': float(ext[itg.X_ACC_X]),
        'rider_peak_acceleration_z_g': float(ext[itg.X_ACC_Z]),
        'rider_acceleration_level_g': params['criteria.acceleration_level_g'],
        'rider_time_above_level_s': float(ext[itg.X_T_ABOVE]),
        'rider_max_onset_rate_gps': float(ext[itg.X_JERK]),
        'anchor_a_peak_x_n': float(ext[itg.X_AX]),
        'anchor_a_peak_z_n': float(ext[itg.X_AZ]),
        'anchor_b_peak_x_n': float(ext[itg.X_BX]),
        'anchor_b_peak_z_n': float(ext[itg.X_BZ]),
        'anchor_peak_force_n': max_tension,
        'cable_breaking_load_n': breaking,
        'cable_safety_factor': safety,
    }
    criteria = {
        'rider_peak_acceleration_g': _criterion(
            out['rider_peak_acceleration_g'], params['criteria.max_acceleration_g'],
            out['rider_peak_acceleration_g'] <= params['criteria.max_acceleration_g']),
        'rider_time_above_level_s': _criterion(
            out['rider_time_above_level_s'], params['criteria.max_time_above_level_s'],
            out['rider_time_above_level_s'] <= params['criteria.max_time_above_level_s']),
        'rider_max_onset_rate_gps': _criterion(
            out['rider_max_onset_rate_gps'], params['criteria.max_onset_rate_gps'],
            out['rider_max_onset_rate_gps'] <= params['criteria.max_onset_rate_gps']),
        'end_stop_impact_speed_kmh': _criterion(
            impact, params['criteria.max_end_stop_speed_kmh'],
            impact is None or (impact <= params['criteria.max_end_stop_speed_kmh']
                               and params['criteria.max_end_stop_speed_kmh'] > 0.0)),
        'cable_safety_factor': _criterion(
            safety, params['criteria.min_safety_factor'],
            safety is not None and safety >= params['criteria.min_safety_factor']),
        'comes_to_rest': _criterion(out['rest_time_s'], t, at_rest),
    }
    for name in STROKED:
        if devices[name]['enabled']:
            criteria[f'{name}_stroke_m'] = _criterion(
                devices[name]['max_stroke_m'], devices[name]['stroke_available_m'],
                not devices[name]['bottomed_out'])
    out['criteria'] = criteria
    out['criteria_pass'] = all(c['pass'] for c in criteria.values())
    return out
