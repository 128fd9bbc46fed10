"""The wind limit of a campaign: per wind direction, the largest mean wind that every rider passes.

A spec names its wind axes (both grids)::

    wind_limit: {speed: wind.speed, direction: wind.direction}

For each direction, the limit is the largest speed of the grid such that every case at that
direction with a speed up to it passes every criterion: all riders, all the other axes, all
samples.  That is the operating limit an operator posts.  Read off the grid, so the true limit
lies between it and the next speed (``first_failure_mps``); the criteria that fail there are
named: they set the limit (``set_by`` in summary.json and the printed line).  Nothing is
assumed about the speeds above the first failure: if one of them passes again, the limit
stays below the first failure and the direction is flagged non-monotone.

* ``none``: even the lowest speed of the grid fails;
* ``beyond grid``: every speed passes, the limit is at least the grid's largest;
* ``incomplete``: a speed has cases that did not finish (an interrupted run); the limit
  stops below it.

Pure pandas and numpy; the chart is drawn by :func:`plot` (matplotlib, polar axes).
"""

import csv
from dataclasses import asdict, dataclass
import math

from slide_sim.campaign.store import replace_atomically

CSV = 'wind_limits.csv'
PNG = 'wind_limits.png'
TITLE = 'wind limit: largest mean wind at which every rider passes every criterion'
ERROR = 'error'  # named among the failed criteria when a case could not run


@dataclass(frozen=True)
class Limit:
    """The wind limit at one direction (speeds in m/s; None where there is none)."""

    direction_deg: float
    limit_mps: float | None          # the largest passing speed; None: even the lowest fails
    first_failure_mps: float | None  # the lowest failing speed; None: none fails
    failed_criteria: tuple[str, ...]  # the criteria some case fails there (and 'error')
    beyond_grid: bool = False        # every speed passes: the limit is at least limit_mps
    non_monotone: bool = False       # a speed above the first failure passes again
    incomplete: bool = False         # a speed with unfinished cases stopped the search
    passes_above: tuple[float, ...] = ()  # the speeds above the first failure that pass
    cases: int = 0                   # the cases judged at this direction
    failing: tuple = ()              # at the first failure: (axis, its failing values) pairs
    failing_cases: int = 0           # ... and how many cases fail there
    by_criterion: tuple = ()         # (criterion, its own limit in m/s or None) pairs

    @property
    def note(self) -> str:
        """Say in words what the limit is when it is not plainly a number."""
        notes = []
        if self.limit_mps is None and self.first_failure_mps is not None:
            notes.append(f'none: even the lowest speed ({self.first_failure_mps:g} m/s) fails')
        if self.beyond_grid:
            notes.append(f'beyond the grid: every speed passes, the limit is at least '
                         f'{self.limit_mps:g} m/s')
        if self.non_monotone:
            notes.append('non-monotone: ' + ', '.join(f'{v:g}' for v in self.passes_above)
                         + f' m/s pass above the first failure at {self.first_failure_mps:g}'
                         ' m/s; the limit is set below the first failure')
        if self.incomplete:
            notes.append('incomplete: unfinished cases at the next speed')
        return '; '.join(notes)

    def text(self) -> str:
        """Return the limit as an operator reads it: '6 m/s', 'at least 12 m/s', 'none'."""
        if self.limit_mps is None:
            return 'none' if self.first_failure_mps is not None else 'unknown'
        return ('at least ' if self.beyond_grid else '') + f'{self.limit_mps:g} m/s'

    def set_by(self) -> str:
        """Return what sets the limit: the criteria failing at the next speed, or why none."""
        if self.failed_criteria:
            return ', '.join(self.failed_criteria)
        if self.beyond_grid:
            return 'the grid (every speed passes)'
        return 'unfinished cases' if self.incomplete else ''

    def who(self) -> str:
        """Return which cases fail first: 'body.mass = 40, 90 (2 cases)' ('' if none)."""
        if not self.failing_cases:
            return ''
        parts = [f'{name} = ' + ', '.join(f'{v:g}' if isinstance(v, float) else str(v)
                                          for v in values) for name, values in self.failing]
        return '; '.join(parts) + f' ({self.failing_cases} case' + (
            's)' if self.failing_cases != 1 else ')')

    def as_dict(self) -> dict:
        out = asdict(self)
        out['failed_criteria'] = list(self.failed_criteria)
        out['passes_above'] = list(self.passes_above)
        out['failing'] = {name: list(values) for name, values in self.failing}
        out['by_criterion'] = dict(self.by_criterion)
        out['who_fails'] = self.who()
        out['set_by'] = self.set_by()
        out['limit'] = self.text()
        out['note'] = self.note
        return out


