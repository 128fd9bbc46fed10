"""The one set of design criteria and the one place that judges them.

A criterion names a figure of the run summary (a flat key of ``slide_sim simulate --json``,
nested parts joined by dots: ``devices.ead.max_stroke_m``) and bounds it: ``max`` (pass when
figure <= max), ``min`` (pass when figure >= min), or ``absent`` (pass only when the figure is
missing: ``passed_support.speed_kmh`` of a trolley that never left the line).  ``if_missing``
says what a missing figure means otherwise (``pass`` or ``fail``).

:data:`LIBRARY` holds every named criterion, each built from the parameters of a line (its
limits come from the ``criteria.*`` parameters and the devices' ratings); :func:`line_criteria`
picks the set that applies to a line (its devices, its landing zone).  The run summary
(``Simulator.summary()['criteria']``), the node's final status and a campaign that gives no
``criteria:`` all judge that set with :func:`judge`; a campaign spec may name library criteria
(with changed limits) or add its own.

=================================  ==================================  ========================
criterion                          figure and rule                     source of the limit
=================================  ==================================  ========================
stays_on_line                      passed_support.speed_kmh absent     the line ends at its
                                                                       supports
clearance                          clearance_min_m >= 0.5              obstacles near the line
ground_clearance                   ground_clearance_min_m >= 1         the ground under the line
                                                                       (ground.profile)
energy_balance                     energy_drift_rel <= 1e-6            numerical validity
rider_peak_acceleration            rider_peak_acceleration_g <= 2      criteria.max_acceleration_g
rider_time_above_level             rider_time_above_level_s <= 1       criteria.* (comfort)
rider_onset_rate                   rider_max_onset_rate_gps <= 15      ASTM F2291 onset bound
rider_accel_<x|y|z>_<min|max>      rider_accel_<axis>_<side>_g within  criteria.max_accel_x_g,
                                   the axis's limits (x, y: +-limit;   max_accel_y_g,
                                   z: min 0.2 to max 3 g)              min/max_accel_z_g
swing_angle                        swing_angle_max_rad <= 1.35         the lanyard clear of
                                                                       the trolley and cable
lateral_swing (3D)                 lateral_swing_max_rad <= 0.35       the swing in the wind
rider_lateral_offset (3D)          rider_lateral_offset_max_m <= 3     off the chord's plane
rider_deceleration                 rider_max_decel_g <= 0.6            closed-loop acceptance
cable_safety                       cable_safety_factor >= 5            wire-rope design factor
end_stop_impact                    end_stop_impact_speed_kmh absent    the end stop is the last
                                   (or <= criteria.max_end_stop_...)   line of defence
<device>_stroke                    devices.<d>.max_stroke_m <= stroke  the device's travel
<device>_entry_speed               devices.<d>.entry_speed_kmh <=      the device's rating
                                   rated_entry_speed
<device>_rider_mass                rated_mass_min <= rider_mass_kg     the device's rating
                                   <= rated_mass_max
reaches_landing_zone               stranded.position_m absent          a rider who turns back
                                                                       short is stranded
comes_to_rest_in_landing_zone      landing_rest_time_s exists          landing.*
                                   (<= landing.time_limit if > 0)
stays_in_landing_zone              ends_in_landing_zone                the rider did not creep
                                                                       out after the rest
comes_to_rest                      rest_time_s exists                  retrieval
reaches_platform                   arrival_time_s exists               retrieval
arrival_speed                      arrival_speed_kmh <= 24             ACCT advisory (a rider
                                                                       who never arrives fails)
arrival_speed_unbraked             arrival_speed_kmh <= 10             ACCT, ASTM F2959
no_collision (N riders)            collision_count <= 0                two riders never touch
min_gap_m (N riders)               min_gap_m >= 5                      criteria.min_gap_m
=================================  ==================================  ========================

Speeds are those of the combined centre of mass of trolley and rider (the figure that carries
the energy into a device and does not swing with the pendulum); accelerations the rider's.
"""

from dataclasses import dataclass
import math
from typing import Any, Callable, Mapping

from slide_sim.core import device_table as table
from slide_sim.core.params import lateral_model
from slide_sim.core.units import KMH

ACCT_ADVISORY = ('ACCT TIRE committee advisory for zip line brake systems, '
                 'https://acctinfo.org/news/technical-information-research-and-education-'
                 'tire-committee-advisory-for-zip-line-brake-systems')
# The braking devices that have a rating, and those whose stroke ends in a hard stop.
RATED = table.rated()
STROKED = table.stroked()


