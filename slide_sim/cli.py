"""The ``slide_sim`` command: simulate, report, recover, scenarios, campaign, calibrate.

``simulate`` drives the core's run loop (:class:`slide_sim.core.run.Run`) without a node or
DDS; with ``--out`` or ``--from-recording`` it also needs the ROS message packages (the files
hold ROS messages), not a running ROS graph.
"""

import argparse
import gc
import json
import math
import os
import sys
import tempfile
import time

from slide_sim import summary_text
from slide_sim.core import scenarios
from slide_sim.core.initial_conditions import InitialConditionError
from slide_sim.core.loads import passed_support_warning
from slide_sim.core.params import ParameterError
from slide_sim.core.params_file import params_from_sources
from slide_sim.core.run import Run
from slide_sim.core.units import EXIT_BAD_INPUT, EXIT_FAILED
from slide_sim.recording.bag import BagError
from slide_sim.recording.recorder import RecordingError
from slide_sim.summary_text import NOT_REACHED  # what a missing figure reads as


def format_summary(summary: dict) -> str:
    """Format a run summary as a human-readable table (:func:`slide_sim.summary_text.table`)."""
    return summary_text.table(summary)


def _refuse_same_file(out: str | None, inputs) -> None:
    """Refuse an output path that names one of the inputs (never overwrite an input)."""
    if not out:
        return
    for source in inputs:
        try:
            same = os.path.exists(out) and os.path.samefile(out, source)
        except OSError:
            same = False
        if same:
            raise ParameterError('--out', out, f'a new file, not the input {source} (an input '
                                 'is never overwritten)')


def _simulate(args) -> int:
    start = time.perf_counter()
    extra = {}
    if args.clearance:
        _csv_folder(args.clearance, '--clearance')
    if args.from_recording:
        from slide_sim.recording.headless import reproduce
        if args.config or args.set or args.duration is not None or args.stop_on_arrival:
            raise ParameterError('--from-recording', args.from_recording,
                                 'alone (with --out and --json): the recording holds the '
                                 'parameters, the duration and the commands')
        _refuse_same_file(args.out, [args.from_recording])
        result = reproduce(args.from_recording, args.out)
        path = args.from_recording
        run = result.run
        extra = {'reproduced_steps': result.steps, 'recorded_states': result.recorded,
                 'compared_states': result.compared, 'identical_states': result.identical,
                 'matches_recording': result.matches, 'mismatch': result.mismatch()}
        for note in [result.problem, *result.notes]:
            if note:
                print(f'slide_sim: warning: {args.from_recording}: {note}', file=sys.stderr)
        for why in extra['mismatch']:
            print(f'slide_sim: warning: does not match the recording: {why}', file=sys.stderr)
    else:
        if not args.config:
            raise ParameterError('CONFIG', None, 'a params file or a shipped scenario name '
                                 '(or --from-recording RUN.mcap)')
        path = scenarios.resolve(args.config)
        _refuse_same_file(args.out, [path])
        if args.duration is not None and not (args.duration > 0.0
                                              and math.isfinite(args.duration)):
            raise ParameterError('--duration', args.duration,
                                 'a finite time > 0 s (sim.duration = 0 means "until '
                                 'shutdown", which only the node supports)')
        # The flags are assignments like --set, so the joint checks see the final values
        # (--duration 1 at sim.rate 0.001 is 0 steps, refused as such).
        sets = list(args.set or [])
        if args.duration is not None:
            sets.append(f'sim.duration={args.duration!r}')
        if args.stop_on_arrival:
            sets.append('sim.stop_on_arrival=true')
        params = params_from_sources([path], sets)
        if not params['sim.duration'] > 0.0:
            raise ParameterError('--duration', params['sim.duration'],
                                 'a finite time > 0 s (sim.duration = 0 means "until '
                                 'shutdown", which only the node supports)')
        if args.out:
            from slide_sim.recording.headless import record_run
            result = record_run(params, args.out)
            run = result.run
        else:
            run = Run(params).run_to_end()
    if args.out:
        if result.recording_error:
            print(f'slide_sim: error: {result.recording_error}', file=sys.stderr)
            return EXIT_FAILED
        extra['out'] = result.path
    summary = run.summary()
    summary['wall_time_s'] = time.perf_counter() - start
    summary['config'] = path
    summary.update(extra)
    warning = passed_support_warning(summary)
    if warning:
        print(f'slide_sim: warning: {warning}', file=sys.stderr)
    if args.clearance:
        from slide_sim.analysis import clearance
        title = (f"The rider's clearance envelope: {os.path.basename(path)}, "
                 f"m = {run.params['body.mass']:g} kg, wind {run.params['wind.speed']:g} m/s "
                 f"toward {run.params['wind.direction']:g} deg")
        try:
            written = clearance.write(run.sim.clearance_envelope(), run.params, summary,
                                      args.clearance, title)
        except (OSError, RuntimeError) as exc:
            print(f'slide_sim: error: --clearance {args.clearance}: {exc}', file=sys.stderr)
            return EXIT_FAILED
        summary['clearance_files'] = written
        print('clearance envelope written to ' + ', '.join(written), file=sys.stderr)
    if args.json:
        print(_json_line(summary))
    else:
        print(f'slide_sim simulate {path}')
        print(format_summary(summary))
        if 'reproduced_steps' in extra:
            verdict = ('matches the recording' if extra['matches_recording']
                       else 'does NOT match the recording')
            print(f'  reproduced {extra["reproduced_steps"]} steps; '
                  f'{extra["identical_states"]} of {extra["recorded_states"]} recorded trolley '
                  f'poses identical to the bit: {verdict}')
        if 'out' in extra:
            print(f'  recorded to {extra["out"]}')
    return 0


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
    # Of a 3D run only (issue 20): a row no run holds is left out.
    ('lateral_swing_max_rad', 'rider max swing across the line', 'rad', '.4f'),
    ('rider_lateral_offset_max_m', 'rider max offset across the line', 'm', '.3f'),
    ('trolley_lateral_offset_max_m', 'trolley max offset across', 'm', '.3f'),
    ('wind_max_mps', 'strongest wind met by the rider', 'm/s', '.2f'),
)
OPTIONAL_REPORT_ROWS = summary_text.LATERAL | {'wind_max_mps'}


