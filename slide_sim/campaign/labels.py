"""Labels and the plotting backend of the campaign's charts: units, conventions, pyplot.

Shared by the report (:mod:`slide_sim.campaign.report`) and the wind limit's chart
(:mod:`slide_sim.campaign.wind_limit`), which the report writes: so they live below both.
"""

from slide_sim.core import figures
from slide_sim.core.devices import DEVICE_NAMES
from slide_sim.core.params import SPEC_BY_NAME

# The figures a designer asks a campaign's envelope for, in the figure table's order: those
# it shows in the ``envelope`` (core/figures.py; per device for each device). A figure a run's
# summary does not have, or that is the same in every case, is left out with a note.
DESIGN_FIGURES = tuple(key for f in figures.shown('envelope') for key in (
    [f.key.format(item=d) for d in DEVICE_NAMES] if f.per == 'device' else [f.key]))
# Figures that answer no design question (the run's own bookkeeping): never an envelope.
NOT_IN_ENVELOPE = frozenset(f.key for f in figures.FIGURES if f.body == 'run')
# Series colours readable on white: no pale grey, no pale yellow.  An ordered series (a mass,
# a wind speed) takes SEQUENTIAL's dark part; a choice or a direction the distinct ones.
SEQUENTIAL = 'viridis'
SEQUENTIAL_RANGE = (0.0, 0.85)
DISTINCT = ('#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#8c564b', '#e377c2',
            '#17becf', '#000000', '#7f3b08', '#1b7837', '#542788')

# Units by the suffix of a name, for a column the figure table does not hold.
UNITS = (('_kmh', 'km/h'), ('_gps', 'g/s'), ('_g', 'g'), ('_s', 's'), ('_m', 'm'),
         ('_n', 'N'), ('_j', 'J'), ('_kg', 'kg'), ('_rad', 'rad'), ('_rel', 'relative'),
         ('safety_factor', '1'))
# What a parameter axis means beyond its unit: the sign conventions.
CONVENTIONS = {'resistance.wind_speed': '+ tailwind toward the lower support, - headwind'}


def unit_of(figure: str) -> str:
    """Return the unit of a summary figure: the figure table's, else by its name's suffix."""
    row = figures.figure_of(figure)
    if row is not None:
        return row.unit
    for suffix, unit in UNITS:
        if figure.endswith(suffix):
            return unit
    return ''


def figure_label(figure: str) -> str:
    """Return an axis label for a summary figure: its name, its body and its unit."""
    unit = unit_of(figure)
    leaf = figure.rsplit('.', 1)[-1]
    body = ''
    if unit == 'km/h' and not leaf.startswith(('rider_', 'trolley_', 'first_device_rider',
                                               'first_device_trolley')):
        body = '\n(trolley + rider centre of mass)'
    return figure + (f' [{unit}]' if unit else '') + body


def param_label(name: str) -> str:
    """Return an axis label for a parameter axis: name, unit and sign convention."""
    spec = SPEC_BY_NAME.get(name)
    unit = spec.unit if spec is not None and spec.unit not in ('', '1') else ''
    label = name + (f' [{unit}]' if unit else '')
    if name in CONVENTIONS:
        label += f'\n({CONVENTIONS[name]})'
    return label


def series_colours(n: int, ordered: bool) -> list:
    """Return ``n`` colours readable on white: sequential for an ordered series."""
    if not ordered or n <= 1:
        return [DISTINCT[k % len(DISTINCT)] for k in range(n)]
    from matplotlib import colormaps
    cmap = colormaps[SEQUENTIAL]
    lo, hi = SEQUENTIAL_RANGE
    return [cmap(lo + (hi - lo) * k / (n - 1)) for k in range(n)]


def pyplot():
    """Return matplotlib.pyplot on the Agg backend (files only, no display)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    return plt
