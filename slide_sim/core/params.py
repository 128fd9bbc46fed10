"""The one declaration table of slide_sim parameters, and the validated physics parameter set.

Every parameter is declared once, in ``SPECS``: its dotted name, default, unit, description,
allowed range and whether it applies live.  The physics dataclass-like :class:`Params`, the ROS
parameter declarations of the node and the YAML files all use these names.

Frame and symbols follow ``docs/model.md``: ``a`` runs horizontally from the upper support A
toward the lower support B, ``f`` is measured downward from A, B is at ``(a, f) = (l, h)``.
"""

from dataclasses import dataclass
import math
from typing import Any, Iterable, Mapping

from slide_sim.core.device_table import DEVICES, position_name, rating_rows, spec_rows

NODE_NAME = 'zipline_sim'


class ParameterError(ValueError):
    """A parameter value that is not allowed; the message names parameter, value and range."""

    def __init__(self, name: str, value: Any, allowed: str):
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f'parameter {name!r} = {value!r} is not allowed: {allowed}')


@dataclass(frozen=True)
class Spec:
    """One parameter: name, default, unit, description and allowed range.

    ``low``/``high`` bound a number; ``low_open``/``high_open`` make the bound exclusive.
    ``choices`` lists the allowed strings.  ``live`` says whether the running node applies a
    new value at once (True) or on the next ``~/reset`` (False).  ``group`` is ``physics`` for
    the core's parameters and ``node`` for those only the ROS node and the CLI use.
    """

    name: str
    default: Any
    unit: str
    description: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] | None = None
    live: bool = False
    group: str = 'physics'

    @property
    def kind(self) -> type:
        return type(self.default)

    def allowed(self) -> str:
        """Say in words what values are allowed."""
        if self.choices is not None:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        if self.kind is bool:
            return 'true or false'
        if self.kind is str:
            return 'a string'
        lo = '(' if self.low_open else '['
        hi = ')' if self.high_open else ']'
        low = '-inf' if self.low is None else repr(self.low)
        high = 'inf' if self.high is None else repr(self.high)
        what = 'an integer' if self.kind is int else 'a finite number'
        # '1' marks a dimensionless number in the table; it is no unit to print.
        unit = f' {self.unit}' if self.unit and self.unit != '1' else ''
        return f'{what} in {lo}{low}, {high}{hi}{unit}'

    def coerce(self, value: Any) -> Any:
        """Return ``value`` converted to this parameter's type, or raise ParameterError."""
        kind = self.kind
        if kind is bool:
            if isinstance(value, bool):
                return value
            raise ParameterError(self.name, value, self.allowed())
        if kind is str:
            if not isinstance(value, str):
                raise ParameterError(self.name, value, self.allowed())
            if self.choices is not None and value not in self.choices:
                raise ParameterError(self.name, value, self.allowed())
            return value
        # Numbers: bool is an int subclass in Python, but true is not a mass.
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(self.name, value, self.allowed())
        if kind is int:
            if isinstance(value, float) and not value.is_integer():
                raise ParameterError(self.name, value, self.allowed())
            value = int(value)
        else:
            value = float(value)
            if not math.isfinite(value):
                raise ParameterError(self.name, value, self.allowed())
        if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
            raise ParameterError(self.name, value, self.allowed())
        high = self.high
        if high is not None and (value > high or (self.high_open and value == high)):
            raise ParameterError(self.name, value, self.allowed())
        return value


@dataclass(frozen=True)
class ArraySpec(Spec):
    """A per-rider array of numbers, stored as text (``'40.0 90.0'``; ``''``: none given).

    Given as a YAML list (``[40.0, 90.0]``) or as numbers separated by blanks or commas;
    each must lie in [low, high].  Stored as a string so that a ROS node declares it as one,
    like ``ground.profile``; :func:`array_values` reads it back.  Its length is checked
    against ``dispatch.count`` by :func:`check_joint`.
    """

    def allowed(self) -> str:
        unit = f' {self.unit}' if self.unit and self.unit != '1' else ''
        return (f'a list of finite numbers in [{self.low!r}, {self.high!r}]{unit}, one per '
                "rider (dispatch.count of them), or '' for none")

    def coerce(self, value: Any) -> Any:
        if isinstance(value, str):
            text = value.strip().strip('[]').replace(',', ' ')
            items = text.split()
        elif isinstance(value, (list, tuple)):
            items = list(value)
        else:
            raise ParameterError(self.name, value, self.allowed())
        numbers = []
        for item in items:
            try:
                x = float(item) if not isinstance(item, bool) else math.nan
            except (TypeError, ValueError):
                raise ParameterError(self.name, value, self.allowed()) from None
            if not (math.isfinite(x) and self.low <= x <= self.high):
                raise ParameterError(self.name, value, self.allowed())
            numbers.append(x)
        return ' '.join(repr(x) for x in numbers)


def array_values(text: str) -> list[float]:
    """Return the numbers of an :class:`ArraySpec` value (``[]`` for ``''``)."""
    return [float(x) for x in text.split()]


_G = 'physics'
# The one table of chunk compressions: record.compression -> the MCAP chunk's compression
# field ('' = none). The recorder, the writer and recover take it from here.
RECORD_COMPRESSION = {'zstd': 'zstd', 'lz4': 'lz4', 'none': ''}

