"""The outputs of a campaign: the results table, the summary, the failures, the plots, the report.

``results.parquet`` / ``results.csv``: one row per case, in case order: ``case_id``,
``case_index``, every varied parameter by its full dotted name, every summary figure by its
flat ``slide_sim simulate --json`` key, ``error`` (empty when the ride ran), one boolean column
per criterion, and ``passed`` (all criteria).  ``failures.csv``: every case that fails, with
the varied parameters, each failed criterion's value and excess, and the command that re-runs
it with a recording.  ``summary.json``: pass rates, and the worst case of each criterion that
has a failing case.  ``envelope.png``: each plotted figure (``report.figures``, default the
criteria's figures) against the x axis, one line per series value, the worst over the other
axes, with the criteria's limits drawn.  ``pass_map.png``: the share of cases passing, one
map per criterion and one for all of them.  With a ``wind_limit:`` section,
``wind_limits.csv`` and ``wind_limits.png`` (:mod:`slide_sim.campaign.wind_limit`): the
largest mean wind per direction that every rider passes.  ``report.html``: all of it in one
page.
"""

import base64
import csv
import datetime
import html
import json
import math
import multiprocessing
import os
import shutil
import signal
import sys
import threading

from slide_sim.campaign import spec_criteria as crit
from slide_sim.campaign import wind_limit
from slide_sim.campaign.labels import figure_label, param_label
from slide_sim.campaign.labels import pyplot as _pyplot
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
            entry['worst'] = {'case_id': row['case_id'], 'value': value,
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
                    'error': row['error'], 'failed': failed,
                    'rerun': f'slide_sim campaign {spec_arg} --rerun {row["case_id"]} '
                             f'--out {row["case_id"]}.mcap'})
    return out


def _fmt(value) -> str:
    if value is None:
        return 'not reached'
    if isinstance(value, float):
        return '' if math.isinf(value) else f'{value:.4g}'
    return str(value)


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
                          'error', 'rerun'])
            for r in records:
                for f in r['failed'] or [{}]:
                    out.writerow([r['case_id'], *(r['params'][n] for n in names),
                                  f.get('criterion', ''), f.get('figure', ''),
                                  _fmt(f.get('value')), _fmt(f.get('excess')), f.get('rule', ''),
                                  r['error'], r['rerun']])

    replace_atomically(path, write)


# --- plots ---------------------------------------------------------------------------------
def plotted_figures(spec, df) -> list[str]:
    """Return the figures to plot: ``report.figures``, else those of the criteria."""
    return _figures(spec, df)[0]


def _figures(spec, df) -> tuple[list[str], list[str]]:
    """Return the figures to plot and notes on those left out (``report.figures`` as given).

    Of the criteria's figures the envelope leaves out, with a note, those that show no
    envelope: missing in every case (never reached), the same in every case, or a copy of
    an axis (``rider_mass_kg`` against ``body.mass``).
    """
    chosen = spec.report.get('figures')
    if chosen:  # each one a column (checked before the rides): say which are no numbers
        return ([f for f in chosen if f in df and _plottable(df[f])],
                [f'{f} is not a number' for f in chosen if f in df and not _plottable(df[f])])
    chosen, notes = [], []
    axes = [a.name for a in spec.axes if a.name in df]
    for rule in crit.from_payload(spec.criteria):
        f = rule.figure
        if f in chosen or f not in df or not _plottable(df[f]) or any(
                n.startswith(f + ' ') for n in notes):
            continue
        values = df[f].dropna()
        if not len(values):
            notes.append(f'{f} not reached in any case')
        elif values.nunique() == 1 and len(values) == len(df):
            notes.append(f'{f} = {values.iloc[0]:g} in every case')
        elif any(df[a].equals(df[f]) for a in axes):
            continue
        else:
            chosen.append(f)
    return chosen, notes


def _plottable(column) -> bool:
    import pandas as pd
    return pd.api.types.is_numeric_dtype(column) and not pd.api.types.is_bool_dtype(column)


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


def _grid(n: int) -> tuple[int, int]:
    cols = 1 if n == 1 else (2 if n <= 4 else 3)
    return (n + cols - 1) // cols, cols


