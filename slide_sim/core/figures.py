"""The one table of summary figures: every figure a run, a recording or a campaign reports.

A row is a figure: its key in the summary (nested parts joined by dots, as
:func:`slide_sim.core.criteria.flatten` names them), label, unit and format, the body it
measures, where it is shown, and where its value comes from:

* a **kernel** figure folds into a slot of the run's read-out array (``slot``, with the
  value the slot starts from and the rule it folds by along the continuous ride: ``max`` and
  ``min`` (the ride's extreme, located between the integrator's steps), ``sum`` (integrated
  along the steps), ``first`` (the first instant it happens, located), ``at_peak`` (taken at
  the located peak of another slot)); the integrator folds it
  (:mod:`slide_sim.core.extremes`, which lays its slots out from this table and makes every
  ``max`` and ``min`` row a peak of each point of the ride) and
  :mod:`slide_sim.core.loads` reads it back through ``value`` (default: the slot,
  in the row's unit, None where the slot never got a finite value);
* a **derived** figure has no slot: ``value(reading)`` computes it from other slots, the
  parameters or the figures before it (:class:`Reading`);
* a **caller** figure is set by the entry point that knows it (``wall_time_s`` by the CLI and
  the node, ``steps`` by the run loop); the table gives its label and unit only;
* a **recording** figure exists only in the summary of a recorded run
  (:mod:`slide_sim.analysis.load`, ``slide_sim report``).

Every list of figures is made from this table: the kernel's slots and start values, the
summary dictionary and its JSON, ``slide_sim simulate``'s table and the node's summary line
(:mod:`slide_sim.summary_text`), ``slide_sim report``'s table, the campaign's results columns
(one per flat summary key) and the check that a criterion names a figure that exists.

Adding a figure is one row here plus its fold in :mod:`slide_sim.core.extremes` (a ``max`` or
``min`` kernel figure: its value at a point of the ride, one line in ``_values``), or one row
with its ``value`` (a derived one).

Bodies (docs/model.md, "Designer read-outs"): ``trolley`` the attachment point on the cable,
``rider`` the body's centre of mass, ``combined`` the centre of mass of both (only external
forces change it: the unprefixed speeds), ``cable``, ``anchors`` (the cable's force on each
support), ``structure`` (with the devices' reactions), ``devices``, ``line``, ``run``.

Where a figure is shown (``shown``): ``table`` (``slide_sim simulate``), ``line`` (the node's
one-line summary and its final /diagnostics status), ``report`` (``slide_sim report``),
``envelope`` (a design figure a campaign report draws over its cases).
``when`` limits a row to runs that have it: ``lateral`` (the 3D model), ``obstacles``,
``ground`` (a ``ground.profile``).
"""

from dataclasses import dataclass
import math
from typing import Any, Callable

from slide_sim.core.units import KMH

INF = math.inf
NAN = math.nan
# Units converted on the way out of a slot (the kernel works in SI: m/s).
_SCALE = {'km/h': KMH}


@dataclass(frozen=True)
class Figure:
    """One summary figure; see the module docstring."""

    key: str
    label: str = ''
    unit: str = ''
    fmt: str = '.3f'
    body: str = 'run'
    shown: tuple[str, ...] = ()
    slot: str | None = None          # kernel figures: the read-out slot it folds into
    fold: str | None = None          # max | min | sum | first | at_peak
    start: float | None = None       # the slot's value before any state is folded
    value: Callable[..., Any] | None = None   # derived: value(reading) (or (reading, item))
    source: str = 'run'              # run | caller | recording
    when: str | None = None          # lateral | obstacles | ground: shown only for such runs
    per: str | None = None           # device | obstacle: one figure per item ({item} in key)
    only: Callable[[str], bool] | None = None  # per-item rows: the items it applies to
    missing: str = 'not reached'     # what a value of None reads as in text


def _arrived(r) -> bool:
    return math.isfinite(r.ext[r.X.t_arrival])


def _devices_first(r):
    entered = [(r.s[f'devices.{d}.entry_time_s'], d) for d in r.device_names
               if d != 'end_stop' and r.s[f'devices.{d}.entry_time_s'] is not None]
    return min(entered, key=lambda e: e[0])[1] if entered else None


