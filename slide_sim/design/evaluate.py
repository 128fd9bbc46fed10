"""A design's envelope: its cases, and what they say about it (objectives, constraints).

A design is a set of values of the spec's variables. Its cases are the envelope's cases with
those values on top (``varied`` holds both), each identified by the campaign's hash of its full
parameter set (:func:`slide_sim.campaign.cases.case_hash`): the same design met again, in a
later generation or a resumed run, is not ridden again.
"""

from dataclasses import dataclass
import math

import numpy as np

from slide_sim.campaign import spec_criteria as crit
from slide_sim.campaign.cases import Case, case_hash, case_params
from slide_sim.core.params import ParameterError

# What a design whose rides cannot be judged (a parameter refused, a ride that failed) scores
# on every objective: finite, so that the optimiser's sorting stays defined, and worse than any.
WORST = 1e30


@dataclass
class Verdict:
    """What the envelope says about one design."""

    values: dict              # variable -> value
    objectives: list          # in the spec's goal (for the report: as measured)
    constraints: dict         # constraint -> {failed, worst_excess}
    violation: list           # per constraint, for the optimiser: <= 0 passes every case
    feasible: bool
    error: str = ''

    def scores(self, spec) -> list:
        """Return the objectives as the optimiser minimises them (a max goal negated)."""
        out = []
        for o, v in zip(spec.objectives, self.objectives, strict=True):
            if v is None or not math.isfinite(v):
                out.append(WORST)
            else:
                out.append(-v if o.goal == 'max' else v)
        return out


def design_cases(spec, envelope_cases: list[Case], values: dict) -> tuple[list[Case], str]:
    """Return the cases of the design ``values`` (and '' ), or ([], why) if it cannot be built."""
    payload = spec.envelope.payload()
    out = []
    for case in envelope_cases:
        varied = {**values, **case.varied}
        try:
            params, settings = case_params(payload, varied)
        except ParameterError as exc:
            return [], str(exc)
        out.append(Case(case.index, case_hash(payload, params, settings), varied))
    return out, ''


def needed_figures(spec) -> set:
    """Return the figures the search keeps of each ride: the constraints' and objectives'."""
    keep = {r['figure'] for r in spec.constraints.values()}
    keep |= {o.target for o in spec.objectives if o.kind == 'figure'}
    return keep


def _scale(rule) -> float:
    limits = [abs(v) for v in (rule.max, rule.min) if v is not None and v != 0.0]
    return max(limits) if limits else 1.0


def judge(spec, values: dict, rows: list[dict], error: str = '') -> Verdict:
    """Judge one design from its rows (one per envelope case, a journal row each)."""
    rules = crit.from_payload(spec.constraints)
    n = max(1, spec.n_cases)
    if error:
        return Verdict(values, [None] * len(spec.objectives),
                       {r.name: {'failed': spec.n_cases, 'worst_excess': math.inf}
                        for r in rules}, [2.0] * len(rules), False, error)
    constraints, violation = {}, []
    for rule in rules:
        excess = [math.inf if row['error'] else rule.excess(row['summary']) for row in rows]
        failed = sum(1 for row, e in zip(rows, excess, strict=True)
                     if row['error'] or not rule.verdict(row['summary']))
        worst = max(excess) if excess else -math.inf
        constraints[rule.name] = {'failed': failed, 'worst_excess': worst}
        # The optimiser's measure: the share of cases that fail, the worst one's excess
        # (relative to the limit, squashed into [0, 1)) breaking ties; 0 where all pass.
        if failed:
            x = worst / _scale(rule) if math.isfinite(worst) else math.inf
            squash = 1.0 if not math.isfinite(x) else max(0.0, x) / (1.0 + max(0.0, x))
            violation.append((failed + squash) / n)
        else:
            violation.append(0.0)
    feasible = not any(violation)
    objectives = []
    for o in spec.objectives:
        if o.kind == 'variable':
            objectives.append(values[o.target])
        elif o.kind == 'margin':
            worst = constraints[o.target]['worst_excess']
            objectives.append(-worst if math.isfinite(worst) else None)
        else:
            xs = [row['summary'].get(o.target) for row in rows if not row['error']]
            xs = [float(x) for x in xs if isinstance(x, (int, float)) and not isinstance(x, bool)
                  and math.isfinite(x)]
            objectives.append(None if not xs else {'max': max, 'min': min,
                                                   'mean': np.mean}[o.fold](xs))
            if objectives[-1] is not None:
                objectives[-1] = float(objectives[-1])
    return Verdict(values, objectives, constraints, violation, feasible)