SPECS: tuple[Spec, ...] = (
    # Cable and supports (paper section 2, model.md).
    Spec('cable.span', 600.0, 'm', 'horizontal distance l from the upper to the lower support',
         1e-3, 1e5),
    Spec('cable.height_difference', 60.0, 'm',
         'vertical drop h from the upper to the lower support (negative: uphill)', -1e5, 1e5),
    Spec('cable.length', 603.2, 'm', 'unstretched cable length L', 1e-3, 2e5),
    Spec('cable.axial_stiffness', 6.0e6, 'N', 'axial stiffness EA (Young modulus x area)',
         1e-3, 1e12),
    # Cable with weight, temperature and installation (model.md "Cable with weight").
    # mass_per_length = 0 is the massless cable of the paper, exactly.  The cable is defined by
    # cable.length unless install_sag or install_tension is > 0 (at most one; see check_joint).
    Spec('cable.mass_per_length', 0.0, 'kg/m',
         'cable mass per unstretched metre mu (0 = massless, the paper; 12 mm steel rope ~0.55)',
         0.0, 1000.0),
    Spec('cable.temperature', 20.0, 'degC', 'cable temperature during the ride', -100.0, 200.0),
    Spec('cable.reference_temperature', 20.0, 'degC',
         'temperature at which cable.length (or the installation) is given', -100.0, 200.0),
    Spec('cable.thermal_expansion', 1.2e-5, '1/K',
         'linear thermal expansion coefficient alpha: L(T) = L_ref (1 + alpha (T - T_ref))',
         0.0, 1e-3),
    Spec('cable.install_sag', 0.0, 'm',
         'if > 0: unloaded mid-span sag below the chord at the reference temperature, which '
         'then defines the cable instead of cable.length (needs mass_per_length > 0)',
         0.0, 1e4),
    Spec('cable.install_sag_ratio', 0.0, '1',
         'if > 0: the unloaded mid-span sag as a fraction of the span (0.02 = 2 %, as '
         'designers quote it); defines the cable like cable.install_sag', 0.0, 0.5),
    Spec('cable.install_tension', 0.0, 'N',
         'if > 0: unloaded horizontal tension at the reference temperature, which then '
         'defines the cable instead of cable.length',
         0.0, 1e10),
    # Body and trolley (paper section 4, model.md "general rigid-body pendulum").
    Spec('body.mass', 150.0, 'kg', 'mass m of the hanging body (rider)', 1e-6, 1e6),
    Spec('body.pendulum_length', 0.0, 'm',
         'distance Lp from the attachment point to the body centre of mass (0 = sliding mass)',
         0.0, 100.0),
    Spec('body.radius_of_gyration', 0.0, 'm',
         'radius of gyration k of the body about its own centre of mass (paper: k = Lp)',
         0.0, 100.0),
    Spec('trolley.mass', 0.0, 'kg', 'mass m_t of the trolley at the attachment point',
         0.0, 1e6),
    # Initial state (paper sections 3 and 5).
    Spec('initial.position', 0.5, 'm',
         'initial horizontal position a0 of the trolley, strictly between the supports',
         0.0, 1e5, low_open=True),
    Spec('initial.angle', 0.0, 'rad', 'initial pendulum angle theta0 (0 = hanging straight down)',
         -math.pi, math.pi),
    Spec('initial.lateral_angle', 0.0, 'rad', 'initial swing of the rider across the line '
         '(positive toward +y)', -1.5, 1.5),
    Spec('gravity', 9.81, 'm/s^2', 'gravitational acceleration g', 1e-6, 1000.0),
    # Brake actuator and resistance: all act at the trolley against its velocity, except drag.
    Spec('brake.max_force', 3000.0, 'N', 'largest brake force; larger commands are clamped',
         0.0, 1e7, live=True),
    Spec('brake.time_constant', 0.0, 's',
         'first-order lag of the brake actuator (0 = the force follows the command at once)',
         0.0, 100.0, live=True),
    Spec('resistance.rolling', 0.0, '1',
         'rolling resistance coefficient; the force is this times the cable normal force',
         0.0, 1.0, live=True),
    Spec('resistance.viscous', 0.0, 'N*s/m',
         'viscous (eddy-current) damping coefficient, force linear in speed', 0.0, 1e7,
         live=True),
    Spec('resistance.drag_area', 0.0, 'm^2',
         'aerodynamic drag area Cd*A of the body, acting at its centre of mass', 0.0, 100.0,
         live=True),
    Spec('resistance.air_density', 1.2, 'kg/m^3', 'air density rho', 0.0, 100.0, live=True),
    Spec('resistance.wind_speed', 0.0, 'm/s',
         'horizontal wind toward the lower support (positive: tailwind, negative: headwind)',
         -100.0, 100.0, live=True),
    Spec('resistance.smoothing_speed', 0.05, 'm/s',
         'speed scale eps of the smooth v/sqrt(v^2 + eps^2) that regularises brake and rolling '
         'friction at v = 0',
         1e-6, 10.0, live=True),
    # --- The line in three dimensions (docs/model.md, "The line in 3D") --------
    # The line frame puts both supports in its x-z plane (x along the chord's horizontal
    # projection), so any two supports are covered; the rider swings along and across it.
    Spec('resistance.side_drag_area', 0.0, 'm^2',
         'aerodynamic drag area Cd*A of the body to a wind from the side (across the line); '
         'resistance.drag_area is the frontal one', 0.0, 100.0, live=True),
    Spec('wind.speed', 0.0, 'm/s', 'mean horizontal wind speed (added to '
         'resistance.wind_speed, the along-line component)', 0.0, 100.0, live=True),
    Spec('wind.direction', 0.0, 'deg',
         'direction the wind blows toward, from the line (upper to lower support), counter-'
         'clockwise seen from above: 0 a tailwind, 90 across toward +y, 180 a headwind',
         -360.0, 360.0, live=True),
    Spec('wind.vertical', 0.0, 'm/s', 'vertical wind (positive up)', -50.0, 50.0, live=True),
    Spec('wind.gust', 'none', '', 'a gust on the mean wind: eog, the IEC 61400-1 extreme '
         'operating gust', choices=('none', 'eog')),
    Spec('wind.gust_time', 10.0, 's', 'simulated time at which the gust begins', 0.0, 1e7),
    Spec('wind.gust_period', 10.5, 's', 'duration T of the extreme operating gust (IEC: 10.5 s)',
         0.1, 1000.0),
    Spec('wind.gust_speed', 0.0, 'm/s', 'gust magnitude V_gust (0: from the turbulence class, '
         '3.3 sigma_1 with sigma_1 = I_ref (0.75 V + 5.6 m/s))', 0.0, 100.0),
    Spec('wind.gust_direction', 0.0, 'deg', 'direction the gust blows toward, as '
         'wind.direction', -360.0, 360.0),
    Spec('wind.turbulence_class', 'B', '', 'IEC 61400-1 turbulence class: I_ref = 0.16 (A), '
         '0.14 (B), 0.12 (C)', choices=('A', 'B', 'C')),
    Spec('wind.turbulence_intensity', 0.0, '1', 'turbulence intensity sigma_u / V of a seeded '
         'Kaimal turbulence on the mean wind (0: none); sigma_v = 0.8 sigma_u, sigma_w = 0.5 '
         'sigma_u', 0.0, 2.0),
    Spec('wind.turbulence_length', 100.0, 'm', 'Kaimal integral length scale of the along-wind '
         'component (8.1 Lambda_1; across: x 1/3, vertical: x 0.08)', 1.0, 1e4),
    Spec('wind.turbulence_seed', 0, '', 'seed of the turbulence (runs repeat bit for bit)', 0,
         2**31 - 1),
    Spec('cable.diameter', 0.0, 'm', "cable diameter, for the crosswind's load (mean and "
         "the EOG's peak) on a cable with weight (0: none)", 0.0, 1.0),
    Spec('cable.drag_coefficient', 1.2, '1', 'drag coefficient of the cable across the wind '
         '(a stranded rope: about 1.2)', 0.0, 10.0),
    # Obstacles near the line (trees, towers, terrain), world frame (x along the line from the
    # upper support, y across, z up): a box each, or a point (sizes 0), for the clearance.
    *(Spec(name, default, unit, text.format(i=i), *bounds)
      for i in (1, 2, 3)
      for name, default, unit, text, bounds in (
          (f'obstacle{i}.enabled', False, '', 'obstacle {i} is on the line', ()),
          (f'obstacle{i}.x', 0.0, 'm', 'obstacle {i}: centre along the line', (-1e5, 1e5)),
          (f'obstacle{i}.y', 0.0, 'm', 'obstacle {i}: centre across the line', (-1e5, 1e5)),
          (f'obstacle{i}.z', 0.0, 'm', 'obstacle {i}: centre height (z up, 0 at the upper '
           'support)', (-1e5, 1e5)),
          (f'obstacle{i}.size_x', 0.0, 'm', 'obstacle {i}: its length along x (0: a point)',
           (0.0, 1e5)),
          (f'obstacle{i}.size_y', 0.0, 'm', 'obstacle {i}: its width across (0: a point)',
           (0.0, 1e5)),
          (f'obstacle{i}.size_z', 0.0, 'm', 'obstacle {i}: its height (0: a point)',
           (0.0, 1e5)))),
    Spec('obstacles.rider_radius', 0.5, 'm', "the rider's reach around the centre of mass, "
         'taken off the clearance to an obstacle', 0.0, 10.0),
    # The ground under the line and the rider's feet, for the clearance to the ground (read
    # off the clearance envelope by the summary; the equations of motion do not see them).
    Spec('ground.profile', '', 'm', "the ground under the line: points 'x z; x z; ...' "
         '(world frame: x along the line from the upper support, z up, 0 at the upper '
         "support; x increasing), linear between them, level beyond the ends ('': none)",
         group='criteria'),
    Spec('body.feet_distance', 1.0, 'm', "height of the rider's centre of mass above the "
         'feet, the lowest point of the body hanging (a rider seated in a harness: ~1 m)',
         0.0, 10.0, group='criteria'),
    Spec('model.lateral', 'auto', '', 'the lateral degrees of freedom (the trolley across the '
         'line, the rider swinging across it): auto = when something pushes across (a '
         'crosswind, a gust across the line, turbulence, a lateral swing at the start), on = '
         'always', choices=('auto', 'on')),
    # --- End of the line: braking devices, end stop, failure injection ---------
    # Every device is off unless a scenario enables it, so the paper's runs are unchanged.
    # Positions are horizontal distances a from the upper support (like initial.position).
    # Each device has a fault: 'absent' (no force), 'weakened' (its brake and spring forces
    # times fault_factor) or 'late' (it engages fault_distance further down the line).
    # Equations and sources: docs/model.md, "Braking devices and the end of the line".
    Spec('cable.breaking_load', 64000.0, 'N',
         'minimum breaking load of the cable, for the safety factor (64 kN: a 10 mm 6x19 '
         'steel wire rope)', 1e-3, 1e9),
    Spec('devices.engagement_distance', 0.05, 'm',
         'travel over which a device engages: its preload, damping and brake grow linearly '
         'from 0 (the compliance of its bumper; keeps the force continuous)', 1e-4, 10.0),
    Spec('devices.bottom_out_stiffness', 1.0e6, 'N/m',
         'stiffness of the hard stop a device reaches beyond its stroke', 1.0, 1e9),
    Spec('devices.rest_speed', 0.05, 'm/s',
         'the rider is at rest when the mean speed of the trolley over landing.hold_time is '
         'below this', 1e-6, 10.0),
    # The devices, from the one device table (core/device_table.py): each one's enabled
    # row, its kind's parameters, its fault rows and its mount (where its reaction goes).
    *(Spec(**row) for device in DEVICES for row in spec_rows(device)),
    # The landing zone: where a rider must come to rest, and for how long.
    Spec('landing.start', 0.0, 'm',
         'start of the landing zone along the span (landing.end > landing.start defines a '
         'zone; both 0 = no landing zone)', 0.0, 1e5),
    Spec('landing.end', 0.0, 'm', 'end of the landing zone along the span', 0.0, 1e5),
    Spec('landing.hold_time', 3.0, 's',
         'at rest: over this time the trolley moves less than devices.rest_speed times it '
         '(its mean speed over the hold is below the rest speed)', 0.01, 1e4),
    # The commanded brake failing (applied by Simulator.step at the first tick from fault_time).
    Spec('brake.fault', 'none', '',
         'commanded-brake failure: stuck_zero releases, stuck_last holds the force it had, '
         'lag multiplies the actuator time constant',
         choices=('none', 'stuck_zero', 'stuck_last', 'lag')),
    Spec('brake.fault_time', 0.0, 's', 'simulated time from which the brake fault applies',
         0.0, 1e7),
    Spec('brake.fault_lag_factor', 10.0, '1', 'factor on brake.time_constant for the lag fault',
         1.0, 1e4),
    # Rider load criteria: the integrator keeps the level's time, the rest are checked after.
    Spec('criteria.acceleration_level_g', 1.0, 'g',
         'rider acceleration level whose time above is counted', 0.0, 100.0),
    # Several riders on one line (docs/model.md, "Several riders on one line"): rider 0 leaves
    # at t = 0, rider i after i intervals (or at its release time); each rider's own mass,
    # drag area and pendulum where given, else body.*/resistance.drag_area.
    Spec('dispatch.count', 1, '', 'riders sent down the line (1: the single-rider line)', 1, 20,
         group='dispatch'),
    Spec('dispatch.interval_s', 60.0, 's', 'time between two riders leaving the platform',
         0.0, 1e5, group='dispatch'),
    ArraySpec('dispatch.release_times', '', 's', 'when each rider leaves the platform '
              "(instead of dispatch.interval_s): the first 0, none earlier than the one "
              "before; '' = every dispatch.interval_s", 0.0, 1e7, group='dispatch'),
    ArraySpec('dispatch.masses', '', 'kg', "each rider's mass (instead of body.mass)",
              1e-6, 1e6, group='dispatch'),
    ArraySpec('dispatch.drag_areas', '', 'm^2',
              "each rider's drag area (instead of resistance.drag_area)", 0.0, 100.0,
              group='dispatch'),
    ArraySpec('dispatch.pendulum_lengths', '', 'm',
              "each rider's pendulum length (instead of body.pendulum_length)", 0.0, 100.0,
              group='dispatch'),
    Spec('dispatch.unload_time_s', 30.0, 's',
         'a rider is unclipped and leaves the line this long after it first reached the '
         'landing zone (landing.start), if it is at the landing end then (no landing zone: '
         'riders stay on the line)', 0.0, 1e5, group='dispatch'),
    Spec('dispatch.bumper_distance', 1.0, 'm',
         'distance between two trolleys along the line at which they (their riders) touch',
         0.0, 100.0, group='dispatch'),
    Spec('dispatch.bumper_stiffness', 2.0e5, 'N/m',
         'stiffness k of the contact between two trolleys (a rubber bumper)', 1.0, 1e9,
         group='dispatch'),
    Spec('dispatch.bumper_damping', 0.3, 's/m',
         "Hunt-Crossley damping alpha of the contact: force k d (1 + alpha d'), d the "
         'overlap (0: an elastic contact)', 0.0, 100.0, group='dispatch'),
    Spec('criteria.min_gap_m', 5.0, 'm',
         'smallest distance allowed between two riders on the line (beyond '
         'dispatch.bumper_distance), for the min_gap_m criterion', 0.0, 1e4,
         group='criteria'),
    # Integrator error control.
    Spec('integrator.rtol', 1e-8, '1', 'relative tolerance of the adaptive DOP853 integrator',
         1e-14, 1e-2),
    Spec('integrator.atol', 1e-9, '1', 'absolute tolerance of the adaptive DOP853 integrator',
         1e-16, 1.0),
    Spec('integrator.max_steps', 100000, '',
         'most internal steps in one tick; a tick that needs more is an integration failure '
         '(the ceiling bounds the work of a tick to seconds)', 10, 10**6),
    # Design criteria checked in the summary (docs/model.md, "Designer read-outs").
    Spec('criteria.max_acceleration_g', 2.0, 'g',
         'largest rider (body centre of mass) acceleration allowed', 0.0, 100.0,
         group='criteria'),
    Spec('criteria.max_time_above_level_s', 1.0, 's',
         'longest time the rider acceleration may stay above criteria.acceleration_level_g',
         0.0, 1e6, group='criteria'),
    Spec('criteria.max_onset_rate_gps', 15.0, 'g/s',
         'largest rate of change of the rider acceleration (jerk)', 0.0, 1e6, group='criteria'),
    Spec('criteria.max_end_stop_speed_kmh', 0.0, 'km/h',
         'largest speed allowed into the end stop (0: the end stop must not be hit)',
         0.0, 1000.0, group='criteria'),
    Spec('criteria.min_safety_factor', 5.0, '1',
         'smallest cable safety factor cable.breaking_load / peak anchor force', 0.0, 1e6,
         group='criteria'),
    Spec('criteria.min_clearance_m', 0.5, 'm',
         'smallest clearance of the rider to any obstacle (after obstacles.rider_radius)',
         -1e3, 1e3, group='criteria'),
    Spec('criteria.min_ground_clearance_m', 1.0, 'm',
         "smallest height of the rider's feet (body.feet_distance below the centre of mass) "
         'above the ground (ground.profile)', -1e3, 1e3, group='criteria'),
    Spec('criteria.max_energy_drift', 1e-6, '1',
         'largest relative energy drift |E + W - E0| / E_scale of a run that is trusted',
         0.0, 1.0, group='criteria'),
    Spec('criteria.max_arrival_speed_kmh', 24.0, 'km/h',
         'on a line without a landing zone: largest arrival speed at the lower support (the '
         'platform); 24 km/h: the typical upper arrival speed of active brake systems (ACCT)',
         0.0, 1000.0, group='criteria'),
    Spec('criteria.max_rider_decel_g', 0.6, 'g',
         'largest rider deceleration along the path, for the rider_deceleration criterion',
         0.0, 100.0, group='criteria'),
    # The rider's accelerometer (specific force in the rider's axes, gravity included: +1 g
    # in z at rest). Design choices under the ASTM F2291 acceleration limits.
    Spec('criteria.max_accel_x_g', 2.0, 'g',
         "largest |x| (forward-back) reading of the rider's accelerometer", 0.0, 100.0,
         group='criteria'),
    Spec('criteria.max_accel_y_g', 1.0, 'g',
         "largest |y| (sideways) reading of the rider's accelerometer", 0.0, 100.0,
         group='criteria'),
    Spec('criteria.max_accel_z_g', 3.0, 'g',
         "largest z (up the body) reading of the rider's accelerometer (1 g hanging at rest)",
         0.0, 100.0, group='criteria'),
    Spec('criteria.min_accel_z_g', 0.2, 'g',
         "smallest z reading of the rider's accelerometer (near 0 the rider is weightless in "
         'the harness: the hanger goes slack)', -100.0, 100.0, group='criteria'),
    Spec('criteria.max_swing_angle_rad', 1.35, 'rad',
         'largest swing of the pendulum along the line, |theta|: the lanyard is horizontal, '
         'against the trolley and the cable, at pi/2; 1.35 rad leaves 0.22 rad (13 deg)',
         0.0, 3.2, group='criteria'),
    Spec('criteria.max_lateral_swing_rad', 0.35, 'rad',
         'largest swing of the rider across the line, |phi| (3D model: wind or a lateral '
         'start)', 0.0, 3.2, group='criteria'),
    Spec('criteria.max_lateral_offset_m', 3.0, 'm',
         "largest offset of the rider's centre of mass from the vertical plane of the chord "
         '(3D model)', 0.0, 1e3, group='criteria'),
    Spec('landing.time_limit', 0.0, 's',
         'the rider must be at rest in the landing zone by this time (0 = by the end of the '
         'run)', 0.0, 1e7, group='criteria'),
    # Device ratings: ILLUSTRATIVE defaults, not a vendor's; set your device's.
    *(Spec(**row, group='criteria') for device in DEVICES for row in rating_rows(device)),
    # Faults a brake controller must survive (core/faults.py); never applied to the truth.
    Spec('faults.seed', 0, '', 'seed of the fault random streams (runs repeat bit for bit)',
         0, 2**31 - 1, group='faults'),
    Spec('faults.position_noise', 0.0, 'm',
         'standard deviation of the noise on positions the controller sees', 0.0, 1e3,
         group='faults'),
    Spec('faults.velocity_noise', 0.0, 'm/s',
         'standard deviation of the noise on velocities the controller sees', 0.0, 1e3,
         group='faults'),
    Spec('faults.angle_noise', 0.0, 'rad',
         'standard deviation of the noise on angles the controller sees', 0.0, 10.0,
         group='faults'),
    Spec('faults.state_delay_steps', 0, '',
         'steps by which the state the controller sees lags the truth', 0, 10000,
         group='faults'),
    Spec('faults.command_delay_steps', 0, '',
         'steps by which a received brake command takes effect late', 0, 10000,
         group='faults'),
    Spec('faults.command_drop_rate', 0.0, '1',
         'probability that a brake command is lost', 0.0, 1.0, group='faults'),
    # Node and run control (used by the ROS node and the headless CLI, not by the physics).
    Spec('sim.rate', 100.0, 'Hz', 'step and publish rate; one step is 1/rate simulated seconds',
         0.001, 10000.0, group='node'),
    Spec('sim.time_mode', 'accelerated', '', 'how simulated time relates to wall time',
         choices=('realtime', 'accelerated', 'max', 'lockstep'), live=True, group='node'),
    Spec('sim.time_scale', 10.0, '1', 'speed-up over real time in accelerated mode',
         0.001, 10000.0, live=True, group='node'),
    Spec('sim.duration', 60.0, 's', 'simulated seconds to run (0 = until shutdown)',
         0.0, 1e7, live=True, group='node'),
    Spec('sim.stop_on_arrival', False, '',
         'end the run when the trolley reaches the lower support',
         live=True, group='node'),
    Spec('sim.stop_at_position', 0.0, 'm',
         'end the run when the trolley passes this position along the span (0 = never)',
         0.0, 1e5, live=True, group='node'),
    Spec('sim.lockstep_timeout', 1.0, 's',
         'wall seconds to wait for a brake command in lockstep mode before stepping anyway',
         0.0, 3600.0, low_open=True, live=True, group='node'),
    Spec('brake.command_timeout', 0.0, 's',
         'simulated seconds without a brake command before brake.on_timeout applies (0 = never)',
         0.0, 3600.0, live=True, group='node'),
    Spec('brake.on_timeout', 'hold', '',
         'what a stale brake command becomes: hold the last, release (0 N) or full force',
         choices=('hold', 'release', 'full'), live=True, group='node'),
    Spec('frame_id', 'world', '', 'frame of every published pose (REP 103, z up)', group='node'),
    # The line's own brake controller (slide_sim/control/declared.py): run in-process by
    # slide_sim simulate, campaign and calibrate unless --controller says otherwise.
    Spec('control.controller', 'none', '',
         "the brake controller the line is built for: 'none', 'example' (the example braking "
         "curve, slide_sim.control.braking_curve) or a factory 'module:callable'",
         group='control'),
    Spec('control.settings', '', '',
         "the declared controller's own settings, 'name=value' separated by spaces (for "
         "'example': zone.stop=515 hold.deceleration=1.5, the names of its table)",
         group='control'),
    Spec('sim.executor', 'events', '',
         "the executor the node spins: rclpy's EventsExecutor (dispatch in C++; the fast "
         'choice) or the SingleThreadedExecutor', choices=('events', 'single_threaded'),
         group='node'),
    # Recording (each run, from start or ~/reset, to its own MCAP file).
    Spec('record.enabled', True, '', 'record the run to MCAP', group='node'),
    Spec('record.path', '', '',
         'MCAP file to write; empty = $ROS_HOME/slide_sim/runs/zipline_sim_<UTC time>.mcap',
         group='node'),
    Spec('record.compression', 'zstd', '', 'chunk compression',
         choices=tuple(RECORD_COMPRESSION), group='node'),
    Spec('record.topics', '', '',
         'topics to record, separated by spaces or commas, as published (empty = all)',
         group='node'),
    Spec('record.clock', True, '', 'also record /clock', group='node'),
    Spec('record.flush_interval', 1.0, 's',
         'simulated seconds between chunk flushes (a chunk is also flushed every wall second)',
         0.0, 3600.0, low_open=True, group='node'),
    Spec('record.overwrite', False, '', 'allow record.path to replace an existing file',
         group='node'),
)

