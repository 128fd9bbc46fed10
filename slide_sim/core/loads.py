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


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def _kmh(value: float) -> float | None:
    return float(value) * KMH if math.isfinite(value) else None


def _devices(ext, params) -> dict[str, dict[str, Any]]:
    places = dev.device_positions(params)
    out = {}
    for i, name in enumerate(dev.DEVICE_NAMES):
        base = xt.X_DEV + xt.XD_N * i
        enabled = bool(params[name + '.enabled'])
        position, available = places[name]
        stroke = float(ext[base + xt.XD_STROKE])
        entry = {
            'enabled': enabled,
            'fault': params[name + '.fault'] if name != 'end_stop' else 'none',
            'mount': params[name + '.mount'],
            'position_m': position,
            'entry_time_s': _finite(ext[base + xt.XD_T_ARR]),
            'entry_speed_kmh': _kmh(ext[base + xt.XD_V_CM]),
            'rider_entry_speed_kmh': _kmh(ext[base + xt.XD_V_BODY]),
            'trolley_entry_speed_kmh': _kmh(ext[base + xt.XD_V_ARR]),
            'max_stroke_m': stroke,
            # A device that is off has no stroke (its start and end may be anything).
            'stroke_available_m': available if enabled else None,
            'peak_force_n': float(ext[base + xt.XD_FORCE]),
            'work_j': float(ext[base + xt.XD_WORK]),
        }
        if name in crit.STROKED:
            entry['bottomed_out'] = enabled and stroke > available
        if name in crit.RATED:
            entry['rated_entry_speed_kmh'] = params[name + '.rated_entry_speed'] * KMH
            entry['rated_mass_min_kg'] = params[name + '.rated_mass_min']
            entry['rated_mass_max_kg'] = params[name + '.rated_mass_max']
        out[name] = entry
    return out


def _obstacles(ext, params) -> dict[str, dict[str, Any]]:
    """Each obstacle's least clearance to the rider and the rider's x then (None: off)."""
    out = {}
    for i in range(xt.N_OBST):
        on = params[f'obstacle{i + 1}.enabled']
        out[f'obstacle{i + 1}'] = {
            'enabled': bool(on),
            'clearance_m': _finite(ext[xt.X_CLEAR + 2 * i]) if on else None,
            'at_x_m': _finite(ext[xt.X_CLEAR + 2 * i + 1]) if on else None}
    return out


def _passed(ext) -> dict[str, Any]:
    t = _finite(ext[xt.X_PASS_T])
    side = ext[xt.X_PASS_SIDE]
    return {'support': None if t is None else
            ('lower' if side == xt.PASSED_LOWER else 'upper'),
            'time_s': t, 'speed_kmh': _kmh(ext[xt.X_PASS_V]) if t is not None else None,
            'trolley_speed_kmh': _kmh(ext[xt.X_PASS_VT]) if t is not None else None}


