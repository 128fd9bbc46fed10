"""A campaign spec: what to vary, what to run, what to judge; parsed and checked before any case.

A spec is a YAML mapping (see ``config/campaigns/`` and the README, "Design campaigns")::

    name: paper_envelope
    base: paper_long_mass            # a shipped scenario name, or a params file (relative to
                                     # the spec's folder)
    overrides: {resistance.drag_area: 0.5}
    duration: 60.0                   # s; default sim.duration of the base
    stop_on_arrival: true            # default sim.stop_on_arrival of the base
    stop_at_position: 560.0          # m: end each ride after it passes this (sim.stop_at_position)
    axes:                            # every parameter by its full dotted name
      body.mass: {range: [40, 150, 10]}          # start, stop (inclusive), step
      resistance.wind_speed: {values: [-8, -4, 0, 4, 8]}
      brake.time_constant: {linspace: [0.0, 0.5, 6]}
      resistance.rolling: {uniform: [0.001, 0.004]}        # Monte Carlo draws ...
      resistance.air_density: {normal: [1.2, 0.05]}
      controller.gain.kp: {truncnormal: [3.0, 0.5, 2.0, 4.0]}   # mean, sd, low, high
      wind.direction: {range: [0, 330, 30]}
      wind.gust_direction: {same_as: wind.direction}   # takes the other axis's value per case
    samples: 20                      # draws per grid point (needs a seed)
    seed: 1
    controller:                      # optional: a brake law run in-process each step
      callable: slide_sim.control.braking_curve:for_ride
      settings: {zone.start: 300.0}  # varied as controller.<name>
    criteria:                        # name: rule (see slide_sim.campaign.spec_criteria)
      arrival_speed: {figure: arrival_speed_kmh, max: 24.0}
    report: {x: body.mass, series: resistance.wind_speed, map: [body.mass, resistance.wind_speed]}
    wind_limit: {speed: wind.speed, direction: wind.direction}   # see campaign.wind_limit

Every mistake raises :class:`SpecError` naming the key, the value and what is allowed.
"""

from dataclasses import dataclass, field
import importlib
import math
import os
from typing import Any, Mapping

from slide_sim.campaign.errors import SpecError
from slide_sim.core import scenarios
from slide_sim.core.params import SPEC_BY_NAME, ParameterError, Spec, closest, element_name
from slide_sim.core.params_file import (
    NotRegularFile,
    load_params_file,
    open_regular,
    parse_params_text,
)

CONTROLLER_PREFIX = 'controller.'
GRIDS = ('values', 'range', 'linspace')
DRAWS = ('uniform', 'normal', 'truncnormal')
# An axis that follows another axis, case by case (a gust along the mean wind's direction).
SAME_AS = 'same_as'
TOP_KEYS = ('name', 'description', 'base', 'overrides', 'duration', 'stop_on_arrival',
            'stop_at_position', 'axes',
            'samples', 'seed', 'controller', 'criteria', 'report', 'wind_limit')
# The cases are checked and hashed before any ride: a million take minutes and some hundred
# MB (bench/RESULTS.md), more is refused before anything is built.
MAX_CASES = 1_000_000

@dataclass(frozen=True)
class Axis:
    """One varied parameter: a grid, a Monte Carlo draw, or the value of another axis.

    A grid has ``values``; a draw its ``kind`` and ``args``; an axis ``same_as`` another has
    ``kind`` ``same_as`` and ``args`` the other's name.
    """

    name: str
    kind: str                       # 'grid', one of DRAWS, or SAME_AS
    values: tuple = ()
    args: tuple = ()

    @property
    def random(self) -> bool:
        return self.kind in DRAWS

    @property
    def linked(self) -> bool:
        return self.kind == SAME_AS


