"""A campaign's plots: the envelope of its figures and the pass/fail maps.

``envelope.png``: each plotted figure (``report.figures``, default the design figures and the
criteria's) against the x axis, one line per series value, the worst over the other axes,
with the criteria's limits drawn.  ``pass_map.png``: per failing criterion the margin to its
limit, and the share of cases passing every criterion.
"""

import math

from slide_sim.campaign import spec_criteria as crit
from slide_sim.campaign.labels import (
    DESIGN_FIGURES,
    NOT_IN_ENVELOPE,
    figure_label,
    param_label,
    series_colours,
    unit_of,
)
from slide_sim.campaign.labels import pyplot as _pyplot
from slide_sim.campaign.store import replace_atomically
from slide_sim.campaign.table import _value, percent


def plotted_figures(spec, df) -> list[str]:
    """Return the figures to plot: ``report.figures``, else the design figures and criteria's."""
    return _figures(spec, df)[0]


def _existence(rule) -> bool:
    """Tell whether a rule only asks that a figure exist (``0 <= landing_rest_time_s``)."""
    return rule.absent or (rule.min == 0.0 and rule.max is None)


def _figures(spec, df) -> tuple[list[str], list[str]]:
    """Return the figures to plot and notes on those left out (``report.figures`` as given).

    By default the figures a designer asks for (:data:`labels.DESIGN_FIGURES`), then the
    criteria's other figures; never those that answer no design question
    (:data:`labels.NOT_IN_ENVELOPE`).  Left out, with a note: a figure missing in every case
    (never reached), the same in every case, or a copy of an axis (``rider_mass_kg`` against
    ``body.mass``).
    """
    chosen = spec.report.get('figures')
    if chosen:  # each one a column (checked before the rides): say which are no numbers
        return ([f for f in chosen if f in df and _plottable(df[f])],
                [f'{f} is not a number' for f in chosen if f in df and not _plottable(df[f])])
    chosen, notes = [], []
    axes = [a.name for a in spec.axes if a.name in df]
    judged = {rule.figure for rule in crit.from_payload(spec.criteria)}
    candidates = [f for f in DESIGN_FIGURES if f in df]
    candidates += [r.figure for r in crit.from_payload(spec.criteria) if r.figure not in
                   candidates]
    for f in candidates:
        if f in chosen or f in NOT_IN_ENVELOPE or f not in df or not _plottable(df[f]):
            continue
        values = df[f].dropna()
        if not len(values):
            if f in judged:
                notes.append(f'{f} not reached in any case')
        elif values.nunique() == 1 and len(values) == len(df):
            if f in judged:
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


def _fails_when_missing(spec, figure) -> bool:
    """Tell whether a case without ``figure`` fails one of its criteria (it never happened)."""
    return any(r.figure == figure and not r.absent and not r.verdict({})
               for r in crit.from_payload(spec.criteria))