SPEC_BY_NAME: dict[str, Spec] = {s.name: s for s in SPECS}
LIVE_NAMES: frozenset[str] = frozenset(s.name for s in SPECS if s.live)
# The live parameters of the physics: what Simulator.update applies at once.
LIVE_PHYSICS: tuple[str, ...] = tuple(s.name for s in SPECS if s.live and s.group == 'physics')


def in_force(active: 'Params', pending: 'Params') -> 'Params':
    """Return the parameters in force after a change: the live ones taken from ``pending``.

    The others keep their ``active`` values until the next reset.  The node and the
    reproduction of a recording both use this, so they apply a change the same way.
    """
    return active.replace({n: pending[n] for n in LIVE_NAMES})


PHYSICS_NAMES: tuple[str, ...] = tuple(s.name for s in SPECS if s.group == 'physics')


def defaults() -> dict[str, Any]:
    """Every parameter's default value, by dotted name."""
    return {s.name: s.default for s in SPECS}


class Params(Mapping):
    """A validated, immutable set of every parameter in ``SPECS``, read by dotted name.

    >>> p = Params({'body.mass': 80.0})
    >>> p['body.mass'], p['cable.span']
    (80.0, 600.0)

    Each value is checked against its range, and the set against the rules that join
    parameters (a0 between the supports, a non-singular pendulum).  A bad value raises
    :class:`ParameterError` naming the parameter, the value and what is allowed.
    """

    def __init__(self, values: Mapping[str, Any] | None = None):
        self._values = _validated(defaults(), values or {})

    def __getitem__(self, name: str) -> Any:
        return self._values[name]

    def __iter__(self):
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def replace(self, updates: Mapping[str, Any]) -> 'Params':
        """Return a new validated set with ``updates`` applied.

        This set's values are valid already: only the updates are coerced (then the joint
        rules checked), which a campaign case, built by two replaces, feels.
        """
        new = Params.__new__(Params)
        new._values = _validated(dict(self._values), updates)
        return new

    def physics(self) -> dict[str, Any]:
        """Return the physics parameters only."""
        return {n: self._values[n] for n in PHYSICS_NAMES}

    def __repr__(self) -> str:
        return f'Params({self._values!r})'


