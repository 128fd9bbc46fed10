"""The one formatter of a run summary as text: ``slide_sim simulate``'s table, the node's log.

Both come from :data:`ROWS`, one row per figure, so renaming or adding a figure is one row
here. Each figure is named for its body: trolley (the attachment point), rider (the body's
centre of mass) or, for speeds, the combined centre of mass of both (docs/model.md,
"Designer read-outs"). Nested figures are read by their dotted name
(:func:`slide_sim.core.criteria.flatten`). A row whose figure the summary does not hold is
left out (``lockstep_timeouts`` exists only for the node), as are the lateral rows of a
planar run and the clearance of a line without obstacles; a value of None reads ``not
reached`` (a device never engaged, an arrival that never happened).
"""

from slide_sim.core.criteria import flatten

NOT_REACHED = 'not reached'

# (figure, label, unit, format, where): where is 'table' (slide_sim simulate's table), 'line'
# (the node's one-line summary and its final /diagnostics status) or 'both'.
ROWS = (
    ('arrival_time_s', 'arrival at the lower support', 's', '.3f', 'both'),
    ('arrival_speed_kmh', 'arrival speed (trolley + rider)', 'km/h', '.2f', 'both'),
    ('passed_support.time_s', 'passed a support at', 's', '.3f', 'both'),
    ('passed_support.speed_kmh', 'passed a support at speed', 'km/h', '.2f', 'table'),
    ('max_speed_kmh', 'max speed (trolley + rider)', 'km/h', '.2f', 'both'),
    ('rider_max_speed_kmh', 'rider max speed', 'km/h', '.2f', 'table'),
    ('trolley_max_speed_kmh', 'trolley max speed', 'km/h', '.2f', 'table'),
    ('max_tension_n', 'max tension', 'N', '.1f', 'both'),
    ('max_sag_m', 'max f (below upper support)', 'm', '.3f', 'table'),
    ('max_sag_below_chord_m', 'max sag below chord', 'm', '.3f', 'table'),
    ('theta_min_rad', 'theta min', 'rad', '.4f', 'both'),
    ('theta_max_rad', 'theta max', 'rad', '.4f', 'both'),
    ('rider_max_decel_g', 'rider max deceleration', 'g', '.3f', 'both'),
    ('trolley_max_decel_g', 'trolley max deceleration', 'g', '.3f', 'both'),
    ('dissipated_work_j', 'dissipated work', 'J', '.1f', 'table'),
    ('energy_drift_rel', 'energy drift (relative)', '', '.2e', 'table'),
    ('first_device', 'first device', '', 's', 'line'),
    ('first_device_entry_speed_kmh', 'entry speed into the first device', 'km/h', '.2f',
     'both'),
    ('first_device_rider_entry_speed_kmh', '  rider', 'km/h', '.2f', 'table'),
    ('first_device_trolley_entry_speed_kmh', '  trolley', 'km/h', '.2f', 'table'),
    ('end_stop_impact_speed_kmh', 'end stop impact speed', 'km/h', '.2f', 'table'),
    ('rollback_m', 'rollback', 'm', '.2f', 'table'),
    ('rest_time_s', 'at rest from', 's', '.2f', 'both'),
    ('rest_position_m', 'at rest at', 'm', '.2f', 'both'),
    ('creep_speed_kmh', 'creep speed since at rest', 'km/h', '.3f', 'both'),
    ('landing_rest_time_s', 'at rest in the landing zone from', 's', '.2f', 'table'),
    ('final_position_m', 'final position', 'm', '.2f', 'both'),
    ('final_speed_kmh', 'final speed (trolley + rider)', 'km/h', '.3f', 'table'),
    ('rider_peak_acceleration_g', 'rider peak acceleration', 'g', '.3f', 'both'),
    ('rider_time_above_level_s', 'rider time above the level', 's', '.3f', 'table'),
    ('rider_max_onset_rate_gps', 'rider peak onset rate', 'g/s', '.2f', 'table'),
    ('lateral_swing_max_rad', 'rider max swing across the line', 'rad', '.4f', 'both'),
    ('rider_lateral_offset_max_m', 'rider max offset across the line', 'm', '.3f', 'both'),
    ('trolley_lateral_offset_max_m', 'trolley max offset across the line', 'm', '.3f',
     'table'),
    ('rider_lateral_peak_acceleration_g', 'rider peak lateral acceleration', 'g', '.3f',
     'table'),
    ('rider_lowest_z_m', 'rider lowest point (z)', 'm', '.3f', 'table'),
    ('clearance_min_m', 'least clearance to an obstacle', 'm', '.3f', 'both'),
    ('anchor_a_peak_force_n', 'upper anchor peak force (cable)', 'N', '.1f', 'table'),
    ('anchor_b_peak_force_n', 'lower anchor peak force (cable)', 'N', '.1f', 'table'),
    ('anchor_peak_force_n', 'peak anchor force', 'N', '.1f', 'line'),
    ('anchor_a_peak_y_n', 'upper anchor peak force across', 'N', '.1f', 'table'),
    ('anchor_b_peak_y_n', 'lower anchor peak force across', 'N', '.1f', 'table'),
    ('structure_a_peak_load_n', 'upper support peak load', 'N', '.1f', 'table'),
    ('structure_b_peak_load_n', 'lower support peak load', 'N', '.1f', 'table'),
    ('cable_safety_factor', 'cable safety factor', '', '.2f', 'table'),
    ('lockstep_timeouts', 'lockstep timeouts', '', 'd', 'both'),
    ('sim_time_s', 'simulated time', 's', '.3f', 'table'),
    ('wall_time_s', 'wall time', 's', '.3f', 'table'),
)