def _first(field):
    def value(r):
        first = r.s['first_device']
        return r.s[f'devices.{first}.{field}'] if first else None
    return value


def _rest(r, slot):
    rest_t = r.finite(r.X.rest_time)
    return r.slot(slot) if rest_t is not None else None


def _creep_speed(r):
    rest_t = r.finite(r.X.rest_time)
    if rest_t is None or not r.t > rest_t:
        return None
    return abs(r.position - r.slot(r.X.rest_position)) / (r.t - rest_t) * KMH


def _lowest_z(r):
    lowest = min(r.ext[r.X_ENV + 4 * i + r.ENV_Z_MIN] for i in range(r.N_BINS))
    return float(lowest) if math.isfinite(lowest) else None


def _ground_clearance(r):
    """Return the feet's least height above the ground over the envelope's bins, and the x.

    Per bin of x the rider's lowest centre of mass less ``body.feet_distance`` against the
    ground's highest point in the bin (conservative by up to a bin's slope of the ground).
    """
    from slide_sim.core.params import ground_highest, ground_points
    points = ground_points(r.params['ground.profile'])
    if not points:
        return None
    width = r.params['cable.span'] / r.N_BINS
    best = None
    for i in range(r.N_BINS):
        z = r.ext[r.X_ENV + 4 * i + r.ENV_Z_MIN]
        if not math.isfinite(z):
            continue
        clear = z - r.params['body.feet_distance'] - ground_highest(points, i * width,
                                                                    (i + 1) * width)
        if best is None or clear < best[0]:
            best = (float(clear), (i + 0.5) * width)
    return best


def _least_clearance(r):
    found = [r.s[f'obstacles.obstacle{i}.clearance_m'] for i in r.obstacle_numbers]
    return min((c for c in found if c is not None), default=None)


def _safety_factor(r):
    tension = r.s['max_tension_n']
    return r.params['cable.breaking_load'] / tension if tension > 0.0 else None


def _in_landing_zone(r):
    lo, hi = r.params['landing.start'], r.params['landing.end']
    return (lo <= r.position <= hi) if hi > lo else None


def cable_model(params) -> str:
    """Say whether a run's loads include the rope's weight (a massless cable's do not)."""
    if params['cable.mass_per_length'] > 0.0:
        return 'heavy cable: rope weight included'
    return 'massless cable: rope weight not included'


def zone_start(params) -> float:
    """Return where a rider has arrived: the landing zone's start, else the lower support."""
    lo, hi = params['landing.start'], params['landing.end']
    return lo if hi > lo else params['cable.span']


def is_stranded(r) -> bool:
    """Whether the rider turned back short of the landing zone (never reached it)."""
    if r.s['max_position_m'] >= zone_start(r.params) or r.s['arrival_time_s'] is not None:
        return False
    band = r.params['devices.rest_speed'] * r.params['landing.hold_time']
    return r.s['rest_time_s'] is not None or r.s['rollback_m'] > band


def _stranded(value):
    def stranded_value(r):
        return value(r) if is_stranded(r) else None
    return stranded_value


def _low_point(r):
    return r.rest_point()


def _passed_side(r):
    if r.finite(r.X.pass_time) is None:
        return None
    return 'lower' if r.slot(r.X.pass_side) > 0.0 else 'upper'


def _if_passed(slot_value):
    def value(r):
        return slot_value(r) if r.finite(r.X.pass_time) is not None else None
    return value


def _device_param(suffix, scale=1.0):
    return lambda r, d: r.params[f'{d}.{suffix}'] * scale


def _device_slot(name, kmh=False, finite=False):
    def value(r, d):
        v = r.ext[r.device_base(d) + getattr(r.XD, name)]
        if kmh or finite:
            if not math.isfinite(v):
                return None
            return float(v) * KMH if kmh else float(v)
        return float(v)
    return value


def _rated(d):
    from slide_sim.core import device_table
    return d in device_table.rated()


def _stroked(d):
    from slide_sim.core import device_table
    return d in device_table.stroked()


TRAVEL = 'combined'
T, L, R, E = 'table', 'line', 'report', 'envelope'
TL, TLR, TR = (T, L), (T, L, R), (T, R)