def _validated(merged: dict[str, Any], values: Mapping[str, Any]) -> dict[str, Any]:
    """Coerce ``values`` into ``merged`` (valid values by name), check the joint rules."""
    for name, value in values.items():
        spec = SPEC_BY_NAME.get(name)
        if spec is None:
            raise ParameterError(name, value, 'unknown parameter' + closest(name))
        merged[name] = spec.coerce(value)
    check_joint(merged)
    ground_points(merged['ground.profile'])
    return merged


def ground_points(profile: str) -> list[tuple[float, float]]:
    """Return the points ``(x, z)`` of a ``ground.profile``, or raise ParameterError.

    ``'0 -20; 300 -70.5; 600 -80'``: pairs separated by ``;`` (or new lines), x and z by
    blanks or a comma; at least two points, x strictly increasing, all finite.
    """
    allowed = ("'x z; x z; ...': at least two points of finite numbers (m), x strictly "
               "increasing ('' for no ground)")
    text = profile.replace('\n', ';').strip()
    if not text:
        return []
    points = []
    for part in text.split(';'):
        if not part.strip():
            continue
        fields = part.replace(',', ' ').split()
        try:
            x, z = (float(f) for f in fields)
        except ValueError:
            raise ParameterError('ground.profile', profile, allowed) from None
        if not (math.isfinite(x) and math.isfinite(z)) or (points and x <= points[-1][0]):
            raise ParameterError('ground.profile', profile, allowed)
        points.append((x, z))
    if len(points) < 2:
        raise ParameterError('ground.profile', profile, allowed)
    return points