def limits(df, speed: str, direction: str, criteria: list[str],
           speeds=None, directions=None, others=()) -> list[Limit]:
    """Return the wind limit at each direction of a results table (see the module docstring).

    ``df`` has a column per axis, one boolean per criterion in ``criteria``, ``passed`` and
    ``error`` (the campaign's results table).  ``speeds`` and ``directions`` are the grid
    values (default: those found in ``df``); a grid point with fewer cases than the others
    of its direction's grid is unfinished.  For the axes named in ``others`` the values of
    the cases that fail first are given (``failing``): which riders fail.
    """
    import numpy as np
    speeds = sorted(set(speeds if speeds is not None else df[speed].unique()))
    directions = sorted(set(directions if directions is not None else df[direction].unique()))
    counts = df.groupby([direction, speed]).size()
    # The cases at a finished grid point (at least one: an empty point is never finished).
    full = max(int(counts.max()) if len(counts) else 0, 1)
    out = []
    for d in directions:
        at = df[df[direction] == d]
        limit, first, failed, incomplete = None, None, (), False
        failing, n_failing = (), 0
        passing_after = []
        for v in speeds:
            cell = at[at[speed] == v]
            ok = bool(len(cell)) and bool(np.all(cell['passed'].to_numpy(dtype=bool)))
            if first is None and not incomplete:
                if len(cell) and not ok:
                    first = v
                    failed = _failed(cell, criteria)
                    bad = cell[~cell['passed'].to_numpy(dtype=bool)]
                    n_failing = int(len(bad))
                    failing = tuple((name, tuple(sorted(set(bad[name].tolist()))))
                                    for name in others)
                elif len(cell) < full:
                    incomplete = True
                else:
                    limit = v
            elif first is not None and ok and len(cell) == full:
                passing_after.append(v)
        beyond = first is None and not incomplete and limit is not None
        out.append(Limit(float(d), limit, first, failed, beyond_grid=beyond,
                         non_monotone=bool(passing_after), incomplete=incomplete,
                         passes_above=tuple(passing_after), cases=int(len(at)),
                         failing=failing, failing_cases=n_failing,
                         by_criterion=_by_criterion(at, speed, speeds, criteria, full)))
    return out


def _by_criterion(at, speed: str, speeds, criteria: list[str], full: int) -> tuple:
    """Return each criterion's own limit at one direction: ``(name, m/s or None)`` pairs.

    The largest speed up to which every case passes that criterion alone (a case that did not
    run fails it; an unfinished speed stops the search): which criterion would set the limit
    if the others were met, and how far the others are from it.
    """
    import numpy as np
    out = []
    for c in criteria:
        limit = None
        for v in speeds:
            cell = at[at[speed] == v]
            if len(cell) < full:
                break
            ok = (cell['error'] == '').to_numpy() & cell[c].to_numpy(dtype=bool)
            if not np.all(ok):
                break
            limit = float(v)
        out.append((c, limit))
    return tuple(out)


def _failed(cell, criteria: list[str]) -> tuple[str, ...]:
    """Return the criteria some case of ``cell`` fails, and 'error' if one did not run."""
    ran = cell[cell['error'] == '']
    names = [c for c in criteria if not ran[c].to_numpy(dtype=bool).all()]
    if (cell['error'] != '').any():
        names.append(ERROR)
    return tuple(names)


def of_campaign(spec, df) -> list[Limit]:
    """Return the wind limits of a campaign's results (``[]`` without a wind_limit section)."""
    if not spec.wind_limit:
        return []
    by_name = {a.name: a for a in spec.axes}
    speed, direction = spec.wind_limit['speed'], spec.wind_limit['direction']
    others = [a.name for a in spec.grid_axes if a.name not in (speed, direction)]
    return limits(df, speed, direction, list(spec.criteria), by_name[speed].values,
                  by_name[direction].values, others)