def _worst_is_min(spec, figure) -> bool:
    """Tell whether a figure is worst at its minimum (bounded only from below)."""
    # A bound of 0 from below is an existence check (reaches_platform), not a direction.
    rules = [r for r in crit.from_payload(spec.criteria) if r.figure == figure]
    return bool(rules) and all(r.min is not None and r.min != 0.0 and r.max is None
                               and not r.absent for r in rules)


def plot_envelope(spec, df, path: str) -> bool:
    """Each plotted figure against x, one line per series value (worst over the rest)."""
    x, series, _ = _axis_choice(spec)
    figures, notes = _figures(spec, df)
    if x is None or not figures or not len(df):
        return False
    plt = _pyplot()
    rows, cols = _grid(len(figures))
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 3.9 * rows + 0.9), dpi=100,
                             squeeze=False, layout='constrained')
    groups = [(None, df)] if series is None else sorted(df.groupby(series), key=lambda g: g[0])
    cmap = plt.get_cmap('coolwarm')
    random_x = x in {a.name for a in spec.random_axes}
    handles = []
    for k, figure in enumerate(figures):
        ax = axes[k // cols][k % cols]
        low = _worst_is_min(spec, figure)
        for j, (value, part) in enumerate(groups):
            colour = cmap(j / max(len(groups) - 1, 1))
            label = 'all cases' if series is None else _value(value)
            if random_x:
                line = ax.scatter(part[x], part[figure], s=6, color=colour, label=label)
            else:
                by_x = part.groupby(x)[figure]
                worst = by_x.min() if low else by_x.max()
                line, = ax.plot(worst.index, worst.to_numpy(), 'o-', ms=3, color=colour,
                                label=label)
            if k == 0:
                handles.append(line)
        for rule in crit.from_payload(spec.criteria):
            if rule.figure != figure:
                continue
            for limit, kind in ((rule.max, '<='), (rule.min, '>=')):
                if limit is not None:
                    ax.axhline(limit, color='k', ls='--', lw=1)
                    ax.annotate(f'{rule.name} {kind} {limit:g}', (0.01, limit),
                                xycoords=('axes fraction', 'data'), va='bottom', fontsize=7)
        values = df[figure].dropna()
        limits = [v for r in crit.from_payload(spec.criteria) if r.figure == figure
                  for v in (r.max, r.min) if v is not None]
        if (len(values) and (values >= 0).all() and (values > 0).any()
                and values.max() * 10 < max(limits, default=0)):
            ax.set_yscale('log', nonpositive='mask')  # an energy drift decades below its limit
        missing = int(df[figure].isna().sum())
        title = figure.rsplit('.', 1)[-1] if '.' not in figure else figure
        note = f'; missing in {missing} of {len(df)} cases' if missing else ''
        ax.set_title(f'{title} (worst per point: {"min" if low else "max"}){note}', fontsize=8)
        ax.set_xlabel(param_label(x), fontsize=8)
        ax.set_ylabel(figure_label(figure), fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    for k in range(len(figures), rows * cols):
        axes[k // cols][k % cols].set_visible(False)
    if series is not None:
        fig.legend(handles=handles, title=param_label(series), loc='outside lower center',
                   ncol=min(len(handles), 9), fontsize=7, title_fontsize=7)
    title = f'{spec.name}: envelope of {len(df)} cases'
    if notes:  # under the title, wrapped to the figure's width: never cut off, never on a plot
        import textwrap
        title += '\n' + '\n'.join(textwrap.wrap('Not plotted: ' + '; '.join(notes) + '.',
                                                  width=int(30 * cols)))
    fig.suptitle(title, fontsize=9)
    replace_atomically(path, lambda p: fig.savefig(p, format='png'))
    plt.close(fig)
    return True


def plot_pass_map(spec, df, path: str) -> bool:
    """One map per criterion (and one for all) of the share of cases passing over two axes."""
    _, _, m = _axis_choice(spec)
    if len(m) != 2 or not len(df):
        return False
    plt = _pyplot()
    xa, ya = m
    # A panel for each criterion some case fails; those every case passes are named instead.
    passing = [name for name in spec.criteria if df[name].all()]
    panels = [*(n for n in spec.criteria if n not in passing), 'passed']
    rows, cols = _grid(len(panels))
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.5 * rows + 0.8), dpi=100,
                             squeeze=False, layout='constrained')
    randoms = {a.name for a in spec.random_axes}
    image = None
    for k, name in enumerate(panels):
        ax = axes[k // cols][k % cols]
        if xa in randoms or ya in randoms:
            ok = df[name].to_numpy(dtype=bool)
            ax.scatter(df[xa][ok], df[ya][ok], s=6, c='tab:green', label='passes')
            ax.scatter(df[xa][~ok], df[ya][~ok], s=6, c='tab:red', label='fails')
        else:
            grid = df.pivot_table(index=ya, columns=xa, values=name, aggfunc='mean')
            (xs, xnames), (ys, ynames) = _positions(grid.columns), _positions(grid.index)
            image = ax.pcolormesh(_edges(xs), _edges(ys), grid.to_numpy(dtype=float),
                                  cmap='RdYlGn', vmin=0.0, vmax=1.0, shading='flat')
            if xnames:
                ax.set_xticks(xs, xnames)
            if ynames:
                ax.set_yticks(ys, ynames)
        rate = 100.0 * float(df[name].mean())
        ax.set_title(('every criterion' if name == 'passed' else name)
                     + f': {rate:.0f} % pass', fontsize=8)
        ax.set_xlabel(param_label(xa), fontsize=7)
        ax.set_ylabel(param_label(ya), fontsize=7)
        ax.tick_params(labelsize=7)
    for k in range(len(panels), rows * cols):
        axes[k // cols][k % cols].set_visible(False)
    if image is not None:
        fig.colorbar(image, ax=axes, shrink=0.6, label='share of cases passing')
    title = f'{spec.name}: pass/fail map per criterion'
    if passing:
        import textwrap
        title += '\n' + '\n'.join(textwrap.wrap('Every case passes: ' + ', '.join(passing)
                                                  + '.', width=int(28 * cols)))
    fig.suptitle(title, fontsize=9)
    replace_atomically(path, lambda p: fig.savefig(p, format='png'))
    plt.close(fig)
    return True


def _positions(index):
    """Return the cells' positions along a map axis, and their names for a choice axis.

    A numeric axis is placed at its values (names None); a choice (``wind.gust: [none,
    eog]``) at 0, 1, ... with its values as the names.
    """
    import numpy as np
    try:
        return index.to_numpy(dtype=float), None
    except (TypeError, ValueError):
        return np.arange(len(index), dtype=float), [str(v) for v in index]


def _value(value) -> str:
    """Return an axis value as a label: a number as %g, a choice as it is."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return f'{value:g}'
    return str(value)


def _edges(values):
    import numpy as np
    if len(values) == 1:
        return np.array([values[0] - 0.5, values[0] + 0.5])
    mid = (values[1:] + values[:-1]) / 2.0
    return np.concatenate([[2 * values[0] - mid[0]], mid, [2 * values[-1] - mid[-1]]])


def _png(path: str) -> str:
    with open(path, 'rb') as stream:
        return base64.b64encode(stream.read()).decode()


MAX_FAILURE_ROWS = 200  # in the page; failures.csv has them all


def _wind_html(summary: dict, image: str | None) -> str:
    """Return the wind limit's section of the page: the polar chart and the table, or ''."""
    wind = summary.get('wind_limit')
    if not wind:
        return ''
    e = html.escape
    rows = ''.join(
        f'<tr><td>{x["direction_deg"]:g}</td><td><b>{e(x["limit"])}</b></td>'
        f'<td>{e(_fmt(x["first_failure_mps"]) if x["first_failure_mps"] is not None else "-")}'
        f'</td><td>{e(", ".join(x["failed_criteria"]) or "-")}</td>'
        f'<td>{e(x["who_fails"] or "-")}</td><td>{e(x["note"])}</td></tr>'
        for x in wind['limits'])
    pic = (f'<p><img alt="{e(wind_limit.PNG)}" src="data:image/png;base64,{_png(image)}"></p>'
           if image else '')
    return (f'<h2>Wind limit</h2><p>Per direction of <code>{e(wind["direction"])}</code> (deg, '
            'the direction the wind blows toward, from the line, counter-clockwise seen from '
            'above: 0 a tailwind, 90 toward +y, 180 a headwind), the largest mean wind '
            f'<code>{e(wind["speed"])}</code> of the grid at which every case at and below '
            'it (every rider, every other axis, every sample) passes every criterion; the '
            'true limit lies between it and the first failing speed. Also in '
            f'<code>{wind_limit.CSV}</code>.</p>{pic}<table><tr><th>direction [deg]</th>'
            '<th>limit</th><th>first failing speed [m/s]</th><th>criteria failed there</th>'
            '<th>cases failing there</th>'
            f'<th>note</th></tr>{rows}</table>')


def write_html(spec, summary: dict, images: list[str], records: list[dict], path: str,
               wind_image: str | None = None) -> None:
    e = html.escape
    rows = []
    for name, c in summary['criteria'].items():
        w = c['worst']
        rate = '' if c['pass_rate'] is None else f'{100 * c["pass_rate"]:.1f} %'
        worst = ('all pass' if w is None else
                 f'<code>{e(w["case_id"])}</code> {e(_past(w["value"], w["excess"]))}; '
                 f'{e(", ".join(f"{k} = {_value(v)}" for k, v in w["params"].items()))}')
        rows.append(f'<tr><td>{e(name)}</td><td><code>{e(c["rule"])}</code></td>'
                    f'<td>{rate}</td><td>{worst}</td><td>{e(c["source"])}</td></tr>')
    names = [a.name for a in spec.axes]
    fail_rows = []
    for r in records[:MAX_FAILURE_ROWS]:
        failed = '<br>'.join(f'{e(f["criterion"])}: {e(_past(f["value"], f["excess"]))}'
                             for f in r['failed']) or e(r['error'])
        fail_rows.append('<tr><td><code>' + e(r['case_id']) + '</code></td>'
                         + ''.join(f'<td>{e(_fmt(r["params"][n]))}</td>' for n in names)
                         + f'<td>{failed}</td><td><code>{e(r["rerun"])}</code></td></tr>')
    more = (f'<p>{len(records) - MAX_FAILURE_ROWS} more in <code>{FAILURES}</code>.</p>'
            if len(records) > MAX_FAILURE_ROWS else '')
    failures_html = ('<p>Every case passes every criterion.</p>' if not records else
                     '<table><tr><th>case</th>' + ''.join(f'<th>{e(n)}</th>' for n in names)
                     + '<th>failed criteria: value</th><th>re-run it, '
                     'recorded</th></tr>' + ''.join(fail_rows) + '</table>' + more)
    pics = ''.join(f'<p><img alt="{e(os.path.basename(p))}" src="data:image/png;base64,'
                   f'{_png(p)}"></p>' for p in images)
    rate = summary['pass_rate']
    doc = f"""<!DOCTYPE html><html><head><meta charset="utf-8"><title>{e(spec.name)}</title>
<style>body{{font-family:sans-serif;max-width:72em;margin:2em auto}}td,th{{border:1px solid #ccc;
padding:4px;vertical-align:top;font-size:90%}}table{{border-collapse:collapse}}
img{{max-width:100%}}</style>
</head><body><h1>Campaign {e(spec.name)}</h1><p>{e(spec.description)}</p>
<p>Spec <code>{e(str(spec.path))}</code>, base scenario <code>{e(spec.base)}</code>,
{summary['finished']} of {summary['cases']} cases finished, {summary['errors']} errors;
<b>{summary['passed']} pass every criterion
({"-" if rate is None else f"{100 * rate:.1f} %"})</b>.</p>
<h2>Criteria</h2><table><tr><th>criterion</th><th>rule</th><th>pass rate</th>
<th>worst failing case (id, value, parameters)</th><th>source of the limit</th></tr>
{''.join(rows)}</table>
<p>Speeds are those of the combined centre of mass of trolley and rider unless named
<code>rider_</code> (the rider's centre of mass) or <code>trolley_</code> (the attachment point);
accelerations are the rider's.</p>
{_wind_html(summary, wind_image)}
<h2>Failing cases ({len(records)})</h2>{failures_html}
<h2>Envelope and pass/fail maps</h2>{pics}</body></html>"""
    replace_atomically(path, lambda p: open(p, 'w', encoding='utf-8').write(doc))


MAP_CHILD_TIMEOUT = 600.0  # s; a map child that takes longer is stopped, the map drawn here


def _can_fork() -> bool:
    """Whether a child can be forked safely: fork exists and no other thread runs.

    A thread that held a lock at the fork (an import, logging, a Dask client's) would leave
    the child waiting on it for ever.
    """
    return ('fork' in multiprocessing.get_all_start_methods()
            and threading.active_count() == 1)


def _map_child(spec, df, path) -> None:
    """Draw the map in a forked child; its exit code says how (0 drawn, 3 nothing to draw)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides what a Ctrl-C stops
    try:
        code = 0 if plot_pass_map(spec, df, path) else 3
    except BaseException:  # the parent draws it again and reports the error its own way
        code = 1
    os._exit(code)


def draw_plots(spec, df, out: str) -> list[str]:
    """Draw the envelope and the pass/fail map into ``out``; return the paths drawn.

    Each takes about a second here (matplotlib's layout and text), a fifth of the shipped
    108-case campaign's command. Where :func:`_can_fork`, the map is drawn in a child process
    while this one draws the envelope: the same bytes. A child that fails, dies or outlasts
    ``MAP_CHILD_TIMEOUT`` leaves the map to this process, which draws it as it would have
    (an error included).
    """
    envelope, pass_map = (os.path.join(out, n) for n in ('envelope.png', 'pass_map.png'))
    child = None
    if _can_fork():
        sys.stdout.flush()  # the child must not write this process's buffered output again
        sys.stderr.flush()
        child = multiprocessing.get_context('fork').Process(
            target=_map_child, args=(spec, df, pass_map), daemon=True)
        child.start()
    images = [envelope] if plot_envelope(spec, df, envelope) else []
    mapped = None
    if child is not None:
        child.join(MAP_CHILD_TIMEOUT)
        if child.is_alive():
            child.kill()
            child.join()
        mapped = {0: True, 3: False}.get(child.exitcode)
    if mapped is None:
        mapped = plot_pass_map(spec, df, pass_map)
    return images + ([pass_map] if mapped else [])


def write_all(spec, df, summary: dict, out: str) -> None:
    """Write the tables, the failures, the summary, the plots and the report into ``out``."""
    os.makedirs(out, exist_ok=True)
    replace_atomically(os.path.join(out, 'results.parquet'),
                       lambda p: df.to_parquet(p, index=False, engine='pyarrow'))
    replace_atomically(os.path.join(out, 'results.csv'),
                       lambda p: df.to_csv(p, index=False, float_format='%.17g'))
    records = failures(spec, df)
    write_failures(spec, records, os.path.join(out, FAILURES))
    images = draw_plots(spec, df, out)
    summary['outputs'] = ['results.parquet', 'results.csv', FAILURES, 'summary.json',
                          'report.html', *(os.path.basename(p) for p in images)]
    wind_image = None
    found = wind_limit.of_campaign(spec, df)
    if found:
        summary['wind_limit'] = wind_limit.summary(spec, found)
        wind_limit.write_csv(found, os.path.join(out, wind_limit.CSV))
        summary['outputs'].append(wind_limit.CSV)
        if wind_limit.plot(spec, found, os.path.join(out, wind_limit.PNG)):
            wind_image = os.path.join(out, wind_limit.PNG)
            summary['outputs'].append(wind_limit.PNG)
    _move_stale(out, summary)
    replace_atomically(os.path.join(out, 'summary.json'),
                       lambda p: open(p, 'w', encoding='utf-8').write(
                           json.dumps(summary, indent=2, default=_plain) + '\n'))
    write_html(spec, summary, images, records, os.path.join(out, 'report.html'), wind_image)


# Outputs a run writes only when it has them: an earlier run's copy would sit beside this
# run's report as if it were this run's (a spec resumed without its wind_limit section).
OPTIONAL_OUTPUTS = ('envelope.png', 'pass_map.png', wind_limit.CSV, wind_limit.PNG)


def _move_stale(out: str, summary: dict) -> None:
    """Move an earlier run's optional outputs this run did not write into ``out/stale-<time>``.

    Nothing is deleted; ``summary['stale_outputs']`` says where they went.
    """
    stale = [n for n in OPTIONAL_OUTPUTS
             if n not in summary['outputs'] and os.path.exists(os.path.join(out, n))]
    if not stale:
        return
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%d-%H%M%S')
    aside = os.path.join(out, f'stale-{stamp}')
    os.makedirs(aside, exist_ok=True)
    for name in stale:
        shutil.move(os.path.join(out, name), os.path.join(aside, name))
    summary['stale_outputs'] = {'moved_to': aside, 'files': stale}


def _plain(value):
    if hasattr(value, 'item'):
        return value.item()
    raise TypeError(type(value).__name__)