def ground_highest(points, x0: float, x1: float) -> float:
    """Return the ground's highest z over ``[x0, x1]`` (linear between points, level beyond)."""
    xs = [x for x, _ in points]

    def at(x):
        if x <= xs[0]:
            return points[0][1]
        if x >= xs[-1]:
            return points[-1][1]
        i = next(k for k in range(1, len(xs)) if xs[k] >= x)
        (xa, za), (xb, zb) = points[i - 1], points[i]
        return za + (zb - za) * (x - xa) / (xb - xa)

    inside = [z for x, z in points if x0 < x < x1]
    return max([at(x0), at(x1), *inside])


def closest(name: str, known: Iterable[str] | None = None) -> str:
    """Say which known names are closest to an unknown ``name`` (up to three), or ''."""
    import difflib
    names = sorted(SPEC_BY_NAME if known is None else known)
    close = difflib.get_close_matches(str(name), names, n=3, cutoff=0.6)
    return f' (did you mean {", ".join(map(repr, close))}?)' if close else ''


def lateral_model(v: Mapping[str, Any]) -> bool:
    """Whether a run needs the lateral degrees of freedom (``model.lateral``).

    On when asked (``on``), or when something pushes across the line: a crosswind, a gust or
    turbulence with a lateral part, a lateral swing at the start.
    """
    from slide_sim.core import wind  # numba kernels: only when a Params asks
    return (v['model.lateral'] == 'on' or v['initial.lateral_angle'] != 0.0
            or wind.lateral(v))


