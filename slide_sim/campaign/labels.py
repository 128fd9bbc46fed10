"""Labels and the plotting backend of the campaign's charts: units, conventions, pyplot.

Shared by the report (:mod:`slide_sim.campaign.report`) and the wind limit's chart
(:mod:`slide_sim.campaign.wind_limit`), which the report writes: so they live below both.
"""

from slide_sim.core.devices import DEVICE_NAMES
from slide_sim.core.params import SPEC_BY_NAME

# The figures a designer asks a campaign's envelope for, in the order the report draws them:
# the entry speed of each device, the rider's accelerations, the stroke used, the anchor and
# support loads, the swing and the clearance, the time to come to rest. A figure that a run's
# summary does not have (yet), or that is the same in every case, is left out with a note.
# The ONE list: the summary-figure table can take it over as a "shown in the envelope" flag.
DESIGN_FIGURES = (
    *(f'devices.{d}.entry_speed_kmh' for d in DEVICE_NAMES),
    'rider_peak_acceleration_g', 'rider_max_decel_g', 'rider_max_onset_rate_gps',
    *(f'rider_accel_{axis}_{end}_g' for axis in 'xyz' for end in ('min', 'max')),
    *(f'devices.{d}.max_stroke_m' for d in DEVICE_NAMES),
    'anchor_peak_force_n', 'structure_a_peak_load_n', 'structure_b_peak_load_n',
    'swing_angle_max_rad', 'lateral_swing_max_rad', 'rider_lateral_offset_max_m',
    'clearance_min_m', 'landing_rest_time_s')
# Figures that answer no design question: never an envelope of their own.
NOT_IN_ENVELOPE = frozenset({'energy_drift_rel', 'energy_scale_j', 'integrator_steps',
                             'rejected_steps', 'wall_time_s', 'sim_time_s'})
# Series colours readable on white: no pale grey, no pale yellow.  An ordered series (a mass,
# a wind speed) takes SEQUENTIAL's dark part; a choice or a direction the distinct ones.
SEQUENTIAL = 'viridis'
SEQUENTIAL_RANGE = (0.0, 0.85)
DISTINCT = ('#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#8c564b', '#e377c2',
            '#17becf', '#000000', '#7f3b08', '#1b7837', '#542788')

# Units by the suffix of a summary figure's name (the summary's naming convention).
UNITS = (('_kmh', 'km/h'), ('_gps', 'g/s'), ('_g', 'g'), ('_s', 's'), ('_m', 'm'),
         ('_n', 'N'), ('_j', 'J'), ('_kg', 'kg'), ('_rad', 'rad'), ('_rel', 'relative'),
         ('safety_factor', '1'))
# What a parameter axis means beyond its unit: the sign conventions.
CONVENTIONS = {'resistance.wind_speed': '+ tailwind toward the lower support, - headwind'}


def unit_of(figure: str) -> str:
    """Return the unit of a summary figure, from its name's suffix ('' if it has none)."""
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
