"""The outputs of a campaign: the results table, the summary, the envelope plots, the report.

``results.parquet`` / ``results.csv``: one row per case, in case order: ``case_id``,
``case_index``, every varied parameter by its full dotted name, every summary figure by its
``slide_sim simulate --json`` key, ``error`` (empty when the ride ran), one boolean column per
criterion, and ``passed`` (all criteria).  ``summary.json``: pass rates and the worst case per
criterion.  ``envelope.png``: arrival speed against the x axis (default ``body.mass``), one line
per series value (default ``resistance.wind_speed``), the worst over the other axes, with the
criteria limits on that figure drawn.  ``pass_map.png``: the share of cases passing every
criterion over two axes.  ``report.html``: all of it in one self-contained page.
"""

import base64
import html
import json
import math
import os

from slide_sim.campaign import criteria as crit
from slide_sim.campaign.store import replace_atomically

ENVELOPE_FIGURE = 'arrival_speed_kmh'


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
            figures = list(row['summary'])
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
        if df[f].dtype == object:
            df[f] = pd.to_numeric(df[f], errors='coerce').astype('float64')
    for r in [*rules, 'passed']:
        df[r] = df[r].astype(bool)
    return df.sort_values('case_index', kind='stable').reset_index(drop=True)


def _params_of(spec, row) -> dict:
    return {a.name: row[a.name] for a in spec.axes}


def summarise(spec, df, n_cases: int) -> dict:
    """Pass rate overall and per criterion, and the worst case of each criterion."""
    out = {'name': spec.name, 'spec': spec.path, 'base': spec.base, 'cases': n_cases,
           'finished': int(len(df)), 'errors': int((df['error'] != '').sum()) if len(df) else 0,
           'passed': int(df['passed'].sum()) if len(df) else 0}
    out['pass_rate'] = out['passed'] / len(df) if len(df) else None
    rules = {c.name: c for c in crit.from_payload(spec.criteria)}
    out['criteria'] = {}
    for name, rule in rules.items():
        entry = {'rule': rule.rule(), 'source': rule.source, 'if_missing': rule.if_missing,
                 'pass_rate': float(df[name].mean()) if len(df) else None, 'worst': None}
        if len(df):
            values = df[rule.figure].to_numpy(dtype=float)
            excess = [rule.excess({rule.figure: None if math.isnan(v) else v}) for v in values]
            i = max(range(len(excess)), key=lambda k: (excess[k], -k))
            row = df.iloc[i]
            v = values[i]
            entry['worst'] = {'case_id': row['case_id'], 'value': None if math.isnan(v) else v,
                              'passed': bool(row[name]), 'params': _params_of(spec, row)}
        out['criteria'][name] = entry
    return out


def _axis_choice(spec):
    names = [a.name for a in spec.axes]
    grid = [a.name for a in spec.grid_axes]
    x = spec.report.get('x') or ('body.mass' if 'body.mass' in names else
                                 (names[0] if names else None))
    series = spec.report.get('series')
    if series is None:
        rest = [n for n in grid if n != x]
        series = 'resistance.wind_speed' if 'resistance.wind_speed' in rest else (
            rest[0] if rest else None)
    m = spec.report.get('map') or ([x, series] if x and series else names[:2])
    return x, series, m


