"""``slide_sim calibrate``: fit parameters of a line to its measured speed tests."""

import os
import sys
import time

from slide_sim.core.units import EXIT_BAD_INPUT, EXIT_FAILED


def add_parser(sub) -> None:
    from slide_sim.calibrate.fit import LOSSES
    from slide_sim.calibrate.trace import DEFAULT_RATE
    cal = sub.add_parser('calibrate', help='fit resistance, drag (or other parameters) of a '
                         'line to its measured speed tests; write the calibrated line')
    cal.add_argument('line', metavar='LINE.yaml', help='the line: a params file or a shipped '
                     'scenario name')
    cal.add_argument('rides', nargs='+', metavar='RIDES.yaml',
                     help='the rides: files (CSV, GPX, MCAP) with what is known about each '
                     '(see docs/calibration.md)')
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
    cal.add_argument('--bootstrap', type=int, metavar='N',
                     help='intervals from N refits of resampled rides (a parametric bootstrap; '
                     'N times the cost of the fit) instead of the linearised ones')
    cal.add_argument('--serial', action='store_true', help='run every ride in this process')
    cal.set_defaults(handler=run)


def _bounds(args, error) -> dict:
    bounds = {}
    for text in args.bound or []:
        name, sep, rng = text.partition('=')
        low, colon, high = rng.partition(':')
        try:
            bounds[name.strip()] = (float(low), float(high))
        except ValueError:
            colon = ''
        if not sep or not colon:
            raise error(f'--bound {text!r}: allowed is NAME=LOW:HIGH, e.g. '
                        'resistance.rolling=0:0.05')
    return bounds


def run(args) -> int:
    from slide_sim.calibrate import CalibrationError, calibrate
    from slide_sim.calibrate.fit import FitError
    start = time.perf_counter()
    try:
        if args.workers is not None:
            from slide_sim.campaign.execute import check_workers
            check_workers(args.workers, CalibrationError)
        result = calibrate(args.line, args.rides, args.fit, args.out,
                           bounds=_bounds(args, CalibrationError), loss=args.loss,
                           f_scale=args.f_scale, rate=args.rate, workers=args.workers,
                           serial=args.serial, body=args.body, bootstrap=args.bootstrap)
    except CalibrationError as exc:
        print(f'slide_sim: error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    except FitError as exc:
        print(f'slide_sim: error: {exc}', file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print('slide_sim: interrupted: nothing was written', file=sys.stderr)
        return 130
    _print_result(result, time.perf_counter() - start)
    return 0


def _print_result(result, seconds: float) -> None:
    fit = result.result
    for ride in result.rides:
        for note in ride.notes:
            print(f'slide_sim: note: ride {ride.name!r}: {note}', file=sys.stderr)
    print(f'slide_sim calibrate {os.path.basename(result.line)}: {len(result.rides)} rides, '
          f'{fit.points} points, {fit.nfev} evaluations ({fit.simulations} ride simulations'
          f'{", on a process pool" if fit.parallel else ""}) in {seconds:.1f} s')
    for name in fit.names:
        iv = fit.intervals[name]
        text = 'no interval' if iv is None else f'95 % [{iv[0]:.5g}, {iv[1]:.5g}]'
        print(f'  {name:<28} {fit.values[name]:<12.6g} {text:<32} (line: '
              f'{fit.initial[name]:.6g})')
    print(f'  intervals: {fit.method}')
    for name, off in fit.offsets.items():
        iv = off['interval']
        text = 'no interval' if iv is None else f'95 % [{iv[0]:.4g}, {iv[1]:.4g}] s'
        print(f'  {name:<28} {off["value"]:<+12.4g} {text} (fitted: the ride\'s clock '
              'starts this long after the release)')
    for i in range(len(fit.names)):
        for j in range(i + 1, len(fit.names)):
            c = fit.correlation[i][j]
            print(f'  correlation {fit.names[i]} / {fit.names[j]}: '
                  + ('-' if c is None else f'{c:+.3f}'))
    for r in fit.residuals:
        print(f'  {r["ride"]:<28} {r["points"]:>5} points  rms {r["rms_m_s"]:.3f} m/s  bias '
              f'{r["bias_m_s"]:+.3f} m/s  noise {r["noise_m_s"]:.3f} m/s ({r["noise_from"]})')
    for statement in fit.statements:
        print(f'  {statement}')
    print(f'  written: {result.files["calibrated"]}, {result.files["fit"]}, '
          f'{result.files["report"]}')