@dataclass
class CampaignSpec:
    """A parsed, checked spec; see the module docstring."""

    name: str
    path: str | None
    base: str
    base_values: dict
    overrides: dict
    duration: float
    stop_on_arrival: bool
    axes: tuple[Axis, ...]
    samples: int
    seed: int | None
    controller: str | None
    controller_settings: dict
    criteria: dict
    report: dict
    description: str = ''
    raw: dict = field(default_factory=dict)
    wind_limit: dict = field(default_factory=dict)   # {speed: axis, direction: axis} or {}

    @property
    def grid_axes(self) -> tuple[Axis, ...]:
        return tuple(a for a in self.axes if a.kind == 'grid')

    @property
    def random_axes(self) -> tuple[Axis, ...]:
        return tuple(a for a in self.axes if a.random)

    @property
    def n_cases(self) -> int:
        n = self.samples
        for a in self.grid_axes:
            n *= len(a.values)
        return n

    def payload(self) -> dict:
        """Return what a worker needs to run a case: plain data, picklable, small."""
        return {'base_values': self.base_values, 'overrides': self.overrides,
                'duration': self.duration, 'stop_on_arrival': self.stop_on_arrival,
                'controller': self.controller, 'controller_settings': self.controller_settings,
                'criteria': self.criteria}


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SpecError(f'{where} = {value!r}: allowed is a finite number')
    return float(value)


def check_value(name: str, value: Any, controller_settings: Mapping | None = None) -> Any:
    """Check one parameter value against its declared range; return it coerced."""
    if not isinstance(name, str):
        raise SpecError(f'{name!r}: a parameter is named by its full dotted name (a string)')
    if name.startswith(CONTROLLER_PREFIX):
        from slide_sim.control import braking_curve
        key = name[len(CONTROLLER_PREFIX):]
        spec = braking_curve.SPEC_BY_NAME_CONTROLLER.get(key)
        if spec is None:
            return value  # another controller's own setting: its factory checks it
    elif element_name(name) is not None:
        # One rider's value of a per-rider array (dispatch.masses[1]): a number in its range.
        base = SPEC_BY_NAME[element_name(name)[0]]
        spec = Spec(name, 0.0, base.unit, base.description, base.low, base.high)
    else:
        spec = SPEC_BY_NAME.get(name)
        if spec is None:
            raise SpecError(f'unknown parameter {name!r}{closest(name)}: a parameter by its '
                            'full dotted name, as in the params files, or '
                            f'{CONTROLLER_PREFIX}<setting> for the controller')
    try:
        return spec.coerce(value)
    except ParameterError as exc:
        raise SpecError(str(exc)) from None


def _count(name: str, rule: Any) -> int:
    """How many values an axis rule gives (1 for a draw), without building them."""
    if not isinstance(rule, Mapping) or len(rule) != 1:
        return 1
    (kind, arg), = rule.items()
    where = f'axes.{name}.{kind}'
    if kind == 'values' and isinstance(arg, list):
        return max(1, len(arg))
    if kind == 'linspace' and isinstance(arg, list) and len(arg) == 3:
        n = arg[2]
        return n if isinstance(n, int) and not isinstance(n, bool) and n >= 1 else 1
    if kind == 'range' and isinstance(arg, list) and len(arg) == 3:
        start, stop, step = (_number(where, a) for a in arg)
        if step > 0.0 and stop >= start:
            count = (stop - start) / step + 1.0
            return int(min(count, 1e18))
    return 1


