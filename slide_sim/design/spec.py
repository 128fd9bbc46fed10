"""A design spec: the variables of a line to choose, the envelope it must pass, the objectives.

A spec is a YAML mapping (see ``config/designs/arrest.yaml`` and docs/design.md)::

    name: arrest
    base: zipline                    # a shipped scenario or a params file, as a campaign's
    overrides: {arrest.rated_entry_speed: 28.0}
    variables:                       # any float parameter: [low, high] or [low, high, step]
      arrest.engage_position: [470.0, 510.0, 0.5]
      arrest.peak_force: [300.0, 1500.0]
    envelope:                        # a campaign spec's duration, stop rules and axes
      duration: 120.0
      axes:
        body.mass: {values: [40.0, 80.0, 150.0]}
        resistance.wind_speed: {values: [0.0, 8.0]}
    constraints:                     # a campaign spec's criteria: every case must pass each
      rider_peak_acceleration: {}
      end_stop_impact: {}
    objectives:                      # each folded over the envelope, minimised unless goal: max
      peak_anchor_load: {figure: anchor_peak_force_n, fold: max}
      stroke_used: {figure: devices.arrest.max_stroke_m, fold: max}
      margin: {margin: rider_peak_acceleration, goal: max}   # the worst case's margin
      force: {variable: arrest.peak_force}                   # a variable itself (a cost)
    search: {population: 16, generations: 12, seed: 1}       # pymoo's NSGA-II
    choose: balanced                 # or an objective's name: the front's best at it

The envelope and the constraints are read by the campaign spec reader
(:func:`slide_sim.campaign.spec.parse`), so an envelope is written as a campaign is, and a
constraint is a campaign criterion (:mod:`slide_sim.campaign.spec_criteria`). Every mistake
raises :class:`SpecError` naming the key, the value and what is allowed.
"""

from dataclasses import dataclass, field
import hashlib
import json
import math
import os
from typing import Any, Mapping

from slide_sim.campaign import spec as campaign_spec
from slide_sim.campaign.errors import SpecError
from slide_sim.core import figures
from slide_sim.core.params import SPEC_BY_NAME, closest

TOP_KEYS = ('name', 'description', 'base', 'overrides', 'variables', 'envelope',
            'constraints', 'objectives', 'search', 'choose')
# What an envelope may hold: a campaign spec's keys that say which rides to run.
ENVELOPE_KEYS = ('duration', 'stop_on_arrival', 'stop_at_position', 'axes', 'samples', 'seed',
                 'controller')
OBJECTIVE_KINDS = ('figure', 'margin', 'variable')
FOLDS = ('max', 'min', 'mean')
GOALS = ('min', 'max')
SEARCH_KEYS = ('algorithm', 'population', 'generations', 'seed')
ALGORITHMS = ('nsga2',)
BALANCED = 'balanced'
# A search is designs x envelope cases rides: refused above this before anything runs.
MAX_RIDES = 5_000_000


@dataclass(frozen=True)
class Variable:
    """A design variable: a float parameter between ``low`` and ``high`` (on ``step``)."""

    name: str
    low: float
    high: float
    step: float | None = None

    def snap(self, value: float) -> float:
        """Return ``value`` in the bounds, on the variable's step from ``low`` where it has one."""
        value = min(max(float(value), self.low), self.high)
        if self.step is None:
            return value
        k = round((value - self.low) / self.step)
        # Rounded to 10 decimals: 1.0 + 7 * 0.1 is 1.7000000000000002, and the design's
        # values are written into design.yaml as a designer would write them.
        return min(round(self.low + k * self.step, 10), self.high)


