"""Named pass/fail rules over a ride's summary figures, with documented defaults.

A criterion names a summary figure (any key of ``Simulator.summary()``, the keys of
``slide_sim simulate --json``) and bounds it: ``max`` (pass when figure <= max) and/or ``min``
(pass when figure >= min).  ``if_missing`` says what a missing figure means (``None``, for
example ``arrival_speed_kmh`` of a rider who never arrives): ``pass`` or ``fail``.  The figure
must exist: a campaign checks every criterion against the keys a probe run of its base scenario
returns, before any case runs, so a criterion on a figure that is not there is refused.

In a spec::

    criteria:
      arrival_speed: {}                       # a default, as documented below
      rider_deceleration: {max: 0.5}          # a default with its limit changed
      anchor_force: {breaking_load_n: 100000.0, safety_factor: 5.0}
      my_rule: {figure: max_sag_m, max: 80.0, if_missing: fail}

Omitting ``criteria`` applies the defaults that need no data of yours (all but anchor_force).

============================  ====================  ======  =================================
default                       figure                limit   source of the number
============================  ====================  ======  =================================
reaches_platform              arrival_time_s        exists  a rider who stops short rolls back
                                                            and must be retrieved from the line
arrival_speed                 arrival_speed_kmh     <= 24   the typical upper arrival speed of
                                                            active (staff- or rider-operated)
                                                            brake systems, ACCT TIRE committee
                                                            advisory for zip line brake systems
arrival_speed_unbraked        arrival_speed_kmh     <= 10   ACCT / ASTM F2959: above 10 km/h
                                                            (6 mph) a line needs a brake
                                                            system with an emergency arrest
                                                            device (EAD); ACCT TIRE advisory
rider_deceleration            max_decel_g           <= 0.6  this project's closed-loop
                                                            acceptance figure (test/
                                                            test_closed_loop.py); an industry
                                                            rule of thumb, not traced here to
                                                            a standard's clause
energy_balance                energy_drift_rel      <= 1e-6 numerical validity: at the shipped
                                                            tolerances the drift is ~1e-9
                                                            (bench/RESULTS.md); a case above
                                                            1e-6 is not to be trusted
anchor_force                  max_tension_n         <= MBL  breaking_load_n (the rope's
                                                    / SF    minimum breaking load) and
                                                            safety_factor (your standard's):
                                                            no default, both must be given
============================  ====================  ======  =================================

For a rider who never arrives (``if_missing``) the arrival speed defaults pass (no arrival,
no impact at the platform) and ``reaches_platform`` fails: the two together bound the
envelope from both sides.
"""

from dataclasses import dataclass
import math
from typing import Any, Mapping

ACCT_ADVISORY = ('ACCT TIRE committee advisory for zip line brake systems, '
                 'https://acctinfo.org/news/technical-information-research-and-education-'
                 'tire-committee-advisory-for-zip-line-brake-systems')

DEFAULTS: dict[str, dict] = {
    'reaches_platform': {'figure': 'arrival_time_s', 'min': 0.0, 'if_missing': 'fail',
                         'source': 'a rider who stops short of the platform rolls back and '
                                   'must be retrieved from the line (why operators weigh '
                                   'riders in, issue 14)'},
    'arrival_speed': {'figure': 'arrival_speed_kmh', 'max': 24.0, 'if_missing': 'pass',
                      'source': 'typical upper arrival speed of active brake systems, '
                                + ACCT_ADVISORY},
    'arrival_speed_unbraked': {'figure': 'arrival_speed_kmh', 'max': 10.0,
                               'if_missing': 'pass',
                               'source': 'above 10 km/h a line needs a brake system and an '
                                         'EAD (ACCT, ASTM F2959); ' + ACCT_ADVISORY},
    'rider_deceleration': {'figure': 'max_decel_g', 'max': 0.6, 'if_missing': 'fail',
                           'source': "this project's closed-loop acceptance figure "
                                     '(test/test_closed_loop.py), an industry rule of thumb'},
    'energy_balance': {'figure': 'energy_drift_rel', 'max': 1e-6, 'if_missing': 'fail',
                       'source': 'numerical validity; the drift is ~1e-9 at the shipped '
                                 'tolerances'},
    'anchor_force': {'figure': 'max_tension_n', 'if_missing': 'fail',
                     'source': "breaking_load_n / safety_factor, the rope's and the "
                               "standard's figures (no default)"},
}
NEEDS_DATA = ('anchor_force',)
KEYS = ('figure', 'max', 'min', 'if_missing', 'source', 'breaking_load_n', 'safety_factor')


class CriterionError(ValueError):
    """A criterion that cannot be judged; the message names it."""