FIGURES: tuple[Figure, ...] = (
    # --- the recording a recorded run's summary comes from ---------------------------------
    Figure('file', source='recording'),
    Figure('complete', 'file complete', '', '', 'run', (R,), source='recording'),
    Figure('lost_messages', 'messages lost (damaged chunks)', '', 'd', 'run', (R,),
           source='recording'),
    Figure('samples', source='recording'),
    # --- arrival at the lower support: located by the integrator ------------------------
    Figure('arrival_time_s', 'arrival at the lower support', 's', '.3f', 'trolley', TLR,
           slot='t_arrival', fold='first', start=NAN, missing='never'),
    Figure('arrival_speed_kmh', 'arrival speed (trolley + rider)', 'km/h', '.2f', TRAVEL,
           TLR, slot='v_arrival', fold='first', start=NAN),
    Figure('rider_arrival_speed_kmh', unit='km/h', body='rider', slot='v_arrival_rider',
           fold='first', start=NAN),
    Figure('trolley_arrival_speed_kmh', unit='km/h', body='trolley',
           slot='v_arrival_trolley', fold='first', start=NAN),
    Figure('passed_support.support', body='trolley', slot='pass_side', fold='first',
           start=NAN, value=_passed_side),
    Figure('passed_support.time_s', 'passed a support', 's', '.3f', 'trolley', TLR,
           slot='pass_time', fold='first', start=NAN, missing='never'),
    Figure('passed_support.speed_kmh', 'speed passing the support', 'km/h', '.2f', TRAVEL,
           TR, slot='pass_speed', fold='first', start=NAN,
           value=_if_passed(lambda r: r.kmh(r.X.pass_speed))),
    Figure('passed_support.trolley_speed_kmh', unit='km/h', body='trolley',
           slot='pass_speed_trolley', fold='first', start=NAN,
           value=_if_passed(lambda r: r.kmh(r.X.pass_speed_trolley))),
    # --- speeds ---------------------------------------------------------------------------
    Figure('max_speed_kmh', 'max speed (trolley + rider)', 'km/h', '.2f', TRAVEL, TLR,
           slot='speed_max', fold='max', start=-INF),
    Figure('rider_max_speed_kmh', 'rider max speed', 'km/h', '.2f', 'rider', TR,
           slot='rider_speed_max', fold='max', start=-INF),
    Figure('trolley_max_speed_kmh', 'trolley max speed', 'km/h', '.2f', 'trolley', TR,
           slot='trolley_speed_max', fold='max', start=-INF),
    Figure('rider_max_decel_g', 'rider max deceleration', 'g', '.3f', 'rider',
           (T, L, R, E),
           slot='rider_decel_max', fold='max', start=0.0),
    Figure('rider_max_decel_before_arrival_g', 'rider max deceleration before arrival', 'g',
           '.3f', 'rider', (R,), source='recording'),
    Figure('trolley_max_decel_g', 'trolley max deceleration', 'g', '.3f', 'trolley', TLR,
           slot='trolley_decel_max', fold='max', start=0.0),
    Figure('trolley_max_decel_before_arrival_g', unit='g', body='trolley',
           source='recording'),
    Figure('rider_mass_kg', unit='kg', body='rider', value=lambda r: r.params['body.mass']),
    # --- the cable --------------------------------------------------------------------------
    Figure('max_tension_n', 'max tension', 'N', '.1f', 'cable', TLR,
           slot='tension_max', fold='max', start=-INF),
    Figure('max_sag_m', 'max f (below upper support)', 'm', '.3f', 'trolley', TR,
           slot='f_max', fold='max', start=-INF),
    Figure('max_sag_below_chord_m', 'max sag below chord', 'm', '.3f', 'trolley', TR,
           slot='sag_max', fold='max', start=-INF),
    Figure('theta_min_rad', 'theta min', 'rad', '.4f', 'rider', TLR,
           slot='theta_min', fold='min', start=INF),
    Figure('theta_max_rad', 'theta max', 'rad', '.4f', 'rider', TLR,
           slot='theta_max', fold='max', start=-INF),
    # --- the numbers' own quality -----------------------------------------------------------
    Figure('energy_drift_rel', 'energy drift (relative)', '', '.2e', 'run', (T,),
           value=lambda r: r.drift),
    Figure('energy_scale_j', unit='J', value=lambda r: r.scale),
    Figure('integrator_steps', fmt='d', slot='accepted_steps', fold='sum', start=0.0,
           value=lambda r: int(r.slot(r.X.accepted_steps))),
    Figure('rejected_steps', fmt='d', slot='rejected_steps', fold='sum', start=0.0,
           value=lambda r: int(r.slot(r.X.rejected_steps))),
    Figure('energy_start_j', unit='J', source='recording'),
    Figure('energy_end_j', unit='J', source='recording'),
    Figure('dissipated_work_j', 'dissipated work', 'J', '.1f', 'run', TR, source='caller'),
    Figure('energy_balance_rel', 'energy balance residual', '', '.2e', 'run', (R,),
           source='recording'),
    # --- the devices at the end of the line: one block per device ------------------------
    Figure('devices.{item}.enabled', per='device',
           value=lambda r, d: bool(r.params[d + '.enabled'])),
    Figure('devices.{item}.fault', per='device',
           value=lambda r, d: r.params[d + '.fault'] if d != 'end_stop' else 'none'),
    Figure('devices.{item}.mount', per='device', value=lambda r, d: r.params[d + '.mount']),
    Figure('devices.{item}.position_m', unit='m', body='devices', per='device',
           value=lambda r, d: r.places[d][0]),
    Figure('devices.{item}.entry_time_s', unit='s', body='devices', per='device',
           slot='entry_time', fold='first', start=NAN,
           value=_device_slot('entry_time', finite=True)),
    Figure('devices.{item}.entry_speed_kmh', unit='km/h', body=TRAVEL, shown=(E,),
           per='device',
           slot='entry_speed', fold='first', start=NAN,
           value=_device_slot('entry_speed', kmh=True)),
    Figure('devices.{item}.rider_entry_speed_kmh', unit='km/h', body='rider', per='device',
           slot='entry_speed_rider', fold='first', start=NAN,
           value=_device_slot('entry_speed_rider', kmh=True)),
    Figure('devices.{item}.trolley_entry_speed_kmh', unit='km/h', body='trolley',
           per='device', slot='entry_speed_trolley', fold='first', start=NAN,
           value=_device_slot('entry_speed_trolley', kmh=True)),
    Figure('devices.{item}.max_stroke_m', unit='m', body='devices', shown=(E,),
           per='device',
           slot='stroke_max', fold='max', start=0.0, value=_device_slot('stroke_max')),
    # A device that is off has no stroke (its start and end may be anything).
    Figure('devices.{item}.stroke_available_m', unit='m', body='devices', per='device',
           value=lambda r, d: r.places[d][1] if r.params[d + '.enabled'] else None),
    Figure('devices.{item}.peak_force_n', unit='N', body='devices', per='device',
           slot='force_max', fold='max', start=0.0, value=_device_slot('force_max')),
    Figure('devices.{item}.work_j', unit='J', body='devices', per='device',
           slot='work', fold='sum', start=0.0, value=_device_slot('work')),
    Figure('devices.{item}.bottomed_out', body='devices', per='device', only=_stroked,
           value=lambda r, d: bool(r.params[d + '.enabled'])
           and r.s[f'devices.{d}.max_stroke_m'] > r.places[d][1]),
    Figure('devices.{item}.rated_entry_speed_kmh', unit='km/h', body='devices',
           per='device', only=_rated, value=_device_param('rated_entry_speed', KMH)),
    Figure('devices.{item}.rated_mass_min_kg', unit='kg', body='devices', per='device',
           only=_rated, value=_device_param('rated_mass_min')),
    Figure('devices.{item}.rated_mass_max_kg', unit='kg', body='devices', per='device',
           only=_rated, value=_device_param('rated_mass_max')),
    Figure('first_device', 'first device', '', 's', 'devices', (L,), value=_devices_first),
    Figure('first_device_entry_speed_kmh', 'entry speed into the first device', 'km/h',
           '.2f', TRAVEL, TL, value=_first('entry_speed_kmh')),
    Figure('first_device_rider_entry_speed_kmh', '  rider', 'km/h', '.2f', 'rider', (T,),
           value=_first('rider_entry_speed_kmh')),
    Figure('first_device_trolley_entry_speed_kmh', '  trolley', 'km/h', '.2f', 'trolley',
           (T,), value=_first('trolley_entry_speed_kmh')),
    Figure('end_stop_impact_speed_kmh', 'end stop impact speed', 'km/h', '.2f', TRAVEL,
           (T,), value=lambda r: r.s['devices.end_stop.entry_speed_kmh']),
    Figure('braking_distance_m', 'braking distance', 'm', '.2f', 'trolley', (R,),
           source='recording'),
    # --- where the ride ended ----------------------------------------------------------------
    Figure('max_position_m', unit='m', body='trolley', slot='a_max', fold='max',
           start=-INF),
    Figure('rollback_m', 'rollback', 'm', '.2f', 'trolley', (T,), slot='a_min_after',
           fold='min', start=INF,
           value=lambda r: r.slot(r.X.a_max) - r.slot(r.X.a_min_after)),
    Figure('final_position_m', 'final position', 'm', '.2f', 'trolley', TL,
           value=lambda r: r.position),
    Figure('final_speed_kmh', 'final speed (trolley + rider)', 'km/h', '.3f', TRAVEL, (T,),
           value=lambda r: r.vel[2] * KMH),
    Figure('rider_final_speed_kmh', unit='km/h', body='rider',
           value=lambda r: r.vel[1] * KMH),
    Figure('trolley_final_speed_kmh', unit='km/h', body='trolley',
           value=lambda r: r.vel[0] * KMH),
    # At rest (extremes._fold_rest): the first time the trolley's mean speed over
    # landing.hold_time fell below devices.rest_speed, where, and what it crept since.
    Figure('rest_time_s', 'at rest from', 's', '.2f', 'trolley', TL, slot='rest_time',
           fold='first', start=NAN, missing='never'),
    Figure('rest_position_m', 'position at rest', 'm', '.2f', 'trolley', TL,
           slot='rest_position',
           fold='first', start=NAN, value=lambda r: _rest(r, r.X.rest_position)),
    Figure('creep_since_rest_m', unit='m', body='trolley',
           value=lambda r: (r.position - r.slot(r.X.rest_position)
                            if r.finite(r.X.rest_time) is not None else None)),
    Figure('creep_speed_kmh', 'creep speed since at rest', 'km/h', '.3f', 'trolley', TL,
           value=_creep_speed),
    Figure('landing_rest_time_s', 'at rest in the landing zone from', 's', '.2f', 'trolley',
           (T, E), slot='landing_rest_time', fold='first', start=NAN, missing='never'),
    Figure('landing_rest_position_m', unit='m', body='trolley', slot='landing_rest_position',
           fold='first', start=NAN),
    # Where the run ended against the landing zone (None: the line has none).
    Figure('ends_in_landing_zone', body='trolley', value=_in_landing_zone),
    # A rider who turned back short of the landing zone (or, on a line without one, of the
    # lower support): where the trolley stopped (at rest, else where the run ended), when it
    # came to rest, the furthest point it reached, the loaded line's low point it settles
    # at, and how far that is from the lower support. None for a rider who is not stranded.
    Figure('stranded.position_m', 'stranded at', 'm', '.2f', 'trolley', TLR,
           value=_stranded(lambda r: r.s['rest_position_m'] if r.s['rest_time_s'] is not None
                           else r.position), missing='no'),
    Figure('stranded.time_s', 'stranded, at rest from', 's', '.2f', 'trolley', (T,),
           value=_stranded(lambda r: r.s['rest_time_s']), missing='no'),
    Figure('stranded.furthest_m', unit='m', body='trolley',
           value=_stranded(lambda r: r.s['max_position_m'])),
    Figure('stranded.low_point_m', "stranded rider's low point", 'm', '.2f',
           'trolley', (T,), value=_stranded(_low_point), missing='no'),
    Figure('stranded.distance_to_lower_support_m', unit='m', body='trolley',
           value=_stranded(lambda r: r.params['cable.span'] - r.s['stranded.position_m'])),
    # --- the rider's loads (the body's centre of mass, kinematic, gravity not included) ---
    Figure('rider_peak_acceleration_g', 'rider peak acceleration', 'g', '.3f', 'rider', (T, L, E),
           slot='accel_max', fold='max', start=0.0),
    Figure('rider_peak_acceleration_x_g', unit='g', body='rider', slot='accel_x_at_peak',
           fold='at_peak', start=0.0),
    Figure('rider_peak_acceleration_z_g', unit='g', body='rider', slot='accel_z_at_peak',
           fold='at_peak', start=0.0),
    Figure('rider_acceleration_level_g', unit='g', body='rider',
           value=lambda r: r.params['criteria.acceleration_level_g']),
    Figure('rider_time_above_level_s', 'rider time above the level', 's', '.3f', 'rider',
           (T,), slot='time_above_level', fold='sum', start=0.0),
    Figure('rider_max_onset_rate_gps', 'rider peak onset rate', 'g/s', '.2f', 'rider',
           (T, E),
           slot='onset_rate_max', fold='max', start=0.0),
    # --- the rider's accelerometer: the specific force (gravity included) at the body's
    # centre of mass, in the rider's axes (extremes.accelerometer): +1 g in z at rest -------
    Figure('rider_accel_x_min_g', 'rider accelerometer x min', 'g', '.3f', 'rider', (T, E),
           slot='accel_x_min', fold='min', start=INF),
    Figure('rider_accel_x_max_g', 'rider accelerometer x max', 'g', '.3f', 'rider', (T, E),
           slot='accel_x_max', fold='max', start=-INF),
    Figure('rider_accel_y_min_g', 'rider accelerometer y min', 'g', '.3f', 'rider', (T, E),
           slot='accel_y_min', fold='min', start=INF),
    Figure('rider_accel_y_max_g', 'rider accelerometer y max', 'g', '.3f', 'rider', (T, E),
           slot='accel_y_max', fold='max', start=-INF),
    Figure('rider_accel_z_min_g', 'rider accelerometer z min', 'g', '.3f', 'rider', (T, L, E),
           slot='accel_z_min', fold='min', start=INF),
    Figure('rider_accel_z_max_g', 'rider accelerometer z max', 'g', '.3f', 'rider', (T, L, E),
           slot='accel_z_max', fold='max', start=-INF),
    # --- the pendulum's swing along the line -------------------------------------------------
    Figure('swing_angle_max_rad', 'rider max swing along the line', 'rad', '.4f', 'rider',
           (T, L, R, E),
           value=lambda r: max(abs(r.s['theta_min_rad']), abs(r.s['theta_max_rad']))),
    # --- loads on the structures: the cable's force on each anchor, and with the reactions
    # of the devices mounted on that support (extremes._fold_interval) ---------------------
    Figure('anchor_a_peak_x_n', unit='N', body='anchors', slot='anchor_a_x_max', fold='max',
           start=0.0),
    Figure('anchor_a_peak_z_n', unit='N', body='anchors', slot='anchor_a_z_max', fold='max',
           start=0.0),
    Figure('anchor_b_peak_x_n', unit='N', body='anchors', slot='anchor_b_x_max', fold='max',
           start=0.0),
    Figure('anchor_b_peak_z_n', unit='N', body='anchors', slot='anchor_b_z_max', fold='max',
           start=0.0),
    Figure('anchor_a_peak_force_n', 'upper anchor peak force (cable)', 'N', '.1f', 'anchors',
           (T,), slot='anchor_a_max', fold='max', start=0.0),
    Figure('anchor_b_peak_force_n', 'lower anchor peak force (cable)', 'N', '.1f', 'anchors',
           (T,), slot='anchor_b_max', fold='max', start=0.0),
    Figure('anchor_peak_force_n', 'peak anchor force', 'N', '.1f', 'anchors', (L, E),
           value=lambda r: max(r.s['anchor_a_peak_force_n'], r.s['anchor_b_peak_force_n'])),
    Figure('structure_a_peak_load_n', 'upper support peak load', 'N', '.1f', 'structure',
           (T, E), slot='structure_a_max', fold='max', start=0.0),
    Figure('structure_b_peak_load_n', 'lower support peak load', 'N', '.1f', 'structure',
           (T, E), slot='structure_b_max', fold='max', start=0.0),
    # --- across the line (0 in the planar model): the rider's swing, the trolley's and the
    # rider's lateral offsets, the rider's lateral acceleration, the rider's lowest point --
    Figure('lateral_model', body='line', value=lambda r: r.lateral),
    Figure('lateral_swing_max_rad', 'rider max swing across the line', 'rad', '.4f', 'rider',
           (T, L, R, E), slot='swing_across_max', fold='max', start=0.0, when='lateral'),
    Figure('rider_lateral_offset_max_m', 'rider max offset across the line', 'm', '.3f',
           'rider', (T, L, R, E), slot='rider_offset_max', fold='max', start=0.0, when='lateral'),
    Figure('trolley_lateral_offset_max_m', 'trolley max offset across the line', 'm', '.3f',
           'trolley', TR, slot='trolley_offset_max', fold='max', start=0.0, when='lateral'),
    Figure('rider_lateral_peak_acceleration_g', 'rider peak lateral acceleration', 'g',
           '.3f', 'rider', (T,), slot='accel_lateral_max', fold='max', start=0.0,
           when='lateral'),
    Figure('rider_lowest_z_m', 'rider lowest point (z)', 'm', '.3f', 'rider', (T,),
           value=_lowest_z, when='lateral'),
    Figure('wind_max_mps', 'strongest wind met by the rider', 'm/s', '.2f', 'rider', (R,),
           source='recording', when='lateral'),
    Figure('obstacles.obstacle{item}.enabled', per='obstacle',
           value=lambda r, i: bool(r.params[f'obstacle{i}.enabled'])),
    Figure('obstacles.obstacle{item}.clearance_m', unit='m', body='rider', per='obstacle',
           slot='clearance', fold='min', start=INF,
           value=lambda r, i: (r.finite(r.obstacle_base(i) + r.XO.clearance)
                               if r.params[f'obstacle{i}.enabled'] else None)),
    Figure('obstacles.obstacle{item}.at_x_m', unit='m', body='rider', per='obstacle',
           slot='clearance_x', fold='at_peak', start=INF,
           value=lambda r, i: (r.finite(r.obstacle_base(i) + r.XO.clearance_x)
                               if r.params[f'obstacle{i}.enabled'] else None)),
    Figure('clearance_min_m', 'least clearance to an obstacle', 'm', '.3f', 'rider', (T, L, E),
           value=_least_clearance, when='obstacles'),
    Figure('ground_clearance_min_m', "least height of the rider's feet above the ground",
           'm', '.2f', 'rider', (T, L, E), when='ground',
           value=lambda r: None if (g := _ground_clearance(r)) is None else g[0]),
    Figure('ground_clearance_at_x_m', 'where (the bin centre)', 'm', '.1f', 'rider', (T,),
           when='ground',
           value=lambda r: None if (g := _ground_clearance(r)) is None else g[1]),
    Figure('anchor_a_peak_y_n', 'upper anchor peak force across', 'N', '.1f', 'anchors',
           (T,), slot='anchor_a_y_max', fold='max', start=0.0, when='lateral'),
    Figure('anchor_b_peak_y_n', 'lower anchor peak force across', 'N', '.1f', 'anchors',
           (T,), slot='anchor_b_y_max', fold='max', start=0.0, when='lateral'),
    Figure('cable_breaking_load_n', 'cable breaking load', 'N', '.0f', 'cable', (R,),
           value=lambda r: r.params['cable.breaking_load']),
    Figure('cable_safety_factor', 'cable safety factor', '', '.2f', 'cable', TR,
           value=_safety_factor),
    # Whether the loads above include the rope's own weight.
    Figure('cable_model', 'cable model', '', 's', 'cable', TLR,
           value=lambda r: cable_model(r.params)),
    # The simulator's own, set after the kernel's figures (Simulator.summary).
    Figure('initial_tension_n', unit='N', body='cable', source='caller'),
    Figure('cable_length_m', unit='m', body='cable', source='caller'),
    # --- the run itself: set by the run loop and the entry points -------------------------
    Figure('sim_time_s', 'simulated time', 's', '.3f', 'run', TR, source='caller'),
    Figure('wall_time_s', 'wall time', 's', '.3f', 'run', (T,), source='caller'),
    Figure('steps', source='caller'),
    Figure('stop_reason', source='caller'),
    Figure('lockstep_timeouts', 'lockstep timeouts', '', 'd', 'run', TL, source='caller'),
)


