"""A campaign's results as a table: the rows, the verdicts, the summary and the failures.

One row per case with the criteria's verdicts; the summary holds the pass rates and the worst
case of each criterion; the failing cases go to ``failures.csv``.

``results.parquet`` / ``results.csv``: one row per case, in case order: ``case_id``,
``case_index``, every varied parameter by its full dotted name, every summary figure by its
flat ``slide_sim simulate --json`` key, ``error`` (empty when the ride ran), one boolean column
per criterion, and ``passed`` (all criteria).  ``failures.csv``: every case that fails, with
the varied parameters, each failed criterion's value and excess, and the command that re-runs
it with a recording.
"""

import csv
import math

from slide_sim.campaign import spec_criteria as crit
from slide_sim.campaign.store import replace_atomically

FAILURES = 'failures.csv'


def table(spec, cases, rows):
    """Return the results table of ``cases`` (those finished) as a pandas DataFrame.

    ``rows`` is an iterable of journal rows (any order); rows of other specs are left out.
    Built column by column, so a million rows cost their values, not a million dicts.
    """
    import pandas as pd
    index_of = {c.case_id: c.index for c in cases}
    names = [a.name for a in spec.axes]
    rules = list(spec.criteria)
    rules_now = crit.from_payload(spec.criteria)
    figures: list[str] | None = None
    columns: dict[str, list] = {}
    for row in rows:
        index = index_of.get(row['case_id'])
        if index is None:
            continue
        if figures is None and row['summary']:
            figures = [f for f in row['summary'] if f not in rules]
            # Rows before the first one with figures (failed cases) get None for each.
            done = len(columns.get('case_id', []))
            for f in figures:
                columns[f] = [None] * done
        values = {'case_id': row['case_id'], 'case_index': index}
        values.update({n: row[n] for n in names})
        values.update({f: row['summary'].get(f) for f in figures or ()})
        values['error'] = row['error']
        # Judged here, from the summary, by the spec's criteria now: a resumed run whose
        # criteria changed judges every case by the same rules (the rides need not rerun).
        verdicts = {c.name: c.verdict(row['summary']) and not row['error'] for c in rules_now}
        values.update(verdicts)
        values['passed'] = all(verdicts.values()) and not row['error']
        for key, value in values.items():
            columns.setdefault(key, []).append(value)
    order = ['case_id', 'case_index', *names, *(figures or ()), 'error', *rules, 'passed']
    df = pd.DataFrame({k: columns.get(k, []) for k in order}, columns=order)
    for f in figures or ():  # a figure that is None in some rows (never arrived) is a float
        if df[f].dtype == object and _numeric(df[f]):
            df[f] = pd.to_numeric(df[f], errors='coerce').astype('float64')
    for r in [*rules, 'passed']:
        df[r] = df[r].astype(bool)
    return df.sort_values('case_index', kind='stable').reset_index(drop=True)


def _numeric(series) -> bool:
    """Whether an object column holds numbers and None only (not names like 'arrest')."""
    return all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))
               for v in series)


def _params_of(spec, row) -> dict:
    return {a.name: row[a.name] for a in spec.axes}


def _row_figures(row, rule) -> dict:
    v = row[rule.figure] if rule.figure in row else None
    if isinstance(v, float) and math.isnan(v):
        v = None
    return {rule.figure: v}


def summarise(spec, df, n_cases: int) -> dict:
    """Pass rate overall and per criterion, and the worst case of each failing criterion."""
    out = {'name': spec.name, 'spec': spec.path, 'base': spec.base, 'cases': n_cases,
           'finished': int(len(df)), 'errors': int((df['error'] != '').sum()) if len(df) else 0,
           'passed': int(df['passed'].sum()) if len(df) else 0}
    out['pass_rate'] = out['passed'] / len(df) if len(df) else None
    out['criteria'] = {}
    for rule in crit.from_payload(spec.criteria):
        failing = int((~df[rule.name]).sum()) if len(df) else 0
        entry = {'rule': rule.rule(), 'source': rule.source, 'if_missing': rule.if_missing,
                 'pass_rate': float(df[rule.name].mean()) if len(df) else None,
                 'failed': failing,
                 'verdict': 'all pass' if not failing else f'{failing} of {len(df)} fail',
                 'worst': None}
        if failing:
            # The worst of the failing cases: the furthest past the limit (errors first).
            fails = df[~df[rule.name]]
            excess = [math.inf if r['error'] else rule.excess(_row_figures(r, rule))
                      for _, r in fails.iterrows()]
            k = max(range(len(excess)), key=lambda i: (excess[i], -i))
            row = fails.iloc[k]
            value = _row_figures(row, rule)[rule.figure]
            entry['worst'] = {'case_id': row['case_id'], 'value': value, 'figure': rule.figure,
                              'excess': excess[k] if math.isfinite(excess[k]) else None,
                              'params': _params_of(spec, row)}
        out['criteria'][rule.name] = entry
    return out