def total_weight(v: Mapping[str, Any]) -> float:
    """Weight of everything the cable carries: body and trolley, N."""
    return (v['body.mass'] + v['trolley.mass']) * v['gravity']


# The parameters that define the cable instead of cable.length when > 0 (at most one).
INSTALL_NAMES = ('cable.install_sag', 'cable.install_sag_ratio', 'cable.install_tension')


def check_joint(v: Mapping[str, Any]) -> None:
    """Check the rules that join several parameters; raise ParameterError on the first broken."""
    span = v['cable.span']
    a0 = v['initial.position']
    if not 0.0 < a0 < span:
        raise ParameterError('initial.position', a0,
                             f'strictly between the supports, 0 < a0 < cable.span = {span!r} m')
    installs = [n for n in INSTALL_NAMES if v[n] > 0.0]
    if len(installs) > 1:
        raise ParameterError(installs[1], v[installs[1]],
                             'exactly one of cable.length, ' + ', '.join(INSTALL_NAMES)
                             + f' defines the cable: with {installs[0]} = {v[installs[0]]!r} '
                             f'set, {installs[1]} must be 0')
    for name in ('cable.install_sag', 'cable.install_sag_ratio'):
        if v[name] > 0.0 and v['cable.mass_per_length'] == 0.0:
            raise ParameterError(name, v[name],
                                 'a massless cable has no unloaded sag: set '
                                 'cable.mass_per_length > 0, or define the cable by '
                                 'cable.length or cable.install_tension')
    lp, k, mt = v['body.pendulum_length'], v['body.radius_of_gyration'], v['trolley.mass']
    if lp > 0.0 and k == 0.0 and mt == 0.0:
        raise ParameterError(
            'body.radius_of_gyration', k,
            'a point mass (k = 0) on a pendulum needs a trolley with mass > 0: with '
            "trolley.mass = 0 and k = 0 the mass matrix is singular. The paper's pendulum "
            'case is k = body.pendulum_length with trolley.mass = 0')
    duration, rate = v['sim.duration'], v['sim.rate']
    if duration > 0.0 and round(duration * rate) < 1:
        raise ParameterError('sim.duration', duration,
                             f'at least one step: at sim.rate = {rate!r} Hz, {duration!r} s is '
                             f'round({duration * rate!r}) = 0 steps; give sim.duration >= '
                             f'1/sim.rate = {1.0 / rate!r} s (or 0: until shutdown)')
    check_devices(v)
    check_dispatch(v)