def _grid(name: str, rule: str, arg: Any) -> tuple:
    where = f'axes.{name}.{rule}'
    if rule == 'values':
        if not isinstance(arg, list) or not arg:
            raise SpecError(f'{where} = {arg!r}: allowed is a non-empty list of values')
        values = list(arg)
    else:
        if not isinstance(arg, list) or len(arg) != 3:
            raise SpecError(f'{where} = {arg!r}: allowed is [start, stop, '
                            + ('step]' if rule == 'range' else 'count]'))
        start, stop = _number(where, arg[0]), _number(where, arg[1])
        if rule == 'range':
            step = _number(where, arg[2])
            if not step > 0.0 or stop < start:
                raise SpecError(f'{where} = {arg!r}: allowed is start <= stop and step > 0')
            count = int(math.floor((stop - start) / step + 1e-9)) + 1
            if count > MAX_CASES:
                raise SpecError(f'{where} = {arg!r}: {count} values; at most {MAX_CASES} '
                                'cases in one spec')
            # start + k*step, not an accumulated sum: no rounding drift along the axis.
            values = [start + k * step for k in range(count)]
        else:
            if isinstance(arg[2], bool) or not isinstance(arg[2], int) or arg[2] < 1:
                raise SpecError(f'{where} = {arg!r}: count must be an integer >= 1')
            n = arg[2]
            if n > MAX_CASES:
                raise SpecError(f'{where} = {arg!r}: {n} values; at most {MAX_CASES} cases in '
                                'one spec')
            values = [start] if n == 1 else [start + (stop - start) * k / (n - 1)
                                             for k in range(n)]
    checked = tuple(check_value(name, v) for v in values)
    if len(set(checked)) != len(checked):
        raise SpecError(f'{where}: the values repeat ({list(checked)!r})')
    return checked


def _draw(name: str, rule: str, arg: Any) -> tuple:
    where = f'axes.{name}.{rule}'
    sizes = {'uniform': 2, 'normal': 2, 'truncnormal': 4}
    shape = {'uniform': '[low, high]', 'normal': '[mean, sd]',
             'truncnormal': '[mean, sd, low, high]'}[rule]
    if not isinstance(arg, list) or len(arg) != sizes[rule]:
        raise SpecError(f'{where} = {arg!r}: allowed is {shape}')
    args = tuple(_number(where, a) for a in arg)
    if rule == 'uniform':
        low, high = args
        if not low < high:
            raise SpecError(f'{where} = {arg!r}: an impossible distribution, low < high needed')
        bounds = (low, high)
    elif rule == 'normal':
        if not args[1] > 0.0:
            raise SpecError(f'{where} = {arg!r}: an impossible distribution, sd > 0 needed')
        bounds = ()
    else:
        mean, sd, low, high = args
        if not sd > 0.0 or not low < high:
            raise SpecError(f'{where} = {arg!r}: an impossible distribution, sd > 0 and '
                            'low < high needed')
        bounds = (low, high)
    # A bounded draw must stay inside the parameter's range; an unbounded one is checked per
    # case (and refused before any case runs) when it is generated.
    for b in bounds:
        check_value(name, b)
    return args


def _axis(name: str, rule: Any) -> Axis:
    if not isinstance(name, str):
        raise SpecError(f'axes: the key {name!r} must be a parameter name')
    if (not name.startswith(CONTROLLER_PREFIX) and name not in SPEC_BY_NAME
            and element_name(name) is None):
        check_value(name, None)  # raises: unknown parameter, with the known ones
    if not isinstance(rule, Mapping) or len(rule) != 1:
        raise SpecError(f'axes.{name} = {rule!r}: allowed is one of '
                        + ', '.join(f'{{{k}: ...}}' for k in GRIDS + DRAWS + (SAME_AS,)))
    (kind, arg), = rule.items()
    if kind in GRIDS:
        return Axis(name, 'grid', values=_grid(name, kind, arg))
    if kind in DRAWS:
        return Axis(name, kind, args=_draw(name, kind, arg))
    if kind == SAME_AS:
        if not isinstance(arg, str):
            raise SpecError(f'axes.{name}.{SAME_AS} = {arg!r}: allowed is the name of another '
                            'axis, whose value this parameter takes in every case')
        return Axis(name, SAME_AS, args=(arg,))
    raise SpecError(f'axes.{name}: unknown rule {kind!r}; allowed: '
                    + ', '.join(GRIDS + DRAWS + (SAME_AS,)))