def summary(spec, found: list[Limit]) -> dict:
    """Return the ``wind_limit`` entry of summary.json."""
    lowest = min((x for x in found if x.limit_mps is not None), default=None,
                 key=lambda x: x.limit_mps)
    return {'speed': spec.wind_limit['speed'], 'direction': spec.wind_limit['direction'],
            'meaning': TITLE, 'any_none': any(x.text() == 'none' for x in found),
            'lowest': None if lowest is None else {'direction_deg': lowest.direction_deg,
                                                   'limit_mps': lowest.limit_mps,
                                                   'set_by': lowest.set_by()},
            'limits': [x.as_dict() for x in found]}


def line(found: list[Limit]) -> str:
    """One line for the command's output: each direction's limit, and the lowest."""
    parts = [f'{x.direction_deg:g} deg {x.text()}' + ('*' if x.non_monotone else '')
             + (f' ({x.set_by()})' if x.set_by() else '') for x in found]
    nones = [x for x in found if x.limit_mps is None and x.first_failure_mps is not None]
    known = [x for x in found if x.limit_mps is not None]
    if nones:
        worst = 'none at ' + ', '.join(f'{x.direction_deg:g}' for x in nones) + ' deg'
    elif known:
        low = min(known, key=lambda x: x.limit_mps)
        worst = f'lowest {low.text()} at {low.direction_deg:g} deg' + (
            f', set by {low.set_by()}' if low.set_by() else '')
    else:
        worst = 'not known: the cases did not finish'
    flag = ('; * non-monotone: a higher speed passes again, the limit is below the first '
            'failure' if any(x.non_monotone for x in found) else '')
    return (f'wind limit (largest mean wind every rider passes): {worst}; '
            + ', '.join(parts) + flag)


def write_csv(found: list[Limit], path: str) -> None:
    """Write ``wind_limits.csv``: direction_deg, limit_mps, first_failure_mps, ... note.

    ``failing_cases`` says which cases fail at the first failing speed (the values of the
    other grid axes: which riders).
    """
    def write(p):
        with open(p, 'w', encoding='utf-8', newline='') as stream:
            out = csv.writer(stream)
            out.writerow(['direction_deg', 'limit_mps', 'first_failure_mps', 'failed_criteria',
                          'note', 'failing_cases'])
            for x in found:
                out.writerow([f'{x.direction_deg:g}', _num(x.limit_mps),
                              _num(x.first_failure_mps), ' '.join(x.failed_criteria), x.note,
                              x.who()])
    replace_atomically(path, write)


def _num(value) -> str:
    return '' if value is None else f'{value:g}'