def check_devices(v: Mapping[str, Any]) -> None:
    """Check that every enabled device lies on the line; raise ParameterError.

    From the device table: a stretch must end after it begins, a device must engage before
    the lower support and before the end stop's face (the trolley never gets behind it).
    """
    span = v['cable.span']
    buffers = [d for d in DEVICES if d.kind == 'buffer' and v[d.name + '.enabled']]
    for d in buffers:
        if not v[d.name + '.clearance'] < span:
            raise ParameterError(f'{d.name}.clearance', v[d.name + '.clearance'],
                                 f'it must be less than cable.span = {span!r} m')
    face = min((span - v[d.name + '.clearance'] for d in buffers), default=None)
    for d in DEVICES:
        name = position_name(d)
        if name is None or not v[d.name + '.enabled']:
            continue
        if d.kind == 'eddy_stretch' and not v[f'{d.name}.start'] < v[f'{d.name}.end']:
            raise ParameterError(f'{d.name}.end', v[f'{d.name}.end'], 'it must be greater '
                                 f'than {d.name}.start = {v[d.name + ".start"]!r} m')
        if not v[name] < span:
            raise ParameterError(name, v[name], f'it must lie before the lower support, < '
                                 f'cable.span = {span!r} m')
        if face is not None and not v[name] < face:
            raise ParameterError(name, v[name], "it must lie before the end stop's face, < "
                                 f'cable.span - end_stop.clearance = {face!r} m (the trolley '
                                 'never gets behind the end stop, so the device would never '
                                 'engage)')