@dataclass(frozen=True)
class Objective:
    """An objective: a figure folded over the envelope, a constraint's margin, or a variable."""

    name: str
    kind: str            # one of OBJECTIVE_KINDS
    target: str          # the figure, the constraint or the variable
    fold: str = 'max'    # figures: over the envelope's cases
    goal: str = 'min'

    def describe(self) -> str:
        """Say in words what is optimised: ``the max over the envelope of X, minimised``."""
        what = {'figure': f'the {self.fold} over the envelope of {self.target}',
                'margin': f'the worst margin over the envelope of {self.target}',
                'variable': f'the variable {self.target}'}[self.kind]
        return f'{what}, {"minimised" if self.goal == "min" else "maximised"}'

    def label(self) -> str:
        """Return an axis label: the name, the unit, and what is folded over the envelope."""
        from slide_sim.core.params import SPEC_BY_NAME
        if self.kind == 'variable':
            unit = SPEC_BY_NAME[self.target].unit
        else:
            figure_name = self.target if self.kind == 'figure' else None
            row = figures.figure_of(figure_name) if figure_name else None
            unit = row.unit if row is not None else ''
        fold = {'figure': f'{self.fold} over the envelope', 'margin': 'worst margin',
                'variable': 'the variable'}[self.kind]
        return f'{self.name}' + (f' ({unit})' if unit and unit != '1' else '') + f': {fold}'