@dataclass(frozen=True)
class Criterion:
    """One named rule over a flat summary figure; see the module docstring."""

    name: str
    figure: str
    max: float | None = None
    min: float | None = None
    if_missing: str = 'fail'
    absent: bool = False
    source: str = ''

    def value(self, summary: Mapping[str, Any]) -> float | None:
        v = summary.get(self.figure)
        if v is None or isinstance(v, str) or (isinstance(v, float) and math.isnan(v)):
            return None
        return float(v)

    def verdict(self, summary: Mapping[str, Any]) -> bool:
        """Whether the flat ``summary`` passes this rule."""
        v = self.value(summary)
        if v is None:
            return self.absent or self.if_missing == 'pass'
        if self.absent:
            return False
        return (self.max is None or v <= self.max) and (self.min is None or v >= self.min)

    def excess(self, summary: Mapping[str, Any]) -> float:
        """How far past its limit(s) the figure is, in its unit (> 0 fails).

        A missing figure that fails is the worst case, +inf; one that passes the best, -inf.
        For an ``absent`` rule a present figure fails by its value (a faster passing is
        worse), or by +inf if that is not positive.
        """
        v = self.value(summary)
        if v is None:
            return -math.inf if self.verdict(summary) else math.inf
        if self.absent:
            return v if v > 0.0 else math.inf
        over = []
        if self.max is not None:
            over.append(v - self.max)
        if self.min is not None:
            over.append(self.min - v)
        return max(over)

    def rule(self) -> str:
        if self.absent:
            return f'{self.figure} absent'
        parts = []
        if self.min is not None:
            parts.append(f'{self.min:g} <=')
        parts.append(self.figure)
        if self.max is not None:
            parts.append(f'<= {self.max:g}')
        return ' '.join(parts)

    def as_dict(self) -> dict:
        """Return the rule as plain data (picklable: a campaign's tasks carry it)."""
        return {'figure': self.figure, 'max': self.max, 'min': self.min,
                'if_missing': self.if_missing, 'absent': self.absent, 'source': self.source}

    @classmethod
    def from_dict(cls, name: str, rule: Mapping[str, Any]) -> 'Criterion':
        return cls(name, rule['figure'], rule.get('max'), rule.get('min'),
                   rule.get('if_missing', 'fail'), bool(rule.get('absent', False)),
                   rule.get('source', ''))


def _device_criteria(device: str) -> dict[str, Callable]:
    fig = f'devices.{device}.'
    out = {
        f'{device}_entry_speed': lambda p: Criterion(
            f'{device}_entry_speed', fig + 'entry_speed_kmh',
            max=p[f'{device}.rated_entry_speed'] * KMH, if_missing='pass',
            source=f'{device}.rated_entry_speed (an illustrative rating unless set from the '
                   "device's datasheet)"),
        f'{device}_rider_mass': lambda p: Criterion(
            f'{device}_rider_mass', 'rider_mass_kg', min=p[f'{device}.rated_mass_min'],
            max=p[f'{device}.rated_mass_max'],
            source=f'{device}.rated_mass_min/max (illustrative unless set from the datasheet)'),
    }
    if device in STROKED:
        out[f'{device}_stroke'] = lambda p: Criterion(
            f'{device}_stroke', fig + 'max_stroke_m',
            max=table.engagement(p, table.BY_NAME[device])[1],
            source=f'{device}.stroke: beyond it the device bottoms out on its hard stop')
    return out


def _end_stop(p) -> Criterion:
    limit = p['criteria.max_end_stop_speed_kmh']
    source = ('the end stop is the last line of defence, not a brake '
              '(criteria.max_end_stop_speed_kmh)')
    if limit > 0.0:
        return Criterion('end_stop_impact', 'end_stop_impact_speed_kmh', max=limit,
                         if_missing='pass', source=source)
    return Criterion('end_stop_impact', 'end_stop_impact_speed_kmh', absent=True, source=source)


def _landing(p) -> Criterion:
    limit = p['landing.time_limit']
    return Criterion(
        'comes_to_rest_in_landing_zone', 'landing_rest_time_s', max=limit if limit > 0 else None,
        min=0.0, source='the mean speed of the trolley over landing.hold_time below '
                        'devices.rest_speed, inside [landing.start, landing.end], by '
                        'landing.time_limit (0: by the end of the run)')