def plot(spec, found: list[Limit], path: str) -> bool:
    """Draw the limits as a polar chart in the line frame, seen from above; False if none."""
    if not found:
        return False
    import numpy as np

    from slide_sim.campaign.labels import param_label, pyplot
    plt = pyplot()
    by_name = {a.name: a for a in spec.axes}
    top = max(by_name[spec.wind_limit['speed']].values)
    fig = plt.figure(figsize=(7.6, 8.0), dpi=100, layout='constrained')
    ax = fig.add_subplot(projection='polar')
    # Seen from above, the line's direction (upper -> lower support) up the page; angles
    # counter-clockwise, as wind.direction: 90 deg toward +y, the rider's left.
    ax.set_theta_zero_location('N')
    ax.set_theta_direction(1)
    rmax = top * 1.12 if top > 0 else 1.0
    ax.set_ylim(0.0, rmax)
    ordered = sorted(found, key=lambda x: x.direction_deg % 360.0)
    theta = np.radians([x.direction_deg % 360.0 for x in ordered])
    # 'none' is drawn at the centre: no wind at all is known to pass there.
    radius = np.array([0.0 if x.limit_mps is None else x.limit_mps for x in ordered])
    closed_t, closed_r = np.append(theta, theta[:1]), np.append(radius, radius[:1])
    ax.fill(closed_t, closed_r, color='tab:green', alpha=0.18, zorder=1)
    ax.plot(closed_t, closed_r, '-', color='tab:green', lw=2, zorder=2,
            label='limit: every rider passes every criterion at and below it')
    plain = [i for i, x in enumerate(ordered)
             if not (x.beyond_grid or x.non_monotone or x.limit_mps is None or x.incomplete)]
    kinds = (
        (plain, dict(marker='o', color='tab:green', ms=6), 'limit read off the grid '
         '(the next speed fails)'),
        ([i for i, x in enumerate(ordered) if x.beyond_grid],
         dict(marker='^', color='tab:blue', ms=9), f'beyond the grid: at least {top:g} m/s'),
        ([i for i, x in enumerate(ordered) if x.non_monotone],
         dict(marker='D', color='tab:orange', ms=8, mfc='none', mew=2),
         'non-monotone: a higher speed passes again (limit below the first failure)'),
        ([i for i, x in enumerate(ordered) if x.text() == 'none'],
         dict(marker='X', color='tab:red', ms=10), 'none: even the lowest speed fails'),
        ([i for i, x in enumerate(ordered) if x.incomplete],
         dict(marker='s', color='tab:gray', ms=7), 'incomplete: unfinished cases'),
    )
    for index, style, label in kinds:
        if index:
            ax.plot(theta[index], radius[index], ls='none', zorder=4, label=label, **style)
    firsts = [(t, x.first_failure_mps) for t, x in zip(theta, ordered, strict=True)
              if x.first_failure_mps is not None]
    if firsts:
        ax.plot([t for t, _ in firsts], [v for _, v in firsts], ls='none', marker='x',
                color='tab:red', ms=6, alpha=0.7, zorder=3, label='first failing speed')
    for t, r, x in zip(theta, radius, ordered, strict=True):
        # Each limit's number just inside its point, or outside one near the centre ('none'
        # and 0 are drawn there).
        label = x.text().replace(' m/s', '').replace('at least ', '>= ')
        where = r - 0.09 * rmax if r > 0.2 * rmax else r + 0.1 * rmax
        ax.text(t, where, label, ha='center', va='center', fontsize=7,
                color='darkgreen' if x.limit_mps is not None else 'tab:red', zorder=5,
                bbox=dict(boxstyle='round,pad=0.15', fc='white', ec='none', alpha=0.7))
    # The line: from the upper support behind the centre to the lower one ahead.
    ax.annotate('', xy=(0.0, rmax * 0.92), xytext=(math.pi, rmax * 0.92),
                arrowprops=dict(arrowstyle='-|>', color='0.35', lw=1.6, alpha=0.55,
                                mutation_scale=18), zorder=0)
    ax.text(math.radians(8), rmax * 0.80, 'line direction\n(upper -> lower support)',
            fontsize=7, color='0.3', ha='left')
    ax.set_xticks(np.radians(np.arange(0, 360, 30)))
    names = {0: '0°\ntailwind\n(toward the lower support)', 90: "90°\ntoward +y\n(rider's left)",
             180: '180°\nheadwind', 270: "270°\ntoward -y\n(rider's right)"}
    ax.set_xticklabels([names.get(k, f'{k}°') for k in range(0, 360, 30)], fontsize=7)
    ax.xaxis.set_tick_params(pad=22)
    ax.set_rlabel_position(202.5)   # between the headwind and 210 deg, in grey
    ax.tick_params(axis='y', labelsize=7, labelcolor='0.4')
    ax.text(math.radians(202.5), rmax * 1.0, 'm/s', fontsize=7, ha='center', color='0.4')
    ax.grid(alpha=0.4)
    ax.legend(loc='upper center', bbox_to_anchor=(0.5, -0.1), fontsize=7, frameon=False)
    speed = param_label(spec.wind_limit['speed']).split('\n')[0]
    direction = spec.wind_limit['direction']
    fig.suptitle(f'{spec.name}: {TITLE}\nradius: {speed}; angle: {direction}, the direction '
                 'the wind blows toward, line frame seen from above', fontsize=9)
    replace_atomically(path, lambda p: fig.savefig(p, format='png'))
    plt.close(fig)
    return True