def summary(ext, params, P, y, t: float, drift: float, scale: float) -> dict[str, Any]:
    """Return the run summary from the read-outs ``ext`` at the state ``y`` and time ``t``.

    ``P`` is the packed parameter array of ``params``.

    ``drift`` is the relative energy drift and ``scale`` its energy scale (the simulator
    knows the energies).  The run-control figures (``sim_time_s``, ``steps``, ...) are added by
    the callers.
    """
    arrived = math.isfinite(ext[xt.X_T_ARR])
    devices = _devices(ext, params)
    first = min((n for n in dev.DEVICE_NAMES if n != 'end_stop'
                 and devices[n]['entry_time_s'] is not None),
                key=lambda n: devices[n]['entry_time_s'], default=None)
    vt, vb, vcm, _, _, _ = xt.velocities(y, P)
    rest_t = _finite(ext[xt.X_REST_T])
    rest_a = float(ext[xt.X_REST_A])
    landing_t = _finite(ext[xt.X_LZ_T])
    lo, hi = params['landing.start'], params['landing.end']
    max_tension = float(ext[xt.X_TENSION])
    breaking = params['cable.breaking_load']
    a_max = float(ext[xt.X_A_MAX])
    s = {
        # Arrival at the lower support: located by the integrator.
        'arrival_time_s': _finite(ext[xt.X_T_ARR]),
        'arrival_speed_kmh': _kmh(ext[xt.X_V_ARR_CM]) if arrived else None,
        'rider_arrival_speed_kmh': _kmh(ext[xt.X_V_ARR_BODY]) if arrived else None,
        'trolley_arrival_speed_kmh': _kmh(ext[xt.X_V_ARR]) if arrived else None,
        'passed_support': _passed(ext),
        'max_speed_kmh': float(ext[xt.X_CM_SPEED]) * KMH,
        'rider_max_speed_kmh': float(ext[xt.X_BODY_SPEED]) * KMH,
        'trolley_max_speed_kmh': float(ext[xt.X_SPEED]) * KMH,
        'rider_max_decel_g': float(ext[xt.X_BODY_DECEL]),
        'trolley_max_decel_g': float(ext[xt.X_DECEL]),
        'rider_mass_kg': params['body.mass'],
        'max_tension_n': max_tension,
        'max_sag_m': float(ext[xt.X_F]),
        'max_sag_below_chord_m': float(ext[xt.X_SAG]),
        'theta_min_rad': float(ext[xt.X_TH_MIN]),
        'theta_max_rad': float(ext[xt.X_TH_MAX]),
        'energy_drift_rel': drift,
        'energy_scale_j': scale,
        'integrator_steps': int(ext[xt.X_ACC_STEPS]),
        'rejected_steps': int(ext[xt.X_REJ_STEPS]),
        # The end of the line.
        'devices': devices,
        'first_device': first,
        'first_device_entry_speed_kmh': devices[first]['entry_speed_kmh'] if first else None,
        'first_device_rider_entry_speed_kmh': (devices[first]['rider_entry_speed_kmh']
                                               if first else None),
        'first_device_trolley_entry_speed_kmh': (devices[first]['trolley_entry_speed_kmh']
                                                 if first else None),
        'end_stop_impact_speed_kmh': devices['end_stop']['entry_speed_kmh'],
        'max_position_m': a_max,
        'rollback_m': a_max - float(ext[xt.X_A_MIN_AFTER]),
        'final_position_m': float(y[Y_A]),
        'final_speed_kmh': vcm * KMH,
        'rider_final_speed_kmh': vb * KMH,
        'trolley_final_speed_kmh': vt * KMH,
        # At rest (extremes._fold_rest): the first time the trolley's mean speed over
        # landing.hold_time fell below devices.rest_speed, where, and what it crept since.
        'rest_time_s': rest_t,
        'rest_position_m': rest_a if rest_t is not None else None,
        'creep_since_rest_m': float(y[Y_A]) - rest_a if rest_t is not None else None,
        'creep_speed_kmh': (abs(float(y[Y_A]) - rest_a) / (t - rest_t) * KMH
                            if rest_t is not None and t > rest_t else None),
        'landing_rest_time_s': landing_t,
        'landing_rest_position_m': _finite(ext[xt.X_LZ_A]),
        # Where the run ended against the landing zone (None: the line has none).
        'ends_in_landing_zone': (lo <= float(y[Y_A]) <= hi) if hi > lo else None,
        # The rider's loads (the body's centre of mass, kinematic, gravity not included).
        'rider_peak_acceleration_g': float(ext[xt.X_ACC]),
        'rider_peak_acceleration_x_g': float(ext[xt.X_ACC_X]),
        'rider_peak_acceleration_z_g': float(ext[xt.X_ACC_Z]),
        'rider_acceleration_level_g': params['criteria.acceleration_level_g'],
        'rider_time_above_level_s': float(ext[xt.X_T_ABOVE]),
        'rider_max_onset_rate_gps': float(ext[xt.X_JERK]),
        # Loads on the structures: the cable's force on each anchor, and with the reactions
        # of the devices mounted on that support (see extremes._fold_interval).
        'anchor_a_peak_x_n': float(ext[xt.X_AX]),
        'anchor_a_peak_z_n': float(ext[xt.X_AZ]),
        'anchor_b_peak_x_n': float(ext[xt.X_BX]),
        'anchor_b_peak_z_n': float(ext[xt.X_BZ]),
        'anchor_a_peak_force_n': float(ext[xt.X_ANCHOR_A]),
        'anchor_b_peak_force_n': float(ext[xt.X_ANCHOR_B]),
        'anchor_peak_force_n': max(float(ext[xt.X_ANCHOR_A]), float(ext[xt.X_ANCHOR_B])),
        'structure_a_peak_load_n': float(ext[xt.X_STRUCT_A]),
        'structure_b_peak_load_n': float(ext[xt.X_STRUCT_B]),
        # Across the line (0 in the planar model): the rider's swing, the trolley's
        # and the rider's lateral offsets, the rider's lateral acceleration, the rider's
        # lowest point (world z, for the clearance over the ground).
        'lateral_model': bool(len(y) > xt.N_Y),
        'lateral_swing_max_rad': float(ext[xt.X_PHI_MAX]),
        'rider_lateral_offset_max_m': float(ext[xt.X_YB_MAX]),
        'trolley_lateral_offset_max_m': float(ext[xt.X_Y_MAX]),
        'rider_lateral_peak_acceleration_g': float(ext[xt.X_ACC_LAT]),
        'rider_lowest_z_m': _finite(min(ext[xt.X_ENV + 4 * i + xt.ENV_Z_MIN]
                                        for i in range(xt.N_BINS))),
        'obstacles': _obstacles(ext, params),
        'clearance_min_m': min((c for c in (_finite(ext[xt.X_CLEAR + 2 * i])
                                            for i in range(xt.N_OBST)) if c is not None),
                               default=None),
        'anchor_a_peak_y_n': float(ext[xt.X_AY]),
        'anchor_b_peak_y_n': float(ext[xt.X_BY]),
        'cable_breaking_load_n': breaking,
        'cable_safety_factor': breaking / max_tension if max_tension > 0.0 else None,
    }
    judged = crit.judge(crit.line_criteria(params), crit.flatten(s))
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
