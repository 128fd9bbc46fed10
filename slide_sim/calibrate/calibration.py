"""``calibrate()``: read the rides, check them against the line, fit, write the outputs."""

from dataclasses import dataclass, field
import os

import numpy as np

from slide_sim.calibrate import fit as fitting
from slide_sim.calibrate import outputs
from slide_sim.calibrate import rides as ride_files
from slide_sim.calibrate.errors import CalibrationError
from slide_sim.calibrate.evaluator import Evaluator
from slide_sim.calibrate.trace import DEFAULT_RATE, PredictionError
from slide_sim.core import scenarios
from slide_sim.core.params import ParameterError, Params
from slide_sim.core.params_file import load_params_file

# What a line allows: its ride without any resistance.  A measured speed above this (with
# room for noise and a tailwind) is a wrong unit, a wrong body or another line.
FRICTIONLESS = {'resistance.rolling': 0.0, 'resistance.viscous': 0.0,
                'resistance.drag_area': 0.0}
LIMIT_FACTOR, LIMIT_MARGIN = 1.1, 0.5   # allowed: 1.1 x the frictionless top speed + 0.5 m/s


@dataclass
class Calibration:
    """What :func:`calibrate` did: the fit, the rides, the files it wrote (if ``out``)."""

    result: fitting.FitResult
    rides: list
    line: str
    files: dict[str, str] = field(default_factory=dict)


def check_speeds(ev: Evaluator, x0) -> None:
    """Refuse a ride with a speed above what the line allows; name the ride and the row."""
    try:
        limits = ev.probe(x0, FRICTIONLESS)
    except PredictionError as exc:
        raise CalibrationError(f'the line cannot run a ride as measured: {exc}') from None
    for ride, free in zip(ev.rides, limits, strict=True):
        top = float(np.max(free.speed))
        allowed = LIMIT_FACTOR * top + LIMIT_MARGIN
        over = np.flatnonzero(ride.speed > allowed)
        if over.size:
            i = int(over[0])
            raise CalibrationError(
                f'{ride.place(i)}: speed {ride.speed[i]:.2f} m/s ({ride.speed[i] * 3.6:.1f} '
                f'km/h) is above what the line allows: its ride without any resistance tops '
                f'out at {top:.2f} m/s up to the end of this measurement (allowed: '
                f'{LIMIT_FACTOR:g} x that + {LIMIT_MARGIN:g} m/s); {over.size} point(s) are. '
                "Check speed_unit (km/h for m/s?), the ride's set: and that the file is of "
                'this line')


def calibrate(line: str, rides, fit: list[str] | str, out: str | None = None,
              bounds: dict | None = None, loss: str = 'linear', f_scale: float = 1.0,
              rate: float = DEFAULT_RATE, workers: int | None = None, serial: bool = False,
              body: str = 'rider') -> Calibration:
    """Fit the parameters ``fit`` of ``line`` to ``rides``; write ``out`` if given.

    ``line`` is a params file or a shipped scenario name, ``rides`` a RIDES.yaml path, a list
    of them (see :mod:`slide_sim.calibrate.rides`) or a list of :class:`Ride`; ``body`` the
    body a ride measured when it does not say (``rider``: its centre of mass; ``trolley``).  Writes
    ``out/calibrated.yaml``, ``out/fit.json``, ``out/report.html`` and the plots.  Raises
    :class:`CalibrationError` for bad input and :class:`FitError` when the fit cannot finish.
    """
    path = scenarios.resolve(line)
    try:
        base = load_params_file(path)
        Params(base)
    except ParameterError as exc:
        raise CalibrationError(f'LINE {path}: {exc}') from None
    span = float(base.get('cable.span', Params()['cable.span']))
    if body not in ride_files.BODIES:
        raise CalibrationError(f'--body {body!r}: allowed is one of '
                               + ', '.join(ride_files.BODIES))
    paths = [rides] if isinstance(rides, str) else \
        [r for r in rides if isinstance(r, str)]
    ride_list = [r for r in ([] if isinstance(rides, str) else rides) if not isinstance(r, str)]
    for p in paths:
        ride_list += ride_files.load(p, span, body)
    names_seen = [r.name for r in ride_list]
    twice = sorted({n for n in names_seen if names_seen.count(n) > 1})
    if twice:
        raise CalibrationError(f'two rides are named {twice[0]!r}: give each a name:')
    names = fitting.check_names(fit.split(',') if isinstance(fit, str) else list(fit),
                                ride_list)
    base = {**Params(base).physics(), **base}
    fitting.check_bounds(names, bounds)
    if not (rate > 0.0):
        raise CalibrationError(f'--rate {rate!r}: allowed is a number of ticks per second > 0')
    ev = Evaluator(base, ride_list, names, rate, workers, serial)
    files: dict[str, str] = {}
    try:
        x0 = np.array([float(base[n]) for n in names])
        check_speeds(ev, x0)
        result = fitting.fit(ev, bounds, loss, f_scale)
        if out:
            files = write_outputs(ev, result, path, paths, out,
                                  {'loss': loss, 'f_scale': f_scale, 'rate_hz': rate,
                                   'fit': names, 'bounds': result.bounds})
    finally:
        ev.close()
    return Calibration(result, ride_list, path, files)


def write_outputs(ev: Evaluator, result, line: str, rides_files: list[str], out: str,
                  settings: dict) -> dict[str, str]:
    from slide_sim.calibrate import report
    os.makedirs(out, exist_ok=True)
    files = {'calibrated': outputs.write_calibrated(
        line, os.path.join(out, 'calibrated.yaml'), rides_files, ev.rides, result)}
    files['fit'] = outputs.write_fit_json(os.path.join(out, 'fit.json'), line, rides_files,
                                          ev.rides, result, settings)
    x = np.array([result.values[n] for n in result.names])
    x0 = np.array([result.initial[n] for n in result.names])
    fitted, initial = ev.traces(x), ev.traces(x0)
    plots = os.path.join(out, 'plots')
    os.makedirs(plots, exist_ok=True)
    images = []
    if report.plot_joint(result, os.path.join(plots, 'joint_interval.png')):
        images.append(os.path.join(plots, 'joint_interval.png'))
    for ride, tr, tr0 in zip(ev.rides, fitted, initial, strict=True):
        p = os.path.join(plots, report.figure_name(ride))
        report.plot_ride(ride, tr, tr0, result, p)
        images.append(p)
    files['report'] = os.path.join(out, 'report.html')
    report.write_html(files['report'], line, ev.rides, result, images, files['calibrated'])
    files['plots'] = plots
    return files