LIBRARY: dict[str, Callable[[Mapping[str, Any]], Criterion]] = {
    'stays_on_line': lambda p: Criterion(
        'stays_on_line', 'passed_support.speed_kmh', absent=True,
        source='the line ends at its supports: a trolley beyond one has left the line'),
    'clearance': lambda p: Criterion(
        'clearance', 'clearance_min_m', min=p['criteria.min_clearance_m'],
        source='criteria.min_clearance_m: the rider (its centre of mass, less '
               'obstacles.rider_radius) to every obstacle (obstacle1..3)'),
    'ground_clearance': lambda p: Criterion(
        'ground_clearance', 'ground_clearance_min_m', min=p['criteria.min_ground_clearance_m'],
        source="criteria.min_ground_clearance_m: the rider's feet (body.feet_distance below "
               'the centre of mass) above the ground (ground.profile)'),
    'energy_balance': lambda p: Criterion(
        'energy_balance', 'energy_drift_rel', max=p['criteria.max_energy_drift'],
        source='numerical validity: at the shipped tolerances the drift is ~1e-9'),
    'rider_peak_acceleration': lambda p: Criterion(
        'rider_peak_acceleration', 'rider_peak_acceleration_g',
        max=p['criteria.max_acceleration_g'],
        source='criteria.max_acceleration_g (design choice under the ASTM F2291 limits)'),
    'rider_time_above_level': lambda p: Criterion(
        'rider_time_above_level', 'rider_time_above_level_s',
        max=p['criteria.max_time_above_level_s'],
        source='criteria.max_time_above_level_s above criteria.acceleration_level_g'),
    'rider_onset_rate': lambda p: Criterion(
        'rider_onset_rate', 'rider_max_onset_rate_gps', max=p['criteria.max_onset_rate_gps'],
        source='criteria.max_onset_rate_gps (the ASTM F2291 onset bound for expanded Gx)'),
    'rider_deceleration': lambda p: Criterion(
        'rider_deceleration', 'rider_max_decel_g', max=p['criteria.max_rider_decel_g'],
        source="this project's closed-loop acceptance figure (test/test_closed_loop.py), a "
               "rule of thumb, not a standard's clause"),
    'cable_safety': lambda p: Criterion(
        'cable_safety', 'cable_safety_factor', min=p['criteria.min_safety_factor'],
        source='criteria.min_safety_factor on cable.breaking_load / max tension'),
    'end_stop_impact': _end_stop,
    'comes_to_rest_in_landing_zone': _landing,
    'stays_in_landing_zone': lambda p: Criterion(
        'stays_in_landing_zone', 'ends_in_landing_zone', min=1.0, if_missing='pass',
        source='the trolley still inside [landing.start, landing.end] at the end of the run '
               '(it did not creep or roll out after coming to rest)'),
    'comes_to_rest': lambda p: Criterion(
        'comes_to_rest', 'rest_time_s', min=0.0,
        source="the rider at rest (the trolley's mean speed over landing.hold_time below "
               'devices.rest_speed) before the end of the run'),
    'reaches_platform': lambda p: Criterion(
        'reaches_platform', 'arrival_time_s', min=0.0,
        source='a rider who stops short of the platform rolls back and must be retrieved'),
    'arrival_speed': lambda p: Criterion(
        'arrival_speed', 'arrival_speed_kmh', max=p['criteria.max_arrival_speed_kmh'],
        source='typical upper arrival speed of active brake systems; a rider who never '
               'arrives fails it (' + ACCT_ADVISORY + ')'),
    'reaches_landing_zone': lambda p: Criterion(
        'reaches_landing_zone', 'stranded.position_m', absent=True,
        source='a rider who turns back short of the landing zone (of the lower support on a '
               'line without one) is stranded on the line and must be retrieved'),
    'swing_angle': lambda p: Criterion(
        'swing_angle', 'swing_angle_max_rad', max=p['criteria.max_swing_angle_rad'],
        source='criteria.max_swing_angle_rad: the lanyard clear of the trolley and the cable'),
    'lateral_swing': lambda p: Criterion(
        'lateral_swing', 'lateral_swing_max_rad', max=p['criteria.max_lateral_swing_rad'],
        source='criteria.max_lateral_swing_rad: the swing across the line in the wind'),
    'rider_lateral_offset': lambda p: Criterion(
        'rider_lateral_offset', 'rider_lateral_offset_max_m',
        max=p['criteria.max_lateral_offset_m'],
        source="criteria.max_lateral_offset_m: the rider's centre of mass off the vertical "
               'plane of the chord'),
    'arrival_speed_unbraked': lambda p: Criterion(
        'arrival_speed_unbraked', 'arrival_speed_kmh', max=10.0,
        source='above 10 km/h a line needs a brake system and an EAD (ACCT, ASTM F2959); '
               + ACCT_ADVISORY),
}
for _device in RATED:
    LIBRARY.update(_device_criteria(_device))