def _check_links(axes: tuple[Axis, ...]) -> None:
    """Refuse a ``same_as`` axis that does not follow a grid or a draw in its range."""
    by_name = {a.name: a for a in axes}
    for axis in axes:
        if not axis.linked:
            continue
        target = by_name.get(axis.args[0])
        where = f'axes.{axis.name}.{SAME_AS} = {axis.args[0]!r}'
        if target is None or target is axis:
            raise SpecError(f'{where}: not another axis of this spec; allowed: '
                            + ', '.join(a.name for a in axes if a is not axis and not a.linked))
        if target.linked:
            raise SpecError(f'{where}: that axis is itself {SAME_AS} {target.args[0]!r}; '
                            f'name {target.args[0]!r} instead')
        # Its values must be values of this parameter too: each grid value now; a draw's
        # bounds (an unbounded draw is checked case by case when the cases are generated).
        values = target.values if target.kind == 'grid' else (
            target.args if target.kind == 'uniform' else target.args[2:])
        for v in values:
            try:
                check_value(axis.name, v)
            except SpecError as exc:
                raise SpecError(f'{where}: {exc}') from None


WIND_LIMIT_KEYS = {'speed': ('wind.speed', 'm/s'), 'direction': ('wind.direction', 'deg')}


def _wind_limit(doc: Any, axes: tuple[Axis, ...]) -> dict:
    """Check the ``wind_limit:`` section: the wind speed and direction axes (grids) to judge.

    ``{}`` (or ``wind_limit: {}``) names the defaults, ``wind.speed`` and ``wind.direction``;
    absent, there is no wind limit.  See :mod:`slide_sim.campaign.wind_limit`.
    """
    if doc is None:
        return {}
    if not isinstance(doc, Mapping) or set(doc) - set(WIND_LIMIT_KEYS):
        raise SpecError(f'wind_limit = {doc!r}: allowed is {{speed: <axis>, direction: <axis>}}'
                        ' (defaults wind.speed and wind.direction)')
    by_name = {a.name: a for a in axes}
    out = {}
    for key, (default, unit) in WIND_LIMIT_KEYS.items():
        name = doc.get(key, default)
        where = f'wind_limit.{key} = {name!r}'
        axis = by_name.get(name) if isinstance(name, str) else None
        grids = [a.name for a in axes if a.kind == 'grid'
                 and getattr(SPEC_BY_NAME.get(a.name), 'unit', None) == unit]
        allowed = f'allowed: a grid axis in {unit} ({", ".join(grids) or "none in this spec"})'
        if axis is None:
            raise SpecError(f'{where}: not an axis of this spec; {allowed}')
        if axis.kind != 'grid':
            raise SpecError(f'{where}: a {axis.kind} axis; the limit is read off a grid '
                            f'(values, range or linspace), not draws; {allowed}')
        if getattr(SPEC_BY_NAME.get(name), 'unit', None) != unit:
            raise SpecError(f'{where}: not a wind {key} in {unit}; {allowed}')
        out[key] = name
    if out['speed'] == out['direction']:
        raise SpecError(f'wind_limit: speed and direction are the same axis {out["speed"]!r}')
    speeds = by_name[out['speed']].values
    if min(speeds) < 0.0:
        raise SpecError(f'wind_limit.speed = {out["speed"]!r}: its values {list(speeds)} must '
                        'be speeds >= 0 (the radius of the chart); give the direction by the '
                        'direction axis')
    seen = {}
    for d in by_name[out['direction']].values:
        key = round(d % 360.0, 9)
        if key in seen:
            raise SpecError(f'wind_limit.direction = {out["direction"]!r}: {seen[key]:g} and '
                            f'{d:g} deg are the same direction')
        seen[key] = d
    return out


# What a campaign may ask for, in integrator steps (a step takes tens of microseconds on one
# core): a ride of the line lasts minutes, 1e7 steps is more than a day simulated at 100 Hz.
MAX_RIDE_STEPS = 10_000_000
MAX_CAMPAIGN_STEPS = 10_000_000_000