def failures(spec, df) -> list[dict]:
    """Return one record per failing case: parameters, failed criteria, the rerun command."""
    rules = crit.from_payload(spec.criteria)
    spec_arg = spec.path or spec.name
    out = []
    for _, row in df[~df['passed']].iterrows():
        failed = []
        for rule in rules:
            if row[rule.name]:
                continue
            value = _row_figures(row, rule)[rule.figure]
            excess = math.inf if row['error'] else rule.excess(_row_figures(row, rule))
            failed.append({'criterion': rule.name, 'figure': rule.figure, 'value': value,
                           'excess': excess, 'rule': rule.rule()})
        out.append({'case_id': row['case_id'], 'params': _params_of(spec, row),
                    'error': row['error'], 'failed': failed, 'stop': _stop(row),
                    'rerun': f'slide_sim campaign {spec_arg} --rerun {row["case_id"]} '
                             f'--out {row["case_id"]}.mcap'})
    return out


# Where a rider stopped, by the first of these a case's row has (a stranded rider's own
# figures when the summary has them).
STOP_POSITION = ('stranded.position_m', 'rest_position_m', 'final_position_m')
STOP_TIME = ('stranded.time_s', 'rest_time_s')


def _first(row, names):
    for name in names:
        v = row[name] if name in row else None
        if v is not None and not (isinstance(v, float) and math.isnan(v)):
            return float(v)
    return None


def _stop(row) -> dict:
    """Return where and when a case's rider stopped: ``stopped_at_m``, ``stopped_time_s``."""
    return {'stopped_at_m': _first(row, STOP_POSITION), 'stopped_time_s': _first(row, STOP_TIME)}


def _fmt(value) -> str:
    if value is None:
        return 'not reached'
    if isinstance(value, float):
        return '' if math.isinf(value) else f'{value:.4g}'
    return str(value)


def percent(passed: int, total: int) -> str:
    """Return ``passed / total`` as measured: never 100 % beside a failure, nor 0 % beside a pass.

    One decimal, more where one would round a failure away (99.96 %, not 100.0 %).
    """
    if not total:
        return '-'
    rate = 100.0 * passed / total
    for digits in range(1, 6):
        text = f'{rate:.{digits}f}'
        if (passed == total) == (float(text) == 100.0) and (passed == 0) == (float(text) == 0.0):
            return f'{text} %'
    return f'{rate:g} %'


def _past(value, excess) -> str:
    """Say a failing figure and how far past its limit it is ('not reached' if missing)."""
    if value is None or excess is None or not math.isfinite(excess):
        return _fmt(value)
    return f'{_fmt(value)} (past the limit by {_fmt(excess)})'


def write_failures(spec, records, path: str) -> None:
    """Write ``failures.csv``: one row per failing case and failed criterion."""
    names = [a.name for a in spec.axes]

    def write(p):
        with open(p, 'w', encoding='utf-8', newline='') as stream:
            out = csv.writer(stream)
            out.writerow(['case_id', *names, 'criterion', 'figure', 'value', 'excess', 'rule',
                          'stopped_at_m', 'stopped_time_s', 'error', 'rerun'])
            for r in records:
                stop = r.get('stop') or {}
                for f in r['failed'] or [{}]:
                    out.writerow([r['case_id'], *(r['params'][n] for n in names),
                                  f.get('criterion', ''), f.get('figure', ''),
                                  _fmt(f.get('value')), _fmt(f.get('excess')), f.get('rule', ''),
                                  _fmt(stop.get('stopped_at_m')), _fmt(stop.get('stopped_time_s')),
                                  r['error'], r['rerun']])

    replace_atomically(path, write)


# --- plots ---------------------------------------------------------------------------------

def _value(value) -> str:
    """Return an axis value as a label: a number as %g, a choice as it is."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return f'{value:g}'
    return str(value)