def _check(rows) -> None:
    keys = [f.key for f in rows]
    twice = sorted({k for k in keys if keys.count(k) > 1})
    if twice:
        raise ValueError(f'figures declared twice: {twice}')
    for f in rows:
        if (f.slot is None) != (f.fold is None) or (f.slot is None) != (f.start is None):
            raise ValueError(f'{f.key}: slot, fold and start go together')
        if f.per and '{item}' not in f.key:
            raise ValueError(f'{f.key}: a per-{f.per} figure names its item as {{item}}')


_check(FIGURES)
BY_KEY: dict[str, Figure] = {f.key: f for f in FIGURES}


def kernel_slots(per: str | None = None) -> tuple[tuple[str, float], ...]:
    """Return ``(slot, start)`` of every kernel figure of the kind ``per``, in table order."""
    return tuple((f.slot, f.start) for f in FIGURES if f.slot is not None and f.per == per)


def keys(items: dict[str, tuple] | None = None) -> list[str]:
    """Return every flat figure key, per-item rows expanded over ``items`` (per -> names)."""
    items = items or {}
    out = []
    for f in FIGURES:
        if f.per is None:
            out.append(f.key)
        else:
            out += [f.key.format(item=i) for i in items.get(f.per, ()) if not f.only
                    or f.only(i)]
    return out