def _check_work(duration: float, merged: Mapping, axes: tuple[Axis, ...], cases: int) -> None:
    """Refuse a duration (at the fastest ``sim.rate`` of the spec) that could not finish."""
    rate = float(merged.get('sim.rate', SPEC_BY_NAME['sim.rate'].default))
    for axis in axes:
        if axis.name == 'sim.rate':
            values = axis.values if axis.kind == 'grid' else axis.args
            rate = max([rate] + [float(v) for v in values if isinstance(v, (int, float))])
    steps = duration * rate
    if steps > MAX_RIDE_STEPS:
        raise SpecError(f'duration = {duration!r}: at sim.rate {rate:g} Hz a ride is {steps:.3g} '
                        f'steps, allowed is at most {MAX_RIDE_STEPS:.0e} (duration <= '
                        f'{MAX_RIDE_STEPS / rate:g} s at this rate); a ride of a line lasts '
                        'minutes')
    if steps * cases > MAX_CAMPAIGN_STEPS:
        raise SpecError(f'{cases} cases of duration {duration:g} s at sim.rate {rate:g} Hz: '
                        f'{steps * cases:.3g} steps in all, allowed is at most '
                        f'{MAX_CAMPAIGN_STEPS:.0e}; shorten the rides or split the envelope '
                        'into several specs')


def _at_least(axes_doc: Mapping, samples: int) -> str:
    total = float(samples)
    for n, r in axes_doc.items():
        total *= _count(n, r)
    return f'{total:.3g}'


def _check_criteria_names(criteria: Mapping, axes: list[str], values: Mapping) -> None:
    """Refuse a criterion named like an axis or a figure column, before any ride.

    (The table's own columns, ``case_id``, ``error``, ``passed``, are refused by
    ``criteria.build``.)  The figures are the keys of a run's summary: those of a run of the
    base at t = 0 (the same keys as after its end; the probe ride checks them again).
    """
    figures: set[str] = set()
    try:
        from slide_sim.campaign.ride import flat_summary
        from slide_sim.core.params import Params
        from slide_sim.core.run import Run
        figures = set(flat_summary(Run(Params(values)).summary()))
    except (ValueError, ArithmeticError):  # a base the probe ride will refuse with the reason
        pass
    for name in criteria:
        if name in axes or name in figures:
            what = 'an axis' if name in axes else 'a figure of the summary'
            raise SpecError(f'criteria: the name {name!r} is {what} (a results column); name '
                            f'the criterion otherwise, e.g. {name}_ok')


def _load_callable(text: str):
    module, sep, attr = text.partition(':')
    if not sep or not module or not attr:
        raise SpecError(f'controller.callable = {text!r}: allowed is "module:function"')
    try:
        obj = importlib.import_module(module)
    except ImportError as exc:
        raise SpecError(f'controller.callable = {text!r}: cannot import {module!r} ({exc})'
                        ) from None
    for part in attr.split('.'):
        obj = getattr(obj, part, None)
        if obj is None:
            raise SpecError(f'controller.callable = {text!r}: {module!r} has no {attr!r}')
    if not callable(obj):
        raise SpecError(f'controller.callable = {text!r}: not callable')
    return obj


def _declared_controller(values: Mapping) -> tuple[str | None, dict]:
    """Return the line's declared controller (``module:callable`` or None) and settings."""
    from slide_sim.control import declared
    text = values.get(declared.PARAMETER, declared.NONE)
    try:
        path = declared.callable_path(text)
        if path is None:
            return None, {}
        load_controller(path)
        settings = declared.settings_of(values)
    except ParameterError as exc:
        raise SpecError(f'base with overrides: {exc}') from None
    return path, {k: check_value(CONTROLLER_PREFIX + k, v) for k, v in settings.items()}


def load_controller(text: str):
    """Import the controller factory ``module:function`` (or a class); raise SpecError."""
    return _load_callable(text)


