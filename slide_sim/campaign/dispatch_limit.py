"""The minimum safe dispatch interval of a campaign over ``dispatch.interval_s``, and throughput.

A campaign with a grid axis ``dispatch.interval_s`` (several riders on one line, see
``config/campaigns/dispatch.yaml``) is read off here: for each combination of the other axes
(the envelope: which rider is heavy, the wind, ...) the smallest interval of the grid from
which every interval at and above it passes every criterion (every sample); over the envelope
the largest of those, the **minimum safe interval**.  A line sends one rider per interval, so
its throughput is ``3600 / interval`` riders per hour.  The true limit lies between the
minimum safe interval and the next grid value below it, which fails somewhere.
"""

import html
import math

AXIS = 'dispatch.interval_s'


def of_campaign(spec, df) -> dict | None:
    """Return the dispatch limit of a campaign's results ``df``, or None without the axis."""
    axis = next((a for a in spec.grid_axes if a.name == AXIS), None)
    if axis is None or not len(df):
        return None
    intervals = sorted(float(v) for v in axis.values)
    others = [a.name for a in spec.axes if a.name != AXIS]
    groups = df.groupby(others, dropna=False) if others else [((), df)]
    envelope = []
    for key, rows in groups:
        key = key if isinstance(key, tuple) else (key,)
        ok = {i: bool(rows[rows[AXIS] == i]['passed'].all()) and bool((rows[AXIS] == i).any())
              for i in intervals}
        safe = None
        for i in reversed(intervals):
            if not ok[i]:
                break
            safe = i
        failing = [i for i in intervals if not ok[i]]
        envelope.append({'params': dict(zip(others, (_plain(k) for k in key), strict=True)),
                         'min_safe_interval_s': safe,
                         'largest_failing_interval_s': max(failing) if failing else None})
    safes = [e['min_safe_interval_s'] for e in envelope]
    worst = None if any(s is None for s in safes) else max(safes)
    return {
        'axis': AXIS,
        'intervals_s': intervals,
        'min_safe_interval_s': worst,
        'throughput_riders_per_hour': 3600.0 / worst if worst else None,
        'note': ('every interval of the grid fails somewhere in the envelope: no safe '
                 'interval up to ' + f'{intervals[-1]:g} s' if worst is None else
                 'the smallest interval of the grid from which every case at and above it '
                 'passes every criterion, over the whole envelope; the true limit lies '
                 'between it and the next grid value below'),
        'envelope': envelope,
    }


def _plain(value):
    if hasattr(value, 'item'):
        value = value.item()
    return value


def html_section(found: dict | None) -> str:
    """Return the report page's section on the dispatch interval, or ''."""
    if not found:
        return ''
    e = html.escape

    def fmt(x):
        return '-' if x is None else f'{x:g}'

    names = list(found['envelope'][0]['params']) if found['envelope'] else []
    rows = ''.join('<tr>' + ''.join(f'<td>{e(str(r["params"][n]))}</td>' for n in names)
                   + f'<td><b>{fmt(r["min_safe_interval_s"])}</b></td>'
                   f'<td>{fmt(r["largest_failing_interval_s"])}</td></tr>'
                   for r in found['envelope'])
    rate = found['throughput_riders_per_hour']
    head = (f'<p>Minimum safe dispatch interval: <b>{fmt(found["min_safe_interval_s"])} s</b>'
            + (f', a throughput of <b>{rate:.1f} riders per hour</b>' if rate and
               math.isfinite(rate) else '')
            + f'. {e(found["note"])}.</p>')
    return ('<h2>Dispatch interval</h2>' + head + '<table><tr>'
            + ''.join(f'<th>{e(n)}</th>' for n in names)
            + '<th>min safe interval [s]</th><th>largest failing interval [s]</th></tr>'
            + rows + '</table>')
