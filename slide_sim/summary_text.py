"""The one formatter of a run summary as text: ``slide_sim simulate``'s table, the node's log.

Both come from the figure table (:mod:`slide_sim.core.figures`): a figure shown in the
``table`` is a row of ``slide_sim simulate``'s table, one shown in the ``line`` is in the
node's one-line summary and its final /diagnostics status. Each figure is named for its body:
trolley (the attachment point), rider (the body's centre of mass) or, for speeds, the combined
centre of mass of both (docs/model.md, "Designer read-outs"). Nested figures are read by their
dotted name (:func:`slide_sim.core.criteria.flatten`). A row whose figure the summary does
not hold is left out (``lockstep_timeouts`` exists only for the node), as are the lateral
rows of a planar run and the clearance of a line without obstacles; a value of None reads as
the row's ``missing`` text (``never`` for an event that did not happen, else ``not
reached``), with no unit.
"""

from slide_sim.core import figures
from slide_sim.core.criteria import flatten

NOT_REACHED = 'not reached'


def value_text(value, fmt: str, missing: str = NOT_REACHED) -> str:
    """Return one figure as text: its ``missing`` text for None."""
    return missing if value is None else format(value, fmt)


def shown_for(f: figures.Figure, summary: dict) -> bool:
    """Whether the row ``f`` applies to this run (``when``: the 3D model, obstacles)."""
    if f.when == 'lateral':
        return bool(summary.get('lateral_model'))
    if f.when == 'obstacles':
        return any(o.get('enabled') for o in (summary.get('obstacles') or {}).values())
    if f.when == 'ground':
        return summary.get('ground_clearance_min_m') is not None
    return True


def rows(summary: dict, where: str):
    """Yield (figure, value) of every row shown in ``where`` that the summary holds."""
    flat = flatten(summary)
    for f in figures.shown(where):
        if f.key in flat and shown_for(f, summary):
            yield f, flat[f.key]


def verdict(summary: dict) -> str:
    """Return the criteria's verdict: ``criteria pass`` or ``criteria FAIL: a, b``."""
    failed = summary.get('criteria_failed') or []
    return 'criteria pass' if not failed else 'criteria FAIL: ' + ', '.join(failed)


def table(summary: dict) -> str:
    """Return the summary as ``slide_sim simulate`` prints it, one figure a line."""
    lines = [f'  {f.label:<34} {value_text(value, f.fmt, f.missing):>14}'
             + (f' {f.unit}' if f.unit and value is not None else '')
             for f, value in rows(summary, 'table')]
    criteria = summary.get('criteria') or {}
    if criteria:
        failed = [n for n, c in criteria.items() if not c['pass']]
        lines.append(f'  criteria: {len(criteria) - len(failed)} of {len(criteria)} pass'
                     + (f'; FAILED: {", ".join(failed)}' if failed else ''))
    return '\n'.join(lines)


def line(summary: dict) -> str:
    """Return the summary on one line, as the node logs it at the end of a run."""
    head = (f'summary: t = {summary["sim_time_s"]:.3f} s in {summary["wall_time_s"]:.3f} s '
            f'wall ({summary.get("stop_reason") or "stopped"})')
    figures_text = []
    for f, value in rows(summary, 'line'):
        text = value_text(value, f.fmt, f.missing)
        figures_text.append(f'{f.label}: {text}'
                            + (f' {f.unit}' if f.unit and value is not None else ''))
    return '; '.join([head, *figures_text, verdict(summary)])


def values(summary: dict) -> dict[str, str]:
    """Return the one-line figures by name (dots as ``_``), in full precision (/diagnostics)."""
    return {f.key.replace('.', '_'): str(value) for f, value in rows(summary, 'line')}


MAX_CONTACT_LINES = 5  # the first contacts in the table; --json has them all (up to 64)


def fleet_table(summary: dict) -> str:
    """Return a summary of several riders on one line as ``slide_sim simulate`` prints it.

    The line's figures (``figures.LINE_FIGURES``, shown in the table), each collision, then
    each rider's table (:func:`table`) under its number.
    """
    flat = flatten({k: v for k, v in summary.items() if k != 'riders'})
    lines = [f'  {f.label:<34} {value_text(flat.get(f.key), f.fmt or "", f.missing):>14}'
             + (f' {f.unit}' if f.unit and flat.get(f.key) is not None else '')
             for f in figures.LINE_FIGURES if 'table' in f.shown and f.key in flat]
    contacts = summary.get('collisions', [])
    for c in contacts[:MAX_CONTACT_LINES]:
        lines.append(f"  collision at t = {c['time_s']:.2f} s, {c['position_m']:.2f} m: riders "
                     f"{c['riders'][0]} and {c['riders'][1]} at "
                     f"{c['relative_speed_kmh']:.2f} km/h relative")
    if len(contacts) > MAX_CONTACT_LINES:
        lines.append(f'  ... {summary["collision_count"] - MAX_CONTACT_LINES} more contacts '
                     '(--json lists them)')
    criteria = summary.get('criteria') or {}
    failed = [n for n, c in criteria.items() if not c['pass']]
    lines.append(f'  line criteria: {len(criteria) - len(failed)} of {len(criteria)} pass'
                 + (f'; FAILED: {", ".join(failed)}' if failed else ''))
    end = summary.get('sim_time_s')
    for i, rider in enumerate(summary.get('riders', [])):
        riding = (rider.get('released') and rider.get('unloaded_time_s') is None
                  and rider.get('rest_time_s') is None and end is not None)
        note = ('; not released before the end' if not rider.get('released') else
                f'; still riding at the end, {end:.1f} s: its ride so far' if riding else '')
        lines.append(f"  rider {i} (leaves at {rider['release_time_s']:.1f} s{note})")
        lines.append('\n'.join('  ' + row for row in table(rider).split('\n')))
    return '\n'.join(lines)