def _cell(value, fmt: str) -> str:
    if value is None:
        return NOT_REACHED
    if isinstance(value, bool):
        return 'yes' if value else 'NO'
    return format(value, fmt)


def _json_line(summary: dict) -> str:
    """One JSON object; a non-finite number (no JSON token) is written as null."""
    def clean(value):
        if isinstance(value, float) and not math.isfinite(value):
            return None
        if isinstance(value, dict):
            return {k: clean(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [clean(v) for v in value]
        return value
    return json.dumps(clean(summary), allow_nan=False)


def _writable_folder(flag: str, folder: str) -> None:
    """Refuse a folder that cannot take new files, before any work is done."""
    folder = folder or '.'
    if not os.path.isdir(folder):
        what = 'a file' if os.path.exists(folder) else 'missing'
        raise ParameterError(flag, folder, f'a folder that exists or can be made (this is {what})')
    try:  # a real try: root passes os.access() on a read-only file system
        fd, probe = tempfile.mkstemp(dir=folder, prefix='.slide_sim-probe-')
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ParameterError(flag, folder, f'a folder you can write to ({exc.strerror})'
                             ) from None


def _csv_folder(folder: str, flag: str = '--csv') -> None:
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise ParameterError(flag, folder, 'a folder for the CSV files (this is a file)')
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as exc:
        raise ParameterError(flag, folder, f'a folder that can be made ({exc.strerror})'
                             ) from None
    _writable_folder(flag, folder)


def _plot_path(path: str, inputs) -> None:
    from slide_sim.analysis.plots import formats
    ext = os.path.splitext(path)[1].lstrip('.').lower()
    allowed = formats()
    if ext not in allowed:
        raise ParameterError('--plot', path, 'a file name ending in one of .'
                             + ', .'.join(allowed))
    if os.path.isdir(path):
        raise ParameterError('--plot', path, 'a file name (this is a folder)')
    _refuse_same_file(path, inputs)
    _writable_folder('--plot', os.path.dirname(path))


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
    for run, stem in zip(runs, csv_stems([r.path for r in runs]), strict=True):
        for topic, series in run.topics.items():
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


def _report(args) -> int:
    from slide_sim import analysis
    load = args.breaking_load
    if load is not None and not (math.isfinite(load) and load > 0.0):
        raise ParameterError('--breaking-load', load, "a finite force > 0 N (the cable's "
                             'minimum breaking load)')
    # Every output is checked before the files are read, and written before the table is
    # printed: a reader that stops early (| head) cannot cost a CSV or the plot.
    if args.csv:
        _csv_folder(args.csv)
    if args.plot:
        _plot_path(args.plot, args.runs)
    runs = []
    for path in args.runs:
        run = analysis.load(path, breaking_load=load)
        if run.problem:
            print(f'slide_sim: warning: {path}: {run.problem}; using what it holds',
                  file=sys.stderr)
        warning = passed_support_warning(run.summary)
        if warning:
            print(f'slide_sim: warning: {run.path}: {warning}', file=sys.stderr)
        runs.append(run)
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
        for run in runs:
            print(_json_line(run.summary))
    else:
        names = [os.path.basename(r.path) for r in runs]
        width = max(16, *(len(n) for n in names))
        print(f'{"":<36}' + ''.join(f'{n:>{width + 2}}' for n in names))
        from slide_sim.core.criteria import flatten
        flats = [flatten(r.summary) for r in runs]
        for key, label, unit, fmt in REPORT_ROWS:
            if key in OPTIONAL_REPORT_ROWS and not any(key in f for f in flats):
                continue
            cells = ''.join(f'{_cell(f[key], fmt) if key in f else "planar":>{width + 2}}'
                            if key in OPTIONAL_REPORT_ROWS else
                            f'{_cell(f.get(key), fmt):>{width + 2}}' for f in flats)
            print(f'{label + (f" [{unit}]" if unit else ""):<36}{cells}')
    return 0


def _recover(args) -> int:
    from slide_sim.recording.recover import recover
    result = recover(args.broken, args.out)
    print('\n'.join(result.lines()))
    return 0


def _scenarios(args) -> int:
    for name, path in scenarios.list_scenarios():
        print(f'{name:<24} {scenarios.first_line(path)}')
        if args.paths:
            print(f'{"":<24} {path}')
    return 0


def _campaign(args) -> int:
    """``slide_sim campaign``: run a design campaign, or re-run one of its cases recorded."""
    from slide_sim.campaign.runner import sigint_once
    with sigint_once(hold_after=True):  # a Ctrl-C after the first is held until the exit
        return _campaign_command(args)


def _campaign_command(args) -> int:
    from slide_sim import campaign
    try:
        spec = campaign.load(args.spec)
        if args.rerun:
            if not args.out or not args.out.endswith('.mcap'):
                raise campaign.SpecError('--rerun CASE_ID needs --out CASE.mcap')
            summary = campaign.rerun(spec, args.rerun, args.out)
            print(json.dumps(summary))
            return 0
        if not args.out:
            raise campaign.SpecError('--out DIR: the folder for the results is required')
        if args.dask and not (args.dask == 'local' or args.dask.startswith(('tcp://', 'tls://'))):
            raise campaign.SpecError(f'--dask {args.dask!r}: allowed is local or '
                                     'tcp://HOST:PORT')
        if args.serial and args.dask:
            raise campaign.SpecError('--serial and --dask: choose one')
        if args.batch_size is not None and args.batch_size < 1:
            raise campaign.SpecError(f'--batch-size {args.batch_size}: allowed is >= 1')
        if spec.n_cases > 100_000:
            print(f'slide_sim: {spec.n_cases} cases: checking each before the first ride '
                  f'(about {spec.n_cases * 1.5e-4:.0f} s here)', file=sys.stderr)
        result = campaign.run(spec, args.out, workers=args.workers, dask=args.dask,
                              serial=args.serial, batch=args.batch_size, replace=args.replace)
    except campaign.SpecError as exc:
        print(f'slide_sim: error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    if result.replaced:
        print(f'slide_sim: the results found in {args.out} were moved into {result.replaced}',
              file=sys.stderr)
    if result.damaged_lines:
        print(f'slide_sim: warning: {os.path.join(args.out, "cases.jsonl")}: '
              f'{result.damaged_lines} damaged line(s) skipped; their cases ran again',
              file=sys.stderr)
    s = result.summary
    rate = '-' if s['pass_rate'] is None else f'{100 * s["pass_rate"]:.1f} %'
    print(f'slide_sim campaign {spec.name}: {s["finished"]} of {s["cases"]} cases '
          f'({result.ran} run now, {result.skipped} already done) in {result.seconds:.1f} s '
          f'on {s["executor"]}; {s["passed"]} pass every criterion ({rate})')
    for name, c in s['criteria'].items():
        worst = c['worst']
        verdict = 'all pass' if worst is None else (
            f'worst {NOT_REACHED if worst["value"] is None else format(worst["value"], ".4g")} '
            f'({worst["case_id"]})')
        print(f'  {name:<30} {c["rule"]:<44} pass {100 * (c["pass_rate"] or 0):5.1f} %  '
              + verdict)
    wind = ''
    if s.get('wind_limit'):
        from slide_sim.campaign import wind_limit
        print('  ' + wind_limit.line(wind_limit.of_campaign(spec, result.table)))
        wind = f', {wind_limit.CSV}, {wind_limit.PNG}'
    print(f'  results in {os.path.join(args.out, "results.parquet")}, .csv, failures.csv, '
          'summary.json, report.html' + wind)
    if result.interrupted:
        print('slide_sim: interrupted: everything finished is kept; run the same command '
              'again to resume', file=sys.stderr)
        return 130
    return 0


def _calibrate(args) -> int:
    """``slide_sim calibrate``: fit parameters of a line to its measured speed tests."""
    from slide_sim.calibrate import CalibrationError, calibrate
    from slide_sim.calibrate.fit import FitError
    start = time.perf_counter()
    try:
        if args.workers is not None:
            from slide_sim.campaign.execute import check_workers
            check_workers(args.workers, CalibrationError)
        bounds = {}
        for text in args.bound or []:
            name, sep, rng = text.partition('=')
            low, colon, high = rng.partition(':')
            try:
                bounds[name.strip()] = (float(low), float(high))
            except ValueError:
                colon = ''
            if not sep or not colon:
                raise CalibrationError(f'--bound {text!r}: allowed is NAME=LOW:HIGH, e.g. '
                                       'resistance.rolling=0:0.05')
        result = calibrate(args.line, args.rides, args.fit, args.out, bounds=bounds,
                           loss=args.loss, f_scale=args.f_scale, rate=args.rate,
                           workers=args.workers, serial=args.serial, body=args.body)
    except CalibrationError as exc:
        print(f'slide_sim: error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    except FitError as exc:
        print(f'slide_sim: error: {exc}', file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print('slide_sim: interrupted: nothing was written', file=sys.stderr)
        return 130
    fit = result.result
    for ride in result.rides:
        for note in ride.notes:
            print(f'slide_sim: note: ride {ride.name!r}: {note}', file=sys.stderr)
    print(f'slide_sim calibrate {os.path.basename(result.line)}: {len(result.rides)} rides, '
          f'{fit.points} points, {fit.nfev} evaluations ({fit.simulations} ride simulations'
          f'{", on a process pool" if fit.parallel else ""}) in '
          f'{time.perf_counter() - start:.1f} s')
    for name in fit.names:
        iv = fit.intervals[name]
        text = 'no interval' if iv is None else f'95 % [{iv[0]:.5g}, {iv[1]:.5g}]'
        print(f'  {name:<28} {fit.values[name]:<12.6g} {text:<32} (line: '
              f'{fit.initial[name]:.6g})')
    for i in range(len(fit.names)):
        for j in range(i + 1, len(fit.names)):
            c = fit.correlation[i][j]
            print(f'  correlation {fit.names[i]} / {fit.names[j]}: '
                  + ('-' if c is None else f'{c:+.3f}'))
    for r in fit.residuals:
        print(f'  {r["ride"]:<28} {r["points"]:>5} points  rms {r["rms_m_s"]:.3f} m/s  bias '
              f'{r["bias_m_s"]:+.3f} m/s')
    for statement in fit.statements:
        print(f'  {statement}')
    print(f'  written: {result.files["calibrated"]}, {result.files["fit"]}, '
          f'{result.files["report"]}')
    return 0


def _add_calibrate(sub) -> None:
    from slide_sim.calibrate.fit import LOSSES
    from slide_sim.calibrate.trace import DEFAULT_RATE
    cal = sub.add_parser('calibrate', help='fit resistance, drag (or other parameters) of a '
                         'line to its measured speed tests; write the calibrated line')
    cal.add_argument('line', metavar='LINE.yaml', help='the line: a params file or a shipped '
                     'scenario name')
    cal.add_argument('rides', nargs='+', metavar='RIDES.yaml',
                     help='the rides: files (CSV, GPX, MCAP) with what is known about each '
                     '(see README, "Calibration")')
    cal.add_argument('--fit', required=True, metavar='NAME[,NAME...]',
                     help='the parameters to fit, e.g. resistance.rolling,resistance.drag_area')
    cal.add_argument('--out', required=True, metavar='DIR',
                     help='folder for calibrated.yaml, fit.json, report.html and plots/')
    cal.add_argument('--bound', action='append', metavar='NAME=LOW:HIGH',
                     help="a fitted parameter's range (default: its declared range)")
    cal.add_argument('--loss', default='linear', choices=LOSSES,
                     help='least-squares loss; a robust one lowers the weight of outliers')
    cal.add_argument('--f-scale', type=float, default=1.0, metavar='M/S',
                     help='residual at which a robust loss starts to discount (default 1)')
    cal.add_argument('--body', default='rider', choices=('rider', 'trolley'),
                     help='what a ride measured unless it says (default: the rider, its '
                     'centre of mass, as a radar gun or a GPS on the rider does)')
    cal.add_argument('--rate', type=float, default=DEFAULT_RATE, metavar='HZ',
                     help=f'ticks per simulated second sampled (default {DEFAULT_RATE:g})')
    cal.add_argument('--workers', type=int, metavar='N',
                     help='worker processes (default: every core, where a pool pays)')
    cal.add_argument('--serial', action='store_true', help='run every ride in this process')
    cal.set_defaults(handler=_calibrate)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='slide_sim', description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest='command', required=True)
    sim = sub.add_parser('simulate', help='run a scenario headless, as fast as possible')
    sim.add_argument('config', nargs='?',
                     help='a ROS 2 params file, or a shipped scenario name')
    sim.add_argument('--set', action='append', metavar='NAME=VALUE',
                     help='override a parameter, e.g. --set body.mass=80 (repeatable)')
    sim.add_argument('--duration', type=float, help='simulated seconds (default: sim.duration)')
    sim.add_argument('--stop-on-arrival', action='store_true',
                     help='end the run when the trolley reaches the lower support')
    sim.add_argument('--json', action='store_true',
                     help='print the summary as one JSON object on the last line')
    sim.add_argument('--out', metavar='RUN.mcap',
                     help='record every step to this MCAP file, as the node records')
    sim.add_argument('--clearance', metavar='DIR',
                     help="write the rider's clearance envelope (min/max y and z of the "
                          'centre of mass along the line) to DIR/clearance.csv and '
                          'DIR/clearance.png')
    sim.add_argument('--from-recording', metavar='RUN.mcap',
                     help='re-run a recorded run from its file: its parameters, commands and '
                          'parameter changes; reports whether every state matches')
    sim.set_defaults(handler=_simulate)
    rpt = sub.add_parser('report', help='summarise, tabulate and plot recorded runs')
    rpt.add_argument('runs', nargs='+', metavar='RUN.mcap')
    rpt.add_argument('--json', action='store_true', help='print one JSON object per run')
    rpt.add_argument('--plot', metavar='OUT.png', help="draw the paper's figures (matplotlib)")
    rpt.add_argument('--csv', metavar='DIR', help='write one CSV per run and topic')
    rpt.add_argument('--breaking-load', type=float, metavar='N',
                     help='cable breaking load, for the safety factor')
    rpt.set_defaults(handler=_report)
    rec = sub.add_parser('recover', help='rewrite a recording cut short (kill -9) into a '
                         'complete, indexed MCAP file')
    rec.add_argument('broken', metavar='BROKEN.mcap')
    rec.add_argument('out', nargs='?', metavar='OUT.mcap',
                     help='the new file (default BROKEN.recovered.mcap; never overwritten)')
    rec.set_defaults(handler=_recover)
    scn = sub.add_parser('scenarios', help='list the shipped scenario configs')
    scn.add_argument('--paths', action='store_true', help='also print each file path')
    scn.set_defaults(handler=_scenarios)
    cmp = sub.add_parser('campaign', help='run a design campaign: a rider envelope judged by '
                         'criteria, on a local pool or a Dask cluster')
    cmp.add_argument('spec', metavar='SPEC.yaml', help='the campaign spec (config/campaigns/)')
    cmp.add_argument('--out', metavar='DIR', help='folder for results.parquet, results.csv, '
                     'summary.json and report.html (a run into it again resumes); with '
                     '--rerun, the MCAP file to record')
    cmp.add_argument('--workers', type=int, metavar='N',
                     help='worker processes (default: every core)')
    cmp.add_argument('--dask', metavar='local|tcp://HOST:PORT',
                     help='run on Dask: a LocalCluster, or the scheduler at that address')
    cmp.add_argument('--serial', action='store_true', help='run in this process')
    cmp.add_argument('--batch-size', type=int, metavar='N',
                     help='cases per task (default: about 0.5 s of work, from a probe run)')
    cmp.add_argument('--replace', action='store_true',
                     help="run into an --out folder that holds another spec's results: they "
                          'are moved into DIR/replaced-<time>/ first (without it, refused)')
    cmp.add_argument('--rerun', metavar='CASE_ID',
                     help='re-run one case with a recording (--out CASE.mcap)')
    cmp.set_defaults(handler=_campaign)
    _add_calibrate(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except BrokenPipeError:
        # The reader went away (| head): what it wanted was written; say nothing more.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except (ParameterError, InitialConditionError, FileNotFoundError, RecordingError,
            BagError) as exc:
        print(f'slide_sim: error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    except RuntimeError as exc:  # IntegrationError, or matplotlib missing for --plot
        print(f'slide_sim: error: {exc}', file=sys.stderr)
        return EXIT_FAILED


def program() -> int:
    """Run the ``slide_sim`` program: :func:`main`, in a process that ends when it returns.

    Python's last act is a cyclic collection over every object still alive: with numba's
    kernels loaded (any command that rides), 0.3 s of a campaign command's 4-5 s, to free
    memory the process is about to give back whole. ``gc.freeze()`` takes what is alive out
    of it. Objects freed by their reference count (an output file, closed when its writer
    returns) are not affected; ``main`` itself, called by tests that go on, does not freeze.
    """
    try:
        return main()
    finally:
        gc.freeze()


if __name__ == '__main__':
    sys.exit(program())
