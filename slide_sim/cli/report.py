"""``slide_sim report``: summarise, tabulate and plot recorded runs (:mod:`slide_sim.analysis`)."""

import math
import os
import sys

from slide_sim.cli.common import json_line, output_folder, refuse_same_file, writable_folder
from slide_sim.core import figures
from slide_sim.core.loads import passed_support_warning
from slide_sim.core.params import ParameterError
from slide_sim.recording.recorder import RecordingError


def add_parser(sub) -> None:
    rpt = sub.add_parser('report', help='summarise, tabulate and plot recorded runs')
    rpt.add_argument('runs', nargs='+', metavar='RUN.mcap')
    rpt.add_argument('--json', action='store_true', help='print one JSON object per run')
    rpt.add_argument('--plot', metavar='OUT.png', help="draw the paper's figures (matplotlib)")
    rpt.add_argument('--csv', metavar='DIR', help='write one CSV per run and topic')
    rpt.add_argument('--breaking-load', type=float, metavar='N',
                     help='cable breaking load, for the safety factor')
    rpt.set_defaults(handler=run)


def _cell(value, f: figures.Figure) -> str:
    if value is None:
        return f.missing
    if isinstance(value, bool):
        return 'yes' if value else 'NO'
    return format(value, f.fmt)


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
    """Print the runs side by side, one row per figure the table shows in the ``report``.

    A row of the 3D model only (``when``) is left out when no run has it, and reads
    ``planar`` for a run without it.
    """
    from slide_sim.core.criteria import flatten
    # A run of several riders: a column per rider, and the line's rows after the table.
    columns = [(r, f'{os.path.basename(r.path)}' + (f' #{i}' if r.riders else ''), one)
               for r in runs for i, one in enumerate(r.riders or [r])]
    names = [name for _, name, _ in columns]
    width = max(16, *(len(n) for n in names))
    print(f'{"":<36}' + ''.join(f'{n:>{width + 2}}' for n in names))
    flats = [flatten(one.summary) for _, _, one in columns]
    for f in figures.shown('report'):
        if f.when and not any(f.key in flat for flat in flats):
            continue
        cells = ''.join(f'{_cell(flat[f.key], f) if f.key in flat else "planar":>{width + 2}}'
                        if f.when else f'{_cell(flat.get(f.key), f):>{width + 2}}'
                        for flat in flats)
        print(f'{f.label + (f" [{f.unit}]" if f.unit else ""):<36}{cells}')
    if any(r.riders for r in runs):
        for label, key, fmt in LINE_ROWS:
            cells = ''.join(f'{_line_cell(r, key, fmt):>{width + 2}}' for r, _, _ in columns)
            print(f'{label:<36}{cells}')


# The line's rows of a run of several riders: (label, summary key, format).
LINE_ROWS = (('line: riders', 'rider_count', 'd'),
             ('line: min gap between riders [m]', 'min_gap_m', '.2f'),
             ('line: max tension [kN]', 'max_tension_n', '.2f'),
             ('line: cable safety factor', 'cable_safety_factor', '.2f'))


def _line_cell(run, key: str, fmt: str) -> str:
    if not run.riders:
        return '-'
    value = run.summary.get(key)
    if value is None:
        return 'n/a'
    return format(value / 1e3 if key == 'max_tension_n' else value, fmt)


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
        for i, one in enumerate(recorded.riders or [recorded]):
            warning = passed_support_warning(one.summary)
            if warning:
                who = f' rider {i}' if recorded.riders else ''
                print(f'slide_sim: warning: {recorded.path}{who}: {warning}', file=sys.stderr)
        runs.append(recorded)
    if args.csv:
        _write_csv(runs, args.csv)
    if args.plot:
        from slide_sim.analysis.plots import plot_runs
        try:
            plot_runs([one for r in runs for one in (r.riders or [r])], args.plot)
        except OSError as exc:
            raise RecordingError(f'--plot {args.plot}: {exc}') from None
        print(f'plot written to {args.plot}', file=sys.stderr)
    if args.json:
        for recorded in runs:
            print(json_line(recorded.summary))
    else:
        _print_table(runs)
    return 0
