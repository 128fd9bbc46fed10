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
