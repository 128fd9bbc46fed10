"""A campaign's page, ``report.html``: criteria, wind limit, failing cases and plots.

One file, the images inline.
"""

import base64
import html
import os

from slide_sim.campaign import dispatch_limit, wind_limit
from slide_sim.campaign.labels import unit_of
from slide_sim.campaign.store import replace_atomically
from slide_sim.campaign.table import FAILURES, _fmt, _past, _value, percent


def _png(path: str) -> str:
    with open(path, 'rb') as stream:
        return base64.b64encode(stream.read()).decode()


MAX_FAILURE_ROWS = 20  # in the page; failures.csv has them all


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


def _never_or_past(f: dict) -> str:
    """Say a failed figure: 'never' for one that did not happen, else its value and excess."""
    return 'never' if f['value'] is None else _past(f['value'], f['excess'])


def _verdict_rows(summary: dict) -> str:
    e = html.escape
    rows = []
    n = summary['finished']
    order = sorted(summary['criteria'].items(), key=lambda kv: -kv[1]['failed'])
    for name, c in order:
        w = c['worst']
        failing = c['failed']
        rate = '-' if c['pass_rate'] is None else percent(n - failing, n)
        if w is None:
            worst, margin = 'all pass', ''
        else:
            unit = unit_of(w.get('figure') or '') if isinstance(w, dict) else ''
            worst = (f'{e("never" if w["value"] is None else _fmt(w["value"]))} '
                     f'<code>{e(w["case_id"])}</code>; '
                     + e(', '.join(f'{k} = {_value(v)}' for k, v in w['params'].items())))
            margin = ('never happened' if w['excess'] is None else
                      f'{-w["excess"]:.4g} {unit}'.rstrip())
        style = ' style="background:#fde0dd"' if failing else ''
        rows.append(f'<tr{style}><td>{e(name)}</td><td><code>{e(c["rule"])}</code></td>'
                    f'<td><b>{failing}</b> of {n}</td><td>{rate}</td><td>{worst}</td>'
                    f'<td>{margin}</td><td>{e(c["source"])}</td></tr>')
    return ''.join(rows)


def write_html(spec, summary: dict, images: list[str], records: list[dict], path: str,
               wind_image: str | None = None) -> None:
    """Write the page: the verdicts first, then the plots, then the failing cases."""
    e = html.escape
    names = [a.name for a in spec.axes]
    fail_rows = []
    for r in records[:MAX_FAILURE_ROWS]:
        failed = '<br>'.join(f'{e(f["criterion"])}: {e(_never_or_past(f))}'
                             for f in r['failed']) or e(r['error'])
        stop = r.get('stop') or {}
        at, when = stop.get('stopped_at_m'), stop.get('stopped_time_s')
        fail_rows.append('<tr><td><code>' + e(r['case_id']) + '</code></td>'
                         + ''.join(f'<td>{e(_fmt(r["params"][n]))}</td>' for n in names)
                         + f'<td>{failed}</td><td>{"-" if at is None else f"{at:.1f}"}</td>'
                         f'<td>{"never" if when is None else f"{when:.1f}"}</td>'
                         f'<td><code>{e(r["rerun"])}</code></td></tr>')
    more = (f'<p>The first {MAX_FAILURE_ROWS}; {len(records) - MAX_FAILURE_ROWS} more in '
            f'<code>{FAILURES}</code>.</p>' if len(records) > MAX_FAILURE_ROWS else '')
    failures_html = ('<p>Every case passes every criterion.</p>' if not records else
                     '<table><tr><th>case</th>' + ''.join(f'<th>{e(n)}</th>' for n in names)
                     + '<th>failed criteria: value</th><th>stopped at [m]</th>'
                     '<th>came to rest at [s]</th><th>re-run it, recorded</th></tr>'
                     + ''.join(fail_rows) + '</table>' + more)
    envelope = [p for p in images if os.path.basename(p) == 'envelope.png']
    maps = [p for p in images if p not in envelope]

    def pics(paths):
        return ''.join(f'<p><img alt="{e(os.path.basename(p))}" src="data:image/png;base64,'
                       f'{_png(p)}"></p>' for p in paths)

    n = summary['finished']
    failing_any = n - summary['passed']
    doc = f"""<!DOCTYPE html><html><head><meta charset="utf-8"><title>{e(spec.name)}</title>
<style>body{{font-family:sans-serif;max-width:72em;margin:2em auto}}td,th{{border:1px solid #ccc;
padding:4px;vertical-align:top;font-size:90%}}table{{border-collapse:collapse}}
img{{max-width:100%}}</style>
</head><body><h1>Campaign {e(spec.name)}</h1>
<p><b>{failing_any} of {n} cases fail at least one criterion; {summary['passed']} pass every
criterion ({percent(summary['passed'], n)})</b>; {summary['finished']} of {summary['cases']}
cases finished, {summary['errors']} errors.</p>
<h2>Verdict per criterion</h2><table><tr><th>criterion</th><th>rule</th><th>failing</th>
<th>passing</th><th>worst case (value, id, parameters)</th>
<th>its margin to the limit (&lt; 0 fails)</th><th>source of the limit</th></tr>
{_verdict_rows(summary)}</table>
<p>{e(spec.description)}</p>
<p>Spec <code>{e(str(spec.path))}</code>, base scenario <code>{e(spec.base)}</code>.
Speeds are those of the combined centre of mass of trolley and rider unless named
<code>rider_</code> (the rider's centre of mass) or <code>trolley_</code> (the attachment point);
accelerations are the rider's.</p>
<h2>Envelope</h2>{pics(envelope)}
<h2>Margin maps</h2>{pics(maps)}
{_wind_html(summary, wind_image)}
{dispatch_limit.html_section(summary.get('dispatch'))}
<h2>Failing cases ({len(records)})</h2>{failures_html}</body></html>"""
    replace_atomically(path, lambda p: open(p, 'w', encoding='utf-8').write(doc))
