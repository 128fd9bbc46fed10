"""``slide_sim report``: summarise, tabulate and plot recorded runs (:mod:`slide_sim.analysis`)."""

import math
import os
import sys

from slide_sim import summary_text
from slide_sim.cli.common import json_line, output_folder, refuse_same_file, writable_folder
from slide_sim.core.loads import passed_support_warning
from slide_sim.core.params import ParameterError
from slide_sim.recording.recorder import RecordingError
from slide_sim.summary_text import NOT_REACHED

# The table of `slide_sim report`, from the recorded states (slide_sim.analysis).
REPORT_ROWS = (
    ('complete', 'file complete', '', ''),
    ('lost_messages', 'messages lost (damaged chunks)', '', 'd'),
    ('sim_time_s', 'simulated time', 's', '.3f'),
    ('arrival_time_s', 'arrival at the lower support', 's', '.3f'),
    ('arrival_speed_kmh', 'arrival speed (trolley + rider)', 'km/h', '.2f'),
    ('passed_support.time_s', 'passed a support at', 's', '.3f'),
    ('passed_support.speed_kmh', 'passed a support at speed', 'km/h', '.2f'),
    ('max_speed_kmh', 'max speed (trolley + rider)', 'km/h', '.2f'),
    ('rider_max_speed_kmh', 'rider max speed', 'km/h', '.2f'),
    ('trolley_max_speed_kmh', 'trolley max speed', 'km/h', '.2f'),
    ('rider_max_decel_g', 'rider max deceleration', 'g', '.3f'),
    ('rider_max_decel_before_arrival_g', 'rider max decel. before arrival', 'g', '.3f'),
    ('trolley_max_decel_g', 'trolley max deceleration', 'g', '.3f'),
    ('max_tension_n', 'max tension', 'N', '.1f'),
    ('cable_breaking_load_n', 'cable breaking load', 'N', '.0f'),
    ('cable_safety_factor', 'cable safety factor', '', '.2f'),
    ('max_sag_m', 'max f', 'm', '.3f'),
    ('max_sag_below_chord_m', 'max sag below chord', 'm', '.3f'),
    ('theta_min_rad', 'theta min', 'rad', '.4f'),
    ('theta_max_rad', 'theta max', 'rad', '.4f'),
    ('braking_distance_m', 'braking distance', 'm', '.2f'),
    ('dissipated_work_j', 'dissipated work', 'J', '.1f'),
    ('energy_balance_rel', 'energy balance residual', '', '.2e'),
    # Of a 3D run only: a row no run holds is left out.
    ('lateral_swing_max_rad', 'rider max swing across the line', 'rad', '.4f'),
    ('rider_lateral_offset_max_m', 'rider max offset across the line', 'm', '.3f'),
    ('trolley_lateral_offset_max_m', 'trolley max offset across', 'm', '.3f'),
    ('wind_max_mps', 'strongest wind met by the rider', 'm/s', '.2f'),
)
OPTIONAL_REPORT_ROWS = summary_text.LATERAL | {'wind_max_mps'}


def add_parser(sub) -> None:
    rpt = sub.add_parser('report', help='summarise, tabulate and plot recorded runs')
    rpt.add_argument('runs', nargs='+', metavar='RUN.mcap')
    rpt.add_argument('--json', action='store_true', help='print one JSON object per run')
    rpt.add_argument('--plot', metavar='OUT.png', help="draw the paper's figures (matplotlib)")
    rpt.add_argument('--csv', metavar='DIR', help='write one CSV per run and topic')
    rpt.add_argument('--breaking-load', type=float, metavar='N',
                     help='cable breaking load, for the safety factor')
    rpt.set_defaults(handler=run)


def _cell(value, fmt: str) -> str:
    if value is None:
        return NOT_REACHED
    if isinstance(value, bool):
        return 'yes' if value else 'NO'
    return format(value, fmt)


def _plot_path(path: str, inputs) -> None:
    from slide_sim.analysis.plots import formats
    ext = os.path.splitext(path)[1].lstrip('.').lower()
    allowed = formats()
    if ext not in allowed:
        raise ParameterError('--plot', path, 'a file name ending in one of .'
                             + ', .'.join(allowed))
    if os.path.isdir(path):
        raise ParameterError('--plot', path, 'a file name (this is a folder)')
    refuse_same_file(path, inputs)
    writable_folder('--plot', os.path.dirname(path))