@dataclass
class DesignSpec:
    """A parsed, checked design spec; see the module docstring."""

    name: str
    path: str | None
    envelope: campaign_spec.CampaignSpec    # the envelope as a campaign of the base line
    variables: tuple[Variable, ...]
    objectives: tuple[Objective, ...]
    population: int
    generations: int
    seed: int
    choose: str
    description: str = ''
    raw: dict = field(default_factory=dict)

    @property
    def n_cases(self) -> int:
        return self.envelope.n_cases

    @property
    def constraints(self) -> dict:
        return self.envelope.criteria

    def digest(self) -> str:
        """Return a hash of what the search depends on: a folder holds one spec's search."""
        doc = {k: v for k, v in self.raw.items() if k not in ('name', 'description')}
        text = json.dumps(doc, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _number(where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SpecError(f'{where} = {value!r}: allowed is a finite number')
    return float(value)


def _variable(name: Any, rule: Any, axes: set, overrides: Mapping) -> Variable:
    if not isinstance(name, str) or name not in SPEC_BY_NAME:
        raise SpecError(f'variables: unknown parameter {name!r}'
                        f'{closest(name) if isinstance(name, str) else ""}; allowed: a float '
                        'parameter by its full dotted name, as in the params files')
    where = f'variables.{name}'
    if SPEC_BY_NAME[name].kind is not float:
        raise SpecError(f'{where}: a {SPEC_BY_NAME[name].kind.__name__} parameter; allowed are '
                        'float parameters (a length, a force, a position ...)')
    if name in axes:
        raise SpecError(f'{where}: also an axis of the envelope; keep one')
    if name in overrides:
        raise SpecError(f'{where}: also in overrides; keep one')
    if not isinstance(rule, list) or len(rule) not in (2, 3):
        raise SpecError(f'{where} = {rule!r}: allowed is [low, high] or [low, high, step]')
    low, high = _number(where, rule[0]), _number(where, rule[1])
    if not low < high:
        raise SpecError(f'{where} = {rule!r}: allowed is low < high')
    step = None
    if len(rule) == 3:
        step = _number(where, rule[2])
        if not 0.0 < step <= high - low:
            raise SpecError(f'{where} = {rule!r}: allowed is a step in (0, high - low]')
    for bound in (low, high):
        try:
            campaign_spec.check_value(name, bound)
        except SpecError as exc:
            raise SpecError(f'{where} = {rule!r}: {exc}') from None
    return Variable(name, low, high, step)


def _objective(name: Any, rule: Any, variables: Mapping, constraints: Mapping) -> Objective:
    if not isinstance(name, str) or not name.isidentifier():
        raise SpecError(f'objectives: the name {name!r} must be an identifier (letters, digits, '
                        '_): it names a column of pareto.csv')
    where = f'objectives.{name}'
    if not isinstance(rule, Mapping):
        raise SpecError(f'{where} = {rule!r}: allowed is a mapping with one of '
                        + ', '.join(OBJECTIVE_KINDS))
    kinds = [k for k in OBJECTIVE_KINDS if k in rule]
    unknown = [k for k in rule if k not in (*OBJECTIVE_KINDS, 'fold', 'goal')]
    if unknown:
        raise SpecError(f'{where}: unknown key(s) {unknown}; allowed: '
                        + ', '.join((*OBJECTIVE_KINDS, 'fold', 'goal')))
    if len(kinds) != 1:
        raise SpecError(f'{where}: needs exactly one of {", ".join(OBJECTIVE_KINDS)} (a figure '
                        "folded over the envelope, a constraint's worst margin, or a variable)")
    kind = kinds[0]
    target = rule[kind]
    goal = rule.get('goal', 'max' if kind == 'margin' else 'min')
    if goal not in GOALS:
        raise SpecError(f'{where}.goal = {goal!r}: allowed is min or max')
    fold = rule.get('fold', 'max')
    if kind != 'figure' and 'fold' in rule:
        raise SpecError(f'{where}.fold: only a figure is folded over the envelope')
    if fold not in FOLDS:
        raise SpecError(f'{where}.fold = {fold!r}: allowed is ' + ', '.join(FOLDS))
    if kind == 'figure':
        if not isinstance(target, str) or figures.figure_of(target) is None:
            raise SpecError(f'{where}.figure = {target!r}: not a figure of the figure table '
                            '(slide_sim.core.figures); allowed: a flat summary key such as '
                            'anchor_peak_force_n or devices.arrest.max_stroke_m')
    elif kind == 'margin':
        if target not in constraints:
            raise SpecError(f'{where}.margin = {target!r}: not a constraint of this spec; '
                            'allowed: ' + ', '.join(constraints))
        if constraints[target].get('absent'):
            raise SpecError(f'{where}.margin = {target!r}: an absent-figure rule has no '
                            'margin; allowed: a constraint with a max or a min')
    elif target not in variables:
        raise SpecError(f'{where}.variable = {target!r}: not a variable of this spec; '
                        'allowed: ' + ', '.join(variables))
    return Objective(name, kind, target, fold, goal)


def _search(doc: Any) -> tuple[int, int, int]:
    doc = {} if doc is None else doc
    if not isinstance(doc, Mapping) or set(doc) - set(SEARCH_KEYS):
        raise SpecError(f'search = {doc!r}: allowed keys are ' + ', '.join(SEARCH_KEYS))
    algorithm = doc.get('algorithm', 'nsga2')
    if algorithm not in ALGORITHMS:
        raise SpecError(f"search.algorithm = {algorithm!r}: allowed is nsga2 (pymoo's NSGA-II)")
    out = []
    for key, default, least in (('population', 16, 4), ('generations', 10, 1), ('seed', 1, 0)):
        value = doc.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise SpecError(f'search.{key} = {value!r}: allowed is an integer >= {least}')
        out.append(value)
    return tuple(out)


def parse(doc: Any, path: str | None = None) -> DesignSpec:
    """Check a design spec mapping (as read from YAML) and return the :class:`DesignSpec`."""
    if not isinstance(doc, Mapping):
        raise SpecError('the design spec must be a YAML mapping with ' + ', '.join(TOP_KEYS))
    unknown = [k for k in doc if k not in TOP_KEYS]
    if unknown:
        raise SpecError(f'unknown key(s) {", ".join(map(repr, unknown))}; allowed: '
                        + ', '.join(TOP_KEYS))
    envelope = doc.get('envelope')
    if not isinstance(envelope, Mapping) or not envelope.get('axes'):
        raise SpecError("envelope: a mapping with axes (a campaign spec's axes: the riders and "
                        'the weather every design must pass) and optionally '
                        + ', '.join(k for k in ENVELOPE_KEYS if k != 'axes'))
    extra = [k for k in envelope if k not in ENVELOPE_KEYS]
    if extra:
        raise SpecError(f'envelope: unknown key(s) {extra}; allowed: ' + ', '.join(ENVELOPE_KEYS))
    constraints = doc.get('constraints')
    if not isinstance(constraints, Mapping) or not constraints:
        raise SpecError('constraints: a mapping name: rule of campaign criteria (see '
                        'slide_sim.campaign.spec_criteria) that every case must pass')
    camp = {'name': str(doc.get('name') or 'design'), 'base': doc.get('base'),
            'overrides': doc.get('overrides') or {}, **envelope, 'criteria': constraints}
    try:
        envelope_spec = campaign_spec.parse(camp, path)
    except SpecError as exc:
        raise SpecError(_in_design_terms(str(exc))) from None
    variables_doc = doc.get('variables')
    if not isinstance(variables_doc, Mapping) or not variables_doc:
        raise SpecError('variables: a mapping parameter: [low, high] (or [low, high, step]) of '
                        'the float parameters to choose')
    axes = {a.name for a in envelope_spec.axes}
    variables = tuple(_variable(n, r, axes, envelope_spec.overrides)
                      for n, r in variables_doc.items())
    by_var = {v.name: v for v in variables}
    objectives_doc = doc.get('objectives')
    if not isinstance(objectives_doc, Mapping) or not objectives_doc:
        raise SpecError('objectives: a mapping name: {figure: <summary figure>, fold: max|min|'
                        'mean} (or {margin: <constraint>} or {variable: <variable>}), one or more')
    objectives = tuple(_objective(n, r, by_var, envelope_spec.criteria)
                       for n, r in objectives_doc.items())
    population, generations, seed = _search(doc.get('search'))
    rides = population * generations * envelope_spec.n_cases
    if rides > MAX_RIDES:
        raise SpecError(f'search: {population} designs x {generations} generations x '
                        f'{envelope_spec.n_cases} cases = {rides} rides; allowed is at most '
                        f'{MAX_RIDES}: a smaller population, fewer generations or a coarser '
                        'envelope')
    choose = doc.get('choose', BALANCED)
    names = [o.name for o in objectives]
    if choose != BALANCED and choose not in names:
        raise SpecError(f"choose = {choose!r}: allowed is {BALANCED} (the front's design "
                        'nearest the ideal point, each objective scaled over the front) or an '
                        "objective's name (" + ', '.join(names) + ')')
    return DesignSpec(
        name=str(doc.get('name') or (os.path.splitext(os.path.basename(path))[0] if path
                                     else 'design')),
        path=path, envelope=envelope_spec, variables=variables, objectives=objectives,
        population=population, generations=generations, seed=seed, choose=choose,
        description=str(doc.get('description') or ''), raw=dict(doc))


def _in_design_terms(text: str) -> str:
    """Name a campaign reader's complaint by the design spec's keys."""
    for old, new in (('criteria.', 'constraints.'), ('criteria:', 'constraints:'),
                     ('axes.', 'envelope.axes.'), ('axes:', 'envelope.axes:'),
                     ('duration =', 'envelope.duration ='), ('samples =', 'envelope.samples ='),
                     ('seed =', 'envelope.seed =')):
        if text.startswith(old):
            return new + text[len(old):]
    return text


def resolve(path: str) -> str:
    """Return ``path``, or the shipped design spec of that name (``arrest``)."""
    if os.path.exists(path) or os.sep in path:
        return path
    from slide_sim.core import scenarios
    try:
        folder = os.path.join(scenarios.config_dir(), 'designs')
    except FileNotFoundError:
        return path
    for name in (path, path + '.yaml'):
        if os.path.isfile(os.path.join(folder, name)):
            return os.path.join(folder, name)
    return path


def load(path: str) -> DesignSpec:
    """Read and check a design spec file (or a shipped one's name); raise SpecError."""
    from slide_sim.core.params import ParameterError
    path = resolve(path)
    if not os.path.exists(path):
        raise SpecError(f'{path}: no such file')
    if os.path.isdir(path):
        raise SpecError(f'{path}: a directory, not a design spec file')
    try:
        doc = campaign_spec._read_spec(path)
    except (UnicodeDecodeError, ParameterError) as exc:
        raise SpecError(f'{path}: not a readable YAML spec ({exc})') from None
    except OSError as exc:
        raise SpecError(f'{path}: cannot be read ({exc.strerror or exc})') from None
    return parse(doc, path)