DISPATCH_ARRAYS = ('dispatch.release_times', 'dispatch.masses', 'dispatch.drag_areas',
                   'dispatch.pendulum_lengths')


def check_dispatch(v: Mapping[str, Any]) -> None:
    """Check the dispatch rows against each other; raise ParameterError on the first broken."""
    n = v['dispatch.count']
    for name in DISPATCH_ARRAYS:
        values = array_values(v[name])
        if values and len(values) != n:
            raise ParameterError(name, v[name], f'one value per rider: dispatch.count = {n} '
                                 f'values (got {len(values)}), or empty')
    times = array_values(v['dispatch.release_times'])
    if times and times[0] != 0.0:
        raise ParameterError('dispatch.release_times', v['dispatch.release_times'],
                             'the first rider leaves at 0 s')
    if any(b < a for a, b in zip(times, times[1:], strict=False)):
        raise ParameterError('dispatch.release_times', v['dispatch.release_times'],
                             'each rider leaves no earlier than the one before')
    if n > 1:
        if v['sim.stop_on_arrival']:
            raise ParameterError('sim.stop_on_arrival', True, 'false with dispatch.count > 1 '
                                 '(several riders arrive at several instants): give '
                                 'sim.duration')
        if lateral_model(v):
            raise ParameterError('dispatch.count', n, '1 for a line in 3D (model.lateral, a '
                                 'crosswind, gust or turbulence, a lateral swing): several '
                                 'riders ride the planar model')
        if n > 1 and v['sim.stop_at_position'] > 0.0:
            raise ParameterError('sim.stop_at_position', v['sim.stop_at_position'],
                                 '0 with dispatch.count > 1: give sim.duration')


def release_times(v: Mapping[str, Any]) -> list[float]:
    """Return when each rider leaves the platform, s (rider 0 at 0)."""
    times = array_values(v['dispatch.release_times'])
    if times:
        return times
    return [i * v['dispatch.interval_s'] for i in range(v['dispatch.count'])]


# The per-rider rows and the single-rider parameter each one replaces.
RIDER_ROWS = {'dispatch.masses': 'body.mass', 'dispatch.drag_areas': 'resistance.drag_area',
              'dispatch.pendulum_lengths': 'body.pendulum_length'}


def rider_params(v: 'Params') -> list['Params']:
    """Return each rider's own parameter set: ``v`` with its mass, drag area and pendulum."""
    n = v['dispatch.count']
    arrays = {row: array_values(v[row]) for row in RIDER_ROWS}
    out = []
    for i in range(n):
        updates = {one: arrays[row][i] for row, one in RIDER_ROWS.items() if arrays[row]}
        updates['dispatch.count'] = 1
        for row in DISPATCH_ARRAYS:
            updates[row] = ''
        out.append(v.replace(updates))
    return out


def element_name(name: str) -> tuple[str, int] | None:
    """Return ``(array, index)`` of an element name ``dispatch.masses[1]``, else None.

    Only the per-rider arrays (:class:`ArraySpec`) have elements; a campaign varies one
    rider's value by it.
    """
    if not name.endswith(']') or '[' not in name:
        return None
    base, _, index = name[:-1].partition('[')
    if not isinstance(SPEC_BY_NAME.get(base), ArraySpec) or not index.isdigit():
        return None
    return base, int(index)


def with_elements(values: Mapping[str, Any]) -> dict[str, Any]:
    """Return ``values`` with every element (``dispatch.masses[1]: 90``) set in its array.

    The array is the one ``values`` gives, else one value per rider (``dispatch.count``)
    from the single-rider parameter it replaces (``body.mass``) or, for the release times,
    from ``dispatch.interval_s``; an index at or past ``dispatch.count`` is refused.
    """
    out = {k: v for k, v in values.items() if element_name(k) is None}
    elements = [(element_name(k), v) for k, v in values.items() if element_name(k)]
    if not elements:
        return out
    n = out.get('dispatch.count', SPEC_BY_NAME['dispatch.count'].default)
    for (base, index), value in elements:
        name = f'{base}[{index}]'
        spec = SPEC_BY_NAME[base]
        if not isinstance(n, int) or isinstance(n, bool) or not index < n:
            raise ParameterError(name, value, f'an index below dispatch.count = {n!r}')
        array = array_values(spec.coerce(out.get(base, '')))
        if not array:
            if base == 'dispatch.release_times':
                step = out.get('dispatch.interval_s', SPEC_BY_NAME['dispatch.interval_s'].default)
                array = [i * float(step) for i in range(n)]
            else:
                one = RIDER_ROWS[base]
                array = [float(out.get(one, SPEC_BY_NAME[one].default))] * n
        one_value = ArraySpec(name, '', spec.unit, spec.description, spec.low, spec.high)
        array[index] = float(array_values(one_value.coerce([value]))[0])
        out[base] = spec.coerce(array)
    return out