def csv_stems(paths) -> list[str]:
    """One distinct file-name stem per run: the file name, or more of its path if needed.

    ``r1/run.mcap r2/run.mcap`` -> ``r1_run``, ``r2_run``, so no run's CSV replaces another's.
    """
    def stem(path, depth):
        parts = os.path.normpath(os.path.abspath(path)).split(os.sep)[-depth:]
        parts[-1] = os.path.splitext(parts[-1])[0]
        return '_'.join(p for p in parts if p)
    stems = [stem(p, 1) for p in paths]
    depth = 1
    while len(set(stems)) < len(stems) and depth < 64:
        depth += 1
        stems = [stem(p, depth) if stems.count(s) > 1 else s
                 for p, s in zip(paths, stems, strict=True)]
    seen: dict[str, int] = {}
    out = []
    for s in stems:  # the same file given twice
        seen[s] = seen.get(s, 0) + 1
        out.append(s if seen[s] == 1 else f'{s}_{seen[s]}')
    return out


def _write_csv(runs, folder: str) -> None:
    for recorded, stem in zip(runs, csv_stems([r.path for r in runs]), strict=True):
        for topic, series in recorded.topics.items():
            name = os.path.join(folder, f'{stem}_{topic.strip("/").replace("/", "_")}.csv')
            keys = list(series)
            tmp = name + '.tmp'
            try:
                with open(tmp, 'w', encoding='utf-8') as out:
                    out.write(','.join(keys) + '\n')
                    for row in zip(*(series[k] for k in keys), strict=True):
                        out.write(','.join(repr(float(v)) for v in row) + '\n')
                os.replace(tmp, name)
            except OSError as exc:
                raise RecordingError(f'--csv {folder}: writing {name} failed: {exc}') from None


def _print_table(runs) -> None:
    from slide_sim.core.criteria import flatten
    names = [os.path.basename(r.path) for r in runs]
    width = max(16, *(len(n) for n in names))
    print(f'{"":<36}' + ''.join(f'{n:>{width + 2}}' for n in names))
    flats = [flatten(r.summary) for r in runs]
    for key, label, unit, fmt in REPORT_ROWS:
        if key in OPTIONAL_REPORT_ROWS and not any(key in f for f in flats):
            continue
        cells = ''.join(f'{_cell(f[key], fmt) if key in f else "planar":>{width + 2}}'
                        if key in OPTIONAL_REPORT_ROWS else
                        f'{_cell(f.get(key), fmt):>{width + 2}}' for f in flats)
        print(f'{label + (f" [{unit}]" if unit else ""):<36}{cells}')


def run(args) -> int:
    from slide_sim import analysis
    load = args.breaking_load
    if load is not None and not (math.isfinite(load) and load > 0.0):
        raise ParameterError('--breaking-load', load, "a finite force > 0 N (the cable's "
                             'minimum breaking load)')
    # Every output is checked before the files are read, and written before the table is
    # printed: a reader that stops early (| head) cannot cost a CSV or the plot.
    if args.csv:
        output_folder(args.csv, '--csv', 'the CSV files')
    if args.plot:
        _plot_path(args.plot, args.runs)
    runs = []
    for path in args.runs:
        recorded = analysis.load(path, breaking_load=load)
        if recorded.problem:
            print(f'slide_sim: warning: {path}: {recorded.problem}; using what it holds',
                  file=sys.stderr)
        warning = passed_support_warning(recorded.summary)
        if warning:
            print(f'slide_sim: warning: {recorded.path}: {warning}', file=sys.stderr)
        runs.append(recorded)
    if args.csv:
        _write_csv(runs, args.csv)
    if args.plot:
        from slide_sim.analysis.plots import plot_runs
        try:
            plot_runs(runs, args.plot)
        except OSError as exc:
            raise RecordingError(f'--plot {args.plot}: {exc}') from None
        print(f'plot written to {args.plot}', file=sys.stderr)
    if args.json:
        for recorded in runs:
            print(json_line(recorded.summary))
    else:
        _print_table(runs)
    return 0