def parse(doc: Any, path: str | None = None) -> CampaignSpec:
    """Check a spec mapping (as read from YAML) and return the :class:`CampaignSpec`."""
    from slide_sim.campaign import spec_criteria as crit
    if not isinstance(doc, Mapping):
        raise SpecError(f'the spec must be a YAML mapping with {", ".join(TOP_KEYS)}')
    unknown = [k for k in doc if k not in TOP_KEYS]
    if unknown:
        raise SpecError(f'unknown key(s) {", ".join(map(repr, unknown))}; allowed: '
                        + ', '.join(TOP_KEYS))
    folder = os.path.dirname(os.path.abspath(path)) if path else os.getcwd()
    base = doc.get('base')
    if not isinstance(base, str) or not base:
        raise SpecError('base: a shipped scenario name (slide_sim scenarios) or a params file')
    candidate = os.path.join(folder, base)
    try:
        base_path = candidate if os.path.isfile(candidate) else scenarios.resolve(base)
        base_values = load_params_file(base_path)
    except (FileNotFoundError, ParameterError) as exc:
        raise SpecError(f'base = {base!r}: {exc}') from None
    for name, value in base_values.items():
        check_value(name, value)
    overrides = doc.get('overrides') or {}
    if not isinstance(overrides, Mapping):
        raise SpecError(f'overrides = {overrides!r}: allowed is a mapping name: value')
    overrides = {k: check_value(k, v) for k, v in overrides.items()}
    if 'stop_at_position' in doc:
        # The run's stop rule of the same name (sim.stop_at_position), e.g. the end of a brake
        # zone: each ride ends after the step in which the trolley passes it.
        if 'sim.stop_at_position' in overrides:
            raise SpecError('stop_at_position and overrides.sim.stop_at_position: keep one')
        overrides['sim.stop_at_position'] = check_value('sim.stop_at_position',
                                                        doc['stop_at_position'])
    merged = {**base_values, **overrides}
    duration = doc.get('duration', merged.get('sim.duration', SPEC_BY_NAME['sim.duration']
                                              .default))
    duration = _number('duration', duration)
    if not 0.0 < duration <= 1e7:
        raise SpecError(f'duration = {duration!r}: allowed is a time in (0, 1e7] s')
    stop = doc.get('stop_on_arrival', merged.get('sim.stop_on_arrival', False))
    if not isinstance(stop, bool):
        raise SpecError(f'stop_on_arrival = {stop!r}: allowed is true or false')
    axes_doc = doc.get('axes') or {}
    if not isinstance(axes_doc, Mapping):
        raise SpecError('axes: a mapping parameter: rule')
    samples = doc.get('samples', 1)
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise SpecError(f'samples = {samples!r}: allowed is an integer >= 1')
    planned = samples
    for n, r in axes_doc.items():
        planned *= _count(n, r)
        if planned > MAX_CASES:
            raise SpecError(f'the axes (and samples) give {_at_least(axes_doc, samples)} cases: '
                            f'at most {MAX_CASES} in one spec (split the envelope into several '
                            'specs, or sample it with Monte Carlo axes)')
    axes = tuple(_axis(n, r) for n, r in axes_doc.items())
    _check_links(axes)
    clash = [a.name for a in axes if a.name in overrides]
    if clash:
        raise SpecError(f'{", ".join(clash)}: both an axis and an override; keep one')
    randoms = [a for a in axes if a.random]
    seed = doc.get('seed')
    if randoms and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise SpecError(f'seed = {seed!r}: Monte Carlo axes ({", ".join(a.name for a in randoms)})'
                        ' need an integer seed >= 0, so that the cases can be drawn again')
    if samples > 1 and not randoms:
        raise SpecError(f'samples = {samples}: only Monte Carlo axes can be sampled more '
                        'than once')
    ctl = doc.get('controller')
    ctl_name, settings = None, {}
    if ctl is not None:
        if not isinstance(ctl, Mapping) or 'callable' not in ctl or set(ctl) - {'callable',
                                                                                 'settings'}:
            raise SpecError('controller: allowed is {callable: "module:function", settings: '
                            '{...}}')
        ctl_name = ctl['callable']
        if not isinstance(ctl_name, str):
            raise SpecError(f'controller.callable = {ctl_name!r}: a "module:function" string')
        load_controller(ctl_name)
        settings = ctl.get('settings') or {}
        if not isinstance(settings, Mapping):
            raise SpecError('controller.settings: a mapping name: value')
        settings = {k: check_value(CONTROLLER_PREFIX + k, v) for k, v in settings.items()}
    elif any(a.name.startswith(CONTROLLER_PREFIX) for a in axes):
        raise SpecError('axes on controller.<setting> need a controller: section')
    else:  # the line's own controller (control.controller), as slide_sim simulate runs it
        ctl_name, settings = _declared_controller(merged)
    criteria = crit.parse(doc.get('criteria'), merged)
    _check_criteria_names(criteria, [a.name for a in axes], merged)
    report = doc.get('report') or {}
    if not isinstance(report, Mapping) or set(report) - {'x', 'series', 'map', 'figures'}:
        raise SpecError('report: allowed keys are x, series (axis names), map ([x, y]) and '
                        'figures (summary figures to plot)')
    figures = report.get('figures')
    if figures is not None and not (isinstance(figures, list) and figures
                                    and all(isinstance(f, str) for f in figures)):
        raise SpecError(f'report.figures = {figures!r}: a non-empty list of summary figures '
                        '(the columns of results.csv)')
    names = [a.name for a in axes]
    for key in ('x', 'series'):
        if key in report and report[key] not in names:
            raise SpecError(f'report.{key} = {report[key]!r}: one of the axes ({names})')
    if 'map' in report:
        m = report['map']
        if not (isinstance(m, list) and len(m) == 2 and all(v in names for v in m)
                and m[0] != m[1]):
            raise SpecError(f'report.map = {m!r}: two different axes out of {names}')
    wind_limit = _wind_limit(doc.get('wind_limit'), axes)
    _check_work(duration, merged, axes, planned)
    spec = CampaignSpec(
        name=str(doc.get('name') or (os.path.splitext(os.path.basename(path))[0] if path
                                     else 'campaign')),
        path=path, base=base_path, base_values=base_values, overrides=overrides,
        duration=duration, stop_on_arrival=stop, axes=axes, samples=samples,
        seed=seed, controller=ctl_name, controller_settings=settings, criteria=criteria,
        report=dict(report), description=str(doc.get('description') or ''), raw=dict(doc),
        wind_limit=wind_limit)
    if spec.n_cases > MAX_CASES:
        raise SpecError(f'{spec.n_cases} cases: at most {MAX_CASES} in one spec')
    return spec