def figure_of(key: str) -> Figure | None:
    """Return the row of a flat key (``devices.ead.max_stroke_m`` -> its per-device row)."""
    row = BY_KEY.get(key)
    if row is not None:
        return row
    head, _, rest = key.partition('.')
    item, _, leaf = rest.partition('.')
    if head == 'devices':
        return BY_KEY.get(f'devices.{{item}}.{leaf}')
    if head == 'obstacles' and item.startswith('obstacle'):
        return BY_KEY.get(f'obstacles.obstacle{{item}}.{leaf}')
    return None


def json_safe(value):
    """Return ``value`` with every non-finite number as None (JSON has no NaN or infinity).

    Nested dicts, lists and tuples are walked; numpy arrays and scalars become plain Python.
    """
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if hasattr(value, 'tolist'):  # a numpy array or scalar
        return json_safe(value.tolist())
    return value


def shown(place: str) -> tuple[Figure, ...]:
    """Return the figures shown in ``place`` (table, line, report), in table order."""
    return tuple(f for f in FIGURES if place in f.shown)


# The line's figures of several riders on one line (core/fleet_figures.py): at the top level
# of the line's summary, beside ``riders`` (one summary of the rows above per rider).
LINE_FIGURES = (
    Figure('rider_count', 'riders', '', 'd', 'line', ('table',)),
    Figure('collision_count', 'collisions', '', 'd', 'line', ('table', 'line')),
    Figure('min_gap_m', 'closest approach of two riders', 'm', '.2f', 'line',
           ('table', 'line'), missing='never two on the line'),
    Figure('min_gap_time_s', 'closest approach at', 's', '.2f', 'line', ('table',),
           missing='never two on the line'),
    Figure('max_tension_n', 'max tension (every load)', 'N', '.1f', 'cable', ('table',)),
    Figure('cable_safety_factor', 'cable safety factor (every load)', '', '.2f', 'cable',
           ('table',)),
    Figure('anchor_a_peak_force_n', 'upper anchor peak force (every load)', 'N', '.1f',
           'anchors', ('table',)),
    Figure('anchor_b_peak_force_n', 'lower anchor peak force (every load)', 'N', '.1f',
           'anchors', ('table',)),
    Figure('anchor_peak_force_n', 'peak anchor force (every load)', 'N', '.1f', 'anchors',
           ('table', 'line')),
    Figure('stranded.rider', 'stranded rider', '', 'd', 'line', ('table',), missing='none'),
    Figure('stranded.position_m', 'stranded: turned back at', 'm', '.2f', 'line', ('table',),
           missing='no'),
    Figure('stranded.time_s', 'stranded: rolling back from', 's', '.2f', 'line', ('table',),
           missing='no'),
    Figure('stranded.next_reaches', 'the next rider reaches it', '', '', 'line', ('table',),
           missing='no'),
    Figure('energy_drift_rel', 'energy drift (relative)', '', '.2e', 'run', ('table',)),
    Figure('booked_energy_j', 'energy of riders clipped on and off', 'J', '.1f', 'run'),
)
# Their rows by key beside the single ride's (a line criterion names one: figure_of); a key
# both have (max_tension_n) keeps the single ride's row.
for _f in LINE_FIGURES:
    BY_KEY.setdefault(_f.key, _f)