def value_text(value, fmt: str) -> str:
    """Return one figure as text: ``not reached`` for None."""
    return NOT_REACHED if value is None else format(value, fmt)


# Rows of the 3D model, shown for a run with lateral degrees of freedom only (a
# planar run holds them as zeros); the clearance only where the line has obstacles.
LATERAL = frozenset(('lateral_swing_max_rad', 'rider_lateral_offset_max_m',
                     'trolley_lateral_offset_max_m', 'rider_lateral_peak_acceleration_g',
                     'rider_lowest_z_m', 'anchor_a_peak_y_n', 'anchor_b_peak_y_n'))


def _shown(key: str, summary: dict) -> bool:
    if key in LATERAL:
        return bool(summary.get('lateral_model'))
    if key == 'clearance_min_m':
        return any(o.get('enabled') for o in (summary.get('obstacles') or {}).values())
    return True


def rows(summary: dict, where: str):
    """Yield (figure, label, unit, value) of every row for ``where`` the summary holds."""
    flat = flatten(summary)
    for key, label, unit, fmt, place in ROWS:
        if key in flat and place in (where, 'both') and _shown(key, summary):
            yield key, label, unit, fmt, flat[key]


def verdict(summary: dict) -> str:
    """Return the criteria's verdict: ``criteria pass`` or ``criteria FAIL: a, b``."""
    failed = summary.get('criteria_failed') or []
    return 'criteria pass' if not failed else 'criteria FAIL: ' + ', '.join(failed)


def table(summary: dict) -> str:
    """Return the summary as ``slide_sim simulate`` prints it, one figure a line."""
    lines = [f'  {label:<34} {value_text(value, fmt):>14} {unit}'
             for _, label, unit, fmt, value in rows(summary, 'table')]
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
    figures = []
    for _, label, unit, fmt, value in rows(summary, 'line'):
        text = value_text(value, fmt)
        figures.append(f'{label} {text}' + (f' {unit}' if unit and value is not None else ''))
    return '; '.join([head, *figures, verdict(summary)])


def values(summary: dict) -> dict[str, str]:
    """Return the one-line figures by name (dots as ``_``), in full precision (/diagnostics)."""
    return {key.replace('.', '_'): str(value) for key, _, _, _, value in rows(summary, 'line')}