@dataclass(frozen=True)
class Criterion:
    """One named rule; see the module docstring."""

    name: str
    figure: str
    max: float | None = None
    min: float | None = None
    if_missing: str = 'fail'
    source: str = ''

    def value(self, summary: Mapping[str, Any]) -> float | None:
        v = summary.get(self.figure)
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return None
        return float(v)

    def verdict(self, summary: Mapping[str, Any]) -> bool:
        """Whether ``summary`` passes this rule."""
        v = self.value(summary)
        if v is None:
            return self.if_missing == 'pass'
        return ((self.max is None or v <= self.max) and (self.min is None or v >= self.min))

    def excess(self, summary: Mapping[str, Any]) -> float:
        """How far past its limit(s) the figure is (> 0 fails); a missing one is +-inf.

        A missing figure that fails (``if_missing: fail``) is the worst case, +inf; one that
        passes is the best, -inf.
        """
        v = self.value(summary)
        if v is None:
            return math.inf if self.if_missing == 'fail' else -math.inf
        over = []
        if self.max is not None:
            over.append(v - self.max)
        if self.min is not None:
            over.append(self.min - v)
        return max(over)

    def rule(self) -> str:
        parts = []
        if self.min is not None:
            parts.append(f'{self.min:g} <=')
        parts.append(self.figure)
        if self.max is not None:
            parts.append(f'<= {self.max:g}')
        return ' '.join(parts)

    def as_dict(self) -> dict:
        return {'figure': self.figure, 'max': self.max, 'min': self.min,
                'if_missing': self.if_missing, 'source': self.source}


def _finite(name: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise CriterionError(f'criteria.{name}.{key} = {value!r}: allowed is a finite number')
    return float(value)


def build(name: str, rule: Mapping[str, Any] | None) -> Criterion:
    """Build the criterion ``name`` from a spec rule (a default's name takes its defaults)."""
    if not isinstance(name, str) or not name.isidentifier():
        raise CriterionError(f'criteria: the name {name!r} must be an identifier '
                             '(letters, digits, _), since it names a results column')
    rule = dict(rule or {})
    unknown = [k for k in rule if k not in KEYS]
    if unknown:
        raise CriterionError(f'criteria.{name}: unknown key(s) {unknown}; allowed: '
                             + ', '.join(KEYS))
    merged = {**DEFAULTS.get(name, {}), **rule}
    if 'figure' not in merged:
        raise CriterionError(f'criteria.{name}: not a default criterion ('
                             + ', '.join(DEFAULTS) + '), so it needs figure: <summary key>')
    if not isinstance(merged['figure'], str):
        raise CriterionError(f'criteria.{name}.figure = {merged["figure"]!r}: a summary key')
    lo = _finite(name, 'min', merged['min']) if merged.get('min') is not None else None
    hi = _finite(name, 'max', merged['max']) if merged.get('max') is not None else None
    if 'breaking_load_n' in merged or 'safety_factor' in merged or name in NEEDS_DATA:
        if 'breaking_load_n' not in merged or 'safety_factor' not in merged:
            raise CriterionError(f"criteria.{name}: needs breaking_load_n (the rope's minimum "
                                 'breaking load, N) and safety_factor; there is no default')
        mbl = _finite(name, 'breaking_load_n', merged['breaking_load_n'])
        sf = _finite(name, 'safety_factor', merged['safety_factor'])
        if not (mbl > 0.0 and sf >= 1.0):
            raise CriterionError(f'criteria.{name}: breaking_load_n > 0 and safety_factor >= 1 '
                                 f'needed (got {mbl!r}, {sf!r})')
        hi = mbl / sf
    if lo is None and hi is None:
        raise CriterionError(f'criteria.{name}: needs max and/or min')
    if lo is not None and hi is not None and lo > hi:
        raise CriterionError(f'criteria.{name}: min {lo!r} > max {hi!r} can never pass')
    missing = merged.get('if_missing', 'fail')
    if missing not in ('pass', 'fail'):
        raise CriterionError(f'criteria.{name}.if_missing = {missing!r}: pass or fail')
    return Criterion(name, merged['figure'], hi, lo, missing, str(merged.get('source', '')))


def parse(doc: Any) -> dict[str, dict]:
    """Check the ``criteria:`` section; return name -> plain rule dict (picklable)."""
    from slide_sim.campaign.spec import SpecError
    if doc is None:
        doc = {name: {} for name in DEFAULTS if name not in NEEDS_DATA}
    if not isinstance(doc, Mapping):
        raise SpecError('criteria: a mapping name: rule (see slide_sim.campaign.criteria)')
    out = {}
    for name, rule in doc.items():
        if rule is not None and not isinstance(rule, Mapping):
            raise SpecError(f'criteria.{name} = {rule!r}: a mapping (figure, max, min, ...)')
        try:
            out[name] = build(name, rule).as_dict()
        except CriterionError as exc:
            raise SpecError(str(exc)) from None
    return out


def from_payload(rules: Mapping[str, Mapping]) -> list[Criterion]:
    return [Criterion(name, r['figure'], r['max'], r['min'], r['if_missing'], r['source'])
            for name, r in rules.items()]


def check_figures(rules: Mapping[str, Mapping], figures) -> None:
    """Refuse a criterion whose figure is not among ``figures`` (a probe run's summary keys)."""
    from slide_sim.campaign.spec import SpecError
    known = sorted(figures)
    for name, r in rules.items():
        if r['figure'] not in figures:
            raise SpecError(f'criteria.{name}: figure {r["figure"]!r} does not exist in this '
                            f'ride\'s summary; the figures are: {", ".join(known)}')