def plot_envelope(spec, df, path: str) -> bool:
    """Arrival speed against x, one line per series value (worst over the rest)."""
    x, series, _ = _axis_choice(spec)
    if x is None or ENVELOPE_FIGURE not in df or not len(df):
        return False
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.5, 4.8), dpi=110)
    groups = [(None, df)] if series is None else sorted(df.groupby(series), key=lambda g: g[0])
    cmap = plt.get_cmap('coolwarm')
    for k, (value, part) in enumerate(groups):
        worst = part.groupby(x)[ENVELOPE_FIGURE].max()
        colour = cmap(k / max(len(groups) - 1, 1))
        label = 'all' if series is None else f'{series} = {value:g}'
        ax.plot(worst.index, worst.to_numpy(), 'o-', ms=3, color=colour, label=label)
    for rule in crit.from_payload(spec.criteria):
        if rule.figure == ENVELOPE_FIGURE and rule.max is not None:
            ax.axhline(rule.max, color='k', ls='--', lw=1)
            ax.annotate(f'{rule.name} <= {rule.max:g} km/h', (0.01, rule.max),
                        xycoords=('axes fraction', 'data'), va='bottom', fontsize=8)
    ax.set_xlabel(x)
    ax.set_ylabel('arrival speed [km/h] (worst case per point)')
    never = int(df[ENVELOPE_FIGURE].isna().sum())
    ax.set_title(f'{spec.name}: arrival speed envelope'
                 + (f' ({never} cases never arrive)' if never else ''), fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    replace_atomically(path, lambda p: fig.savefig(p, format='png'))
    plt.close(fig)
    return True


def plot_pass_map(spec, df, path: str) -> bool:
    """Plot the share of cases passing every criterion over two axes."""
    _, _, m = _axis_choice(spec)
    if len(m) != 2 or not len(df):
        return False
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    xa, ya = m
    fig, ax = plt.subplots(figsize=(7.5, 4.8), dpi=110)
    randoms = {a.name for a in spec.random_axes}
    if xa in randoms or ya in randoms:
        ok = df['passed'].to_numpy(dtype=bool)
        ax.scatter(df[xa][ok], df[ya][ok], s=8, c='tab:green', label='passes')
        ax.scatter(df[xa][~ok], df[ya][~ok], s=8, c='tab:red', label='fails')
        ax.legend(fontsize=8)
    else:
        grid = df.pivot_table(index=ya, columns=xa, values='passed', aggfunc='mean')
        xs, ys = grid.columns.to_numpy(dtype=float), grid.index.to_numpy(dtype=float)
        image = ax.pcolormesh(_edges(xs), _edges(ys), grid.to_numpy(dtype=float),
                              cmap='RdYlGn', vmin=0.0, vmax=1.0, shading='flat')
        fig.colorbar(image, ax=ax, label='share of cases passing every criterion')
    ax.set_xlabel(xa)
    ax.set_ylabel(ya)
    ax.set_title(f'{spec.name}: pass/fail map\n(all of: {", ".join(spec.criteria)})',
                 fontsize=9)
    fig.tight_layout()
    replace_atomically(path, lambda p: fig.savefig(p, format='png'))
    plt.close(fig)
    return True


def _edges(values):
    import numpy as np
    if len(values) == 1:
        return np.array([values[0] - 0.5, values[0] + 0.5])
    mid = (values[1:] + values[:-1]) / 2.0
    return np.concatenate([[2 * values[0] - mid[0]], mid, [2 * values[-1] - mid[-1]]])


def _png(path: str) -> str:
    with open(path, 'rb') as stream:
        return base64.b64encode(stream.read()).decode()


def write_html(spec, summary: dict, images: list[str], path: str) -> None:
    e = html.escape
    rows = []
    for name, c in summary['criteria'].items():
        w = c['worst'] or {}
        value = w.get('value')
        rate = '' if c['pass_rate'] is None else f'{100 * c["pass_rate"]:.1f} %'
        rows.append(
            f'<tr><td>{e(name)}</td><td><code>{e(c["rule"])}</code></td>'
            f'<td>{rate}</td>'
            f'<td><code>{e(str(w.get("case_id", "")))}</code> '
            f'{"never" if value is None else f"{value:.4g}"} '
            f'({e(", ".join(f"{k} = {v:g}" for k, v in (w.get("params") or {}).items()))})</td>'
            f'<td>{e(c["source"])}</td></tr>')
    pics = ''.join(f'<p><img alt="{e(os.path.basename(p))}" src="data:image/png;base64,'
                   f'{_png(p)}"></p>' for p in images)
    rate = summary['pass_rate']
    doc = f"""<!DOCTYPE html><html><head><meta charset="utf-8"><title>{e(spec.name)}</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:2em auto}}td,th{{border:1px solid #ccc;
padding:4px;vertical-align:top}}table{{border-collapse:collapse}}img{{max-width:100%}}</style>
</head><body><h1>Campaign {e(spec.name)}</h1><p>{e(spec.description)}</p>
<p>Spec <code>{e(str(spec.path))}</code>, base scenario <code>{e(spec.base)}</code>,
{summary['finished']} of {summary['cases']} cases finished, {summary['errors']} errors;
<b>{summary['passed']} pass every criterion
({"-" if rate is None else f"{100 * rate:.1f} %"})</b>.</p>
<h2>Criteria</h2><table><tr><th>criterion</th><th>rule</th><th>pass rate</th>
<th>worst case (id, value, parameters)</th><th>source of the limit</th></tr>{''.join(rows)}
</table><p>Re-run a case with a recording: <code>slide_sim campaign SPEC --rerun CASE_ID --out
case.mcap</code>, then open it in Foxglove or <code>slide_sim report case.mcap</code>.</p>
<h2>Envelope</h2>{pics}</body></html>"""
    replace_atomically(path, lambda p: open(p, 'w', encoding='utf-8').write(doc))


def write_all(spec, df, summary: dict, out: str) -> None:
    """Write the tables, the summary, the plots and the report into ``out``."""
    os.makedirs(out, exist_ok=True)
    replace_atomically(os.path.join(out, 'results.parquet'),
                       lambda p: df.to_parquet(p, index=False, engine='pyarrow'))
    replace_atomically(os.path.join(out, 'results.csv'),
                       lambda p: df.to_csv(p, index=False, float_format='%.17g'))
    images = []
    for name, draw in (('envelope.png', plot_envelope), ('pass_map.png', plot_pass_map)):
        path = os.path.join(out, name)
        if draw(spec, df, path):
            images.append(path)
    summary['outputs'] = ['results.parquet', 'results.csv', 'summary.json', 'report.html',
                          *(os.path.basename(p) for p in images)]
    replace_atomically(os.path.join(out, 'summary.json'),
                       lambda p: open(p, 'w', encoding='utf-8').write(
                           json.dumps(summary, indent=2, default=_plain) + '\n'))
    write_html(spec, summary, images, os.path.join(out, 'report.html'))


def _plain(value):
    if hasattr(value, 'item'):
        return value.item()
    raise TypeError(type(value).__name__)