def resolve(path: str) -> str:
    """Return ``path``, or the shipped campaign of that name (``paper_envelope``)."""
    if os.path.exists(path) or os.sep in path:
        return path
    try:
        folder = os.path.join(scenarios.config_dir(), 'campaigns')
    except FileNotFoundError:
        return path
    for name in (path, path + '.yaml'):
        if os.path.isfile(os.path.join(folder, name)):
            return os.path.join(folder, name)
    return path


def load(path: str) -> CampaignSpec:
    """Read and check a spec file (or a shipped campaign's name); raise SpecError."""
    path = resolve(path)
    try:
        if not os.path.exists(path):
            raise FileNotFoundError
        if os.path.isdir(path):
            raise IsADirectoryError
        # Read as a params file is read (numbers as numbers, keys once, no anchors), except
        # that an empty value is allowed (``overrides:`` with nothing under it).
        doc = _read_spec(path)
    except FileNotFoundError:
        raise SpecError(f'{path}: no such file') from None
    except IsADirectoryError:
        raise SpecError(f'{path}: a directory, not a spec file') from None
    except (UnicodeDecodeError, ParameterError) as exc:
        raise SpecError(f'{path}: not a readable YAML spec ({exc})') from None
    except OSError as exc:
        raise SpecError(f'{path}: cannot be read ({exc.strerror or exc})') from None
    return parse(doc, path)


def _read_spec(path: str) -> Any:
    try:
        with open_regular(path) as stream:
            raw = stream.read(4 << 20)
    except NotRegularFile as exc:
        raise SpecError(f'{path}: {exc.kind}, not a spec file') from None
    return parse_params_text(raw.decode('utf-8'), f'spec {path}', empty=True)