def plot_envelope(spec, df, path: str) -> bool:
    """Each plotted figure against x, one line per series value (worst over the rest).

    A case whose figure is missing where a criterion fails it (a rider who never came to
    rest) is drawn at the top edge of its panel, marked "never".
    """
    x, series, _ = _axis_choice(spec)
    figures, notes = _figures(spec, df)
    if x is None or not figures or not len(df):
        return False
    plt = _pyplot()
    rows, cols = _grid(len(figures))
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 3.9 * rows + 0.9), dpi=100,
                             squeeze=False, layout='constrained')
    groups = [(None, df)] if series is None else sorted(df.groupby(series), key=lambda g: g[0])
    ordered = (series is not None and series != (spec.wind_limit or {}).get('direction')
               and all(isinstance(v, (int, float)) for v, _ in groups))
    colours = series_colours(len(groups), ordered)
    random_x = x in {a.name for a in spec.random_axes}
    ran = df['error'] == '' if 'error' in df else df.index == df.index
    handles = []
    for k, figure in enumerate(figures):
        ax = axes[k // cols][k % cols]
        low = _worst_is_min(spec, figure)
        never = _fails_when_missing(spec, figure)
        edge = ax.get_xaxis_transform()  # x in data, y in axes fraction
        for j, (value, part) in enumerate(groups):
            colour = colours[j]
            label = 'all cases' if series is None else _value(value)
            if random_x:
                line = ax.scatter(part[x], part[figure], s=6, color=colour, label=label)
            else:
                by_x = part.groupby(x)[figure]
                worst = by_x.min() if low else by_x.max()
                line, = ax.plot(worst.index, worst.to_numpy(), 'o-', ms=3, color=colour,
                                label=label)
            if never:
                gone = part[part[figure].isna() & ran.loc[part.index]]
                if len(gone):
                    ax.scatter(gone[x].unique(), [0.97] * gone[x].nunique(), marker='x',
                               s=28, color=colour, transform=edge, clip_on=False, zorder=4)
            if k == 0:
                handles.append(line)
        missing = int((df[figure].isna() & ran).sum())
        if never and missing:
            ax.annotate(f'x at the top: never ({missing} of {len(df)} cases)', (0.99, 0.90),
                        xycoords='axes fraction', ha='right', va='top', fontsize=7,
                        color='#d62728')
        for rule in crit.from_payload(spec.criteria):
            if rule.figure != figure or _existence(rule):
                continue  # an existence check (0 <= a time) is no line on the plot
            for limit, kind in ((rule.max, '<='), (rule.min, '>=')):
                if limit is not None:
                    ax.axhline(limit, color='k', ls='--', lw=1)
                    ax.annotate(f'{rule.name} {kind} {limit:g}', (0.01, limit),
                                xycoords=('axes fraction', 'data'), va='bottom', fontsize=7)
        title = figure.rsplit('.', 1)[-1] if '.' not in figure else figure
        note = f'; missing in {missing} of {len(df)} cases' if missing and not never else ''
        ax.set_title(f'{title} (worst per point: {"min" if low else "max"}){note}', fontsize=8)
        ax.set_xlabel(param_label(x), fontsize=8)
        ax.set_ylabel(figure_label(figure), fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    for k in range(len(figures), rows * cols):
        axes[k // cols][k % cols].set_visible(False)
    if series is not None:  # below the panels: never on the data
        fig.legend(handles=handles, title=param_label(series), loc='outside lower center',
                   ncol=min(len(handles), 12), fontsize=7, title_fontsize=7)
    title = f'{spec.name}: envelope of {len(df)} cases'
    if notes:  # under the title, wrapped to the figure's width: never cut off, never on a plot
        import textwrap
        title += '\n' + '\n'.join(textwrap.wrap('Not plotted: ' + '; '.join(notes) + '.',
                                                  width=int(30 * cols)))
    fig.suptitle(title, fontsize=9)
    replace_atomically(path, lambda p: fig.savefig(p, format='png'))
    plt.close(fig)
    return True


def _margins(spec, df, name: str):
    """Return each case's margin to ``name``'s limit, in the limit's unit (< 0 fails)."""
    import numpy as np
    rule = next(r for r in crit.from_payload(spec.criteria) if r.name == name)
    out = []
    for _, row in df.iterrows():
        v = row[rule.figure] if rule.figure in row else None
        if isinstance(v, float) and math.isnan(v):
            v = None
        out.append(-math.inf if row.get('error') else -rule.excess({rule.figure: v}))
    return np.asarray(out, dtype=float), rule


def plot_pass_map(spec, df, path: str) -> bool:
    """One map per failing criterion of the margin to its limit, and one of the share passing.

    A criterion's cell is coloured by the worst case in it: how far from the limit, in the
    limit's unit (green inside, red past it; a figure missing where it fails, such as a
    rider who never came to rest, the deepest red, marked "never").  The last map is the share of
    cases passing every criterion.
    """
    from matplotlib.colors import TwoSlopeNorm
    import numpy as np
    _, _, m = _axis_choice(spec)
    if len(m) != 2 or not len(df):
        return False
    plt = _pyplot()
    xa, ya = m
    # A panel for each criterion some case fails; those every case passes are named instead.
    passing = [name for name in spec.criteria if df[name].all()]
    panels = [*(n for n in spec.criteria if n not in passing), 'passed']
    rows, cols = _grid(len(panels))
    fig, axes = plt.subplots(rows, cols, figsize=(4.9 * cols, 3.7 * rows + 0.8), dpi=100,
                             squeeze=False, layout='constrained')
    randoms = {a.name for a in spec.random_axes}
    for k, name in enumerate(panels):
        ax = axes[k // cols][k % cols]
        if name == 'passed':
            values, unit, norm, cmap = df[name].to_numpy(dtype=float), None, None, 'RdYlGn'
            label = 'share of cases passing'
        else:
            margins, rule = _margins(spec, df, name)
            unit = unit_of(rule.figure)
            finite = margins[np.isfinite(margins)]
            span = float(np.max(np.abs(finite))) if len(finite) else 1.0
            span = span if span > 0.0 else 1.0
            values = np.clip(margins, -span, span)
            norm, cmap = TwoSlopeNorm(0.0, -span, span), 'RdYlGn'
            label = f'margin to the limit [{unit}]' if unit else 'margin to the limit'
        never = np.zeros(len(df)) if name == 'passed' else (~np.isfinite(margins)) * 1.0
        frame = df.assign(_v=values, _never=never)
        if xa in randoms or ya in randoms:
            image = ax.scatter(frame[xa], frame[ya], s=8, c=frame['_v'], cmap=cmap,
                               norm=norm, vmin=None if norm else 0.0,
                               vmax=None if norm else 1.0)
        else:
            agg = 'mean' if name == 'passed' else 'min'
            grid = frame.pivot_table(index=ya, columns=xa, values='_v', aggfunc=agg)
            (xs, xnames), (ys, ynames) = _positions(grid.columns), _positions(grid.index)
            image = ax.pcolormesh(_edges(xs), _edges(ys), grid.to_numpy(dtype=float),
                                  cmap=cmap, norm=norm, vmin=None if norm else 0.0,
                                  vmax=None if norm else 1.0, shading='flat')
            if name != 'passed':
                cells = frame.pivot_table(index=ya, columns=xa, values='_never',
                                          aggfunc='max').to_numpy(dtype=float)
                for iy, yv in enumerate(ys):
                    for ix, xv in enumerate(xs):
                        if cells[iy, ix] > 0.0:
                            ax.text(xv, yv, 'never', ha='center', va='center', fontsize=5,
                                    color='white')
            if xnames:
                ax.set_xticks(xs, xnames)
            if ynames:
                ax.set_yticks(ys, ynames)
        n_fail = int((~df[name]).sum())
        rate = percent(len(df) - n_fail, len(df))
        ax.set_title(('every criterion' if name == 'passed' else name)
                     + f': {rate} pass, {n_fail} of {len(df)} fail', fontsize=8)
        ax.set_xlabel(param_label(xa), fontsize=7)
        ax.set_ylabel(param_label(ya), fontsize=7)
        ax.tick_params(labelsize=7)
        fig.colorbar(image, ax=ax, shrink=0.85, label=label).ax.tick_params(labelsize=6)
    for k in range(len(panels), rows * cols):
        axes[k // cols][k % cols].set_visible(False)
    title = (f"{spec.name}: margin to each failing criterion's limit (worst case per cell; "
             '< 0 fails), and the share passing every criterion')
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


def _edges(values):
    import numpy as np
    if len(values) == 1:
        return np.array([values[0] - 0.5, values[0] + 0.5])
    mid = (values[1:] + values[:-1]) / 2.0
    return np.concatenate([[2 * values[0] - mid[0]], mid, [2 * values[-1] - mid[-1]]])