# Several riders on one line: the line's own criteria, judged on the line's summary.
LIBRARY.update({
    'no_collision': lambda p: Criterion(
        'no_collision', 'collision_count', max=0.0,
        source='two trolleys (their riders, dispatch.bumper_distance apart) must never touch '
               'on the line'),
    'min_gap_m': lambda p: Criterion(
        'min_gap_m', 'min_gap_m', min=p['criteria.min_gap_m'], if_missing='pass',
        source='criteria.min_gap_m: the closest two riders on the line come, beyond '
               'dispatch.bumper_distance (missing: never two on the line at once)'),
})
FLEET_CRITERIA = ('no_collision', 'min_gap_m')


def fleet_criteria(p: Mapping[str, Any]) -> list[Criterion]:
    """Return the line's criteria of several riders (each rider is judged by its own)."""
    return [LIBRARY[n](p) for n in FLEET_CRITERIA]


def _accelerometer(axis: str, side: str) -> Callable[[Mapping[str, Any]], Criterion]:
    name = f'rider_accel_{axis}_{side}'
    source = ("the rider's accelerometer (specific force, gravity included, in the rider's "
              f'axes): criteria.{"min" if (axis, side) == ("z", "min") else "max"}'
              f'_accel_{axis}_g, a design choice under the ASTM F2291 limits')

    def make(p) -> Criterion:
        if axis == 'z':
            limit = {'max': p['criteria.max_accel_z_g']} if side == 'max' else {
                'min': p['criteria.min_accel_z_g']}
        else:
            bound = p[f'criteria.max_accel_{axis}_g']
            limit = {'max': bound} if side == 'max' else {'min': -bound}
        return Criterion(name, f'{name}_g', source=source, **limit)
    return make


ACCELEROMETER = tuple(f'rider_accel_{a}_{s}' for a in 'xyz' for s in ('min', 'max'))
for _name in ACCELEROMETER:
    LIBRARY[_name] = _accelerometer(_name[12], _name[14:])


def landing_zone(p: Mapping[str, Any]) -> bool:
    """Whether the line has a landing zone (``landing.end > landing.start``)."""
    return p['landing.end'] > p['landing.start']


def line_criteria(p: Mapping[str, Any]) -> list[Criterion]:
    """Return the criteria that apply to the line of the parameters ``p``, in report order."""
    names = ['stays_on_line', 'energy_balance', 'rider_peak_acceleration',
             'rider_time_above_level', 'rider_onset_rate', *ACCELEROMETER, 'swing_angle',
             'cable_safety']
    if lateral_model(p):
        names += ['lateral_swing', 'rider_lateral_offset']
    if any(p[f'obstacle{i}.enabled'] for i in (1, 2, 3)):
        names.append('clearance')
    if p['ground.profile'].strip():
        names.append('ground_clearance')
    if p['end_stop.enabled']:
        names.append('end_stop_impact')
    enabled = [d for d in table.NAMES if p[d + '.enabled']]
    for d in enabled:
        names += [n for n in (f'{d}_stroke', f'{d}_entry_speed', f'{d}_rider_mass')
                  if n in LIBRARY]
    if landing_zone(p):
        names += ['reaches_landing_zone', 'comes_to_rest_in_landing_zone',
                  'stays_in_landing_zone']
    elif enabled:
        names += ['reaches_landing_zone', 'comes_to_rest']
    else:  # a bare line: the lower support is the platform
        names += ['reaches_platform', 'arrival_speed']
    return [LIBRARY[n](p) for n in names]


def judge(criteria: list[Criterion], flat: Mapping[str, Any]) -> dict[str, dict]:
    """Judge ``criteria`` on a flat summary: ``{name: {value, min, max, pass}}``."""
    return {c.name: {'value': c.value(flat), 'min': c.min, 'max': c.max,
                     'pass': c.verdict(flat)} for c in criteria}


_LEAVES = frozenset({float, int, bool, str, type(None), list, tuple})


def flatten(summary: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    """Flatten the nested parts of a run summary to dotted keys (the criteria's figures).

    ``{'devices': {'ead': {'max_stroke_m': 3.1}}}`` becomes ``{'devices.ead.max_stroke_m':
    3.1}``: one results column per figure, and a criterion can name any of them.  A list of
    mappings (several riders' summaries) flattens by index: ``riders.1.max_speed_kmh``.
    """
    out: dict[str, Any] = {}
    for key, value in summary.items():
        # A dict or a number is told apart at once; the ABC check (slow) is for the rest.
        if isinstance(value, dict) or (type(value) not in _LEAVES
                                       and isinstance(value, Mapping)):
            out.update(flatten(value, f'{prefix}{key}.'))
        elif type(value) is list and value and all(isinstance(v, dict) for v in value):
            # Several riders' summaries (and the line's contacts): riders.<i>.<figure>.
            for i, item in enumerate(value):
                out.update(flatten(item, f'{prefix}{key}.{i}.'))
        else:
            out[f'{prefix}{key}'] = value
    return out
