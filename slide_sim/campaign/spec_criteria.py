"""The ``criteria:`` section of a campaign spec, over the core's one set of criteria.

The criteria themselves, their figures, defaults and sources live in
:mod:`slide_sim.core.criteria` (the run summary, the node's final status and campaigns judge
the same rules).  A spec::

    criteria:
      stays_on_line: {}                       # a library criterion, as documented there
      rider_deceleration: {max: 0.5}          # a library criterion with its limit changed
      anchor_force: {breaking_load_n: 100000.0, safety_factor: 5.0}
      my_rule: {figure: max_sag_m, max: 80.0, if_missing: fail}
      no_passing: {figure: passed_support.time_s, absent: true}
      line_criteria: {}                       # the line's own set, as the summary judges it

Omitting ``criteria`` (or ``line_criteria: {}``) judges the line's own set
(``core.criteria.line_criteria`` of the base scenario with its overrides: its devices, its
landing zone); a criterion named before or after it in the spec keeps its own definition.
A criterion's limits are those of the base scenario; an axis over a ``criteria.*`` parameter
does not move them.  The figures
are checked against a probe run of the base scenario, so a criterion on a figure that does not
exist is refused before any case runs.
"""

import math
from typing import Any, Mapping

from slide_sim.campaign.errors import SpecError
from slide_sim.core import criteria as core
from slide_sim.core.criteria import Criterion
from slide_sim.core.params import ParameterError, Params

KEYS = ('figure', 'max', 'min', 'if_missing', 'absent', 'source', 'breaking_load_n',
        'safety_factor')
# Names a criterion cannot take: they are columns of the results table already.
RESERVED = ('case_id', 'case_index', 'error', 'passed')
# The key that stands for the line's own criteria (core.criteria.line_criteria).
LINE = 'line_criteria'
# anchor_force: a check of the peak tension against the rope's breaking load over a safety
# factor, both given in the spec (cable_safety_factor uses the line's own parameters).
ANCHOR_FORCE = 'anchor_force'


def _finite(name: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise SpecError(f'criteria.{name}.{key} = {value!r}: allowed is a finite number')
    return float(value)


def build(name: str, rule: Mapping[str, Any] | None, params: Mapping[str, Any]) -> Criterion:
    """Build the criterion ``name`` of a spec (a library name takes its definition first)."""
    if not isinstance(name, str) or not name.isidentifier():
        raise SpecError(f'criteria: the name {name!r} must be an identifier '
                        '(letters, digits, _), since it names a results column')
    if name in RESERVED:
        raise SpecError(f'criteria: the name {name!r} is a column of the results table '
                        f'already ({", ".join(RESERVED)}); choose another')
    rule = dict(rule or {})
    unknown = [k for k in rule if k not in KEYS]
    if unknown:
        raise SpecError(f'criteria.{name}: unknown key(s) {unknown}; allowed: '
                        + ', '.join(KEYS))
    base = core.LIBRARY[name](params).as_dict() if name in core.LIBRARY else {}
    if name == ANCHOR_FORCE:
        base = {'figure': 'max_tension_n', 'if_missing': 'fail',
                'source': "breaking_load_n / safety_factor: the rope's and the standard's "
                          'figures (no default)'}
    if 'min' in rule or 'max' in rule or 'absent' in rule:
        # A changed limit replaces the library's rule kind, not only its number.
        base = {k: v for k, v in base.items() if k not in ('min', 'max', 'absent')}
    merged = {**base, **rule}
    if 'figure' not in merged:
        raise SpecError(f'criteria.{name}: not a library criterion ('
                        + ', '.join(sorted(core.LIBRARY)) + f', {ANCHOR_FORCE}), so it needs '
                        'figure: <summary key>')
    if not isinstance(merged['figure'], str):
        raise SpecError(f'criteria.{name}.figure = {merged["figure"]!r}: a summary key')
    lo = _finite(name, 'min', merged['min']) if merged.get('min') is not None else None
    hi = _finite(name, 'max', merged['max']) if merged.get('max') is not None else None
    absent = merged.get('absent', False)
    if not isinstance(absent, bool):
        raise SpecError(f'criteria.{name}.absent = {absent!r}: true or false')
    if 'breaking_load_n' in merged or 'safety_factor' in merged or name == ANCHOR_FORCE:
        if 'breaking_load_n' not in merged or 'safety_factor' not in merged:
            raise SpecError(f"criteria.{name}: needs breaking_load_n (the rope's minimum "
                            'breaking load, N) and safety_factor; there is no default')
        mbl = _finite(name, 'breaking_load_n', merged['breaking_load_n'])
        sf = _finite(name, 'safety_factor', merged['safety_factor'])
        if not (mbl > 0.0 and sf >= 1.0):
            raise SpecError(f'criteria.{name}: breaking_load_n > 0 and safety_factor >= 1 '
                            f'needed (got {mbl!r}, {sf!r})')
        hi = mbl / sf
    if absent and (lo is not None or hi is not None):
        raise SpecError(f'criteria.{name}: absent: true takes no min or max')
    if not absent and lo is None and hi is None:
        raise SpecError(f'criteria.{name}: needs max and/or min (or absent: true)')
    if lo is not None and hi is not None and lo > hi:
        raise SpecError(f'criteria.{name}: min {lo!r} > max {hi!r} can never pass')
    missing = merged.get('if_missing', 'fail')
    if missing not in ('pass', 'fail'):
        raise SpecError(f'criteria.{name}.if_missing = {missing!r}: pass or fail')
    return Criterion(name, merged['figure'], hi, lo, missing, absent,
                     str(merged.get('source', '')))


def parse(doc: Any, values: Mapping[str, Any]) -> dict[str, dict]:
    """Check the ``criteria:`` section; return name -> plain rule dict (picklable).

    ``values`` are the base scenario's parameters with the overrides: the line whose own
    criteria apply when the section is omitted, and whose parameters set the limits.
    """
    try:
        params = Params(values)
    except ParameterError as exc:
        raise SpecError(f'base with overrides: {exc}') from None
    if doc is None:
        doc = {LINE: {}}
    if not isinstance(doc, Mapping):
        raise SpecError('criteria: a mapping name: rule (see slide_sim.campaign.spec_criteria)')
    out = {}
    for name, rule in doc.items():
        if rule is not None and not isinstance(rule, Mapping):
            raise SpecError(f'criteria.{name} = {rule!r}: a mapping (figure, max, min, ...)')
        if name == LINE:
            if rule:
                raise SpecError(f"criteria.{LINE} takes no keys (it stands for the line's own "
                                'criteria); change one of them by its name instead')
            for c in core.line_criteria(params):
                out.setdefault(c.name, c.as_dict())
            continue
        out[name] = build(name, rule, params).as_dict()
    return out


def from_payload(rules: Mapping[str, Mapping]) -> list[Criterion]:
    return [Criterion.from_dict(name, r) for name, r in rules.items()]


def check_figures(rules: Mapping[str, Mapping], figures) -> None:
    """Refuse a criterion on a figure not among ``figures`` (a probe run's summary keys).

    A criterion may not take the name of a figure either: its verdict and the figure would
    be two columns of one name in the results table.
    """
    known = sorted(figures)
    for name, r in rules.items():
        if name in figures:
            raise SpecError(f'criteria: the name {name!r} is a figure of the summary (a results '
                            'column); choose another name')
        if r['figure'] not in figures:
            raise SpecError(f'criteria.{name}: figure {r["figure"]!r} does not exist in this '
                            f'ride\'s summary; the figures are: {", ".join(known)}')
