"""``calibrate()``: read the rides, check them against the line, fit, write the outputs."""

from dataclasses import dataclass, field
import math
import os

import numpy as np

from slide_sim.calibrate import fit as fitting
from slide_sim.calibrate import outputs, window
from slide_sim.calibrate import rides as ride_files
from slide_sim.calibrate.errors import CalibrationError
from slide_sim.calibrate.evaluator import Evaluator
from slide_sim.calibrate.trace import DEFAULT_RATE, PredictionError, simulate
from slide_sim.core import scenarios
from slide_sim.core.params import ParameterError, Params
from slide_sim.core.params_file import load_params_file

# What a line allows: its ride without any resistance.  A measured speed above this (with
# room for noise and a tailwind) is a wrong unit, a wrong body or another line.
FRICTIONLESS = {'resistance.rolling': 0.0, 'resistance.viscous': 0.0,
                'resistance.drag_area': 0.0}
REWINDOW = 2   # refits after the windows move at the fitted values
MIN_RATE, MAX_RATE = 1.0, 200.0    # Hz: --rate; above, a fit of long rides does not finish soon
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


START_POINTS = 3      # first points compared with a ride released at the file's zero
START_MISS = 1.5      # m/s (or 5 x the noise): further off, the clock is not the release's


def find_release_offsets(ev: Evaluator, x0) -> None:
    """Fit the release offset of a ride whose first speeds are not a ride released at 0."""
    for ride in ev.rides:
        if ride.at != 'time' or ride.release_given or ride.fit_release:
            continue
        trace = simulate(ev.query(x0, ride))
        k = min(START_POINTS, ride.n)
        miss = float(np.mean(np.abs(trace.at_times(ride.x[:k]) - ride.speed[:k])))
        noise = fitting.noise_of(ride.speed)
        if miss > max(START_MISS, 5.0 * (noise if math.isfinite(noise) else 0.0)):
            ride.fit_release = True
            ride.notes.append(f'its first speeds are {miss:.2f} m/s off a ride released at '
                              f"t = 0 of the file's clock: its release time is fitted "
                              '(release_time: S gives it, release_time: fit asks for it)')


def calibrate(line: str, rides, fit: list[str] | str, out: str | None = None,
              bounds: dict | None = None, loss: str = 'linear', f_scale: float = 1.0,
              rate: float = DEFAULT_RATE, workers: int | None = None, serial: bool = False,
              body: str = 'rider', bootstrap: int | None = None) -> Calibration:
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
    if not (MIN_RATE <= rate <= MAX_RATE):
        raise CalibrationError(f'--rate {rate!r}: allowed is a number of ticks per simulated '
                               f'second from {MIN_RATE:g} to {MAX_RATE:g}')
    if bootstrap is not None:
        fitting.check_bootstrap(bootstrap)
    if out:
        inputs = [path, *paths] + [r.path for r in ride_list]
        inputs += [s for s in (os.path.splitext(r.path)[0] + '.yaml' for r in ride_list)
                   if os.path.exists(s)]
        check_out(out, ride_list, inputs)
    ev = Evaluator(base, ride_list, names, rate, workers, serial)
    files: dict[str, str] = {}
    try:
        x0 = np.array([float(base[n]) for n in names])
        check_speeds(ev, x0)
        find_release_offsets(ev, x0)
        window.apply(ev, x0)
        result = fitting.fit(ev, bounds, loss, f_scale)
        for _ in range(REWINDOW):
            x = np.array([result.values[n] for n in names]
                         + [o['value'] for o in result.offsets.values()])
            if not window.apply(ev, x):
                break
            result = fitting.fit(ev, bounds, loss, f_scale)
        if bootstrap:
            result = fitting.bootstrap(ev, result, bootstrap, bounds, loss, f_scale)
        if out:
            files = write_outputs(ev, result, path, paths, out,
                                  {'loss': loss, 'f_scale': f_scale, 'rate_hz': rate,
                                   'bootstrap': bootstrap,
                                   'fit': names, 'bounds': result.bounds})
    finally:
        ev.close()
    return Calibration(result, ride_list, path, files)


OUTPUTS = ('calibrated.yaml', 'fit.json', 'report.html')


def output_names(out: str, rides) -> list[str]:
    """Return every path ``out`` will hold: the three files and one figure per ride."""
    from slide_sim.calibrate import report
    names = [os.path.join(out, n) for n in OUTPUTS]
    names.append(os.path.join(out, 'plots', 'joint_interval.png'))
    names += [os.path.join(out, 'plots', report.figure_name(r)) for r in rides]
    return names


def check_out(out: str, rides, inputs: list[str]) -> None:
    """Refuse ``--out`` before any work: not a folder, not writable, or holding an input."""
    if os.path.exists(out) and not os.path.isdir(out):
        raise CalibrationError(f'--out {out}: allowed is a folder (new or existing); this is '
                               'a file')
    probe = os.path.abspath(out)
    while not os.path.exists(probe):
        probe = os.path.dirname(probe)
    if not os.path.isdir(probe) or not os.access(probe, os.W_OK | os.X_OK):
        raise CalibrationError(f'--out {out}: allowed is a folder this user can write '
                               f'({probe} is not writable)')
    names = output_names(out, rides)
    if os.path.isdir(os.path.join(out, 'plots')) is False and \
            os.path.exists(os.path.join(out, 'plots')):
        raise CalibrationError(f'--out {out}: plots is a file there; allowed is a folder '
                               'without one (the figures go into plots/)')
    real = {os.path.realpath(p): p for p in inputs}
    seen = set()
    for name in names:
        r = os.path.realpath(name)
        if r in real:
            raise CalibrationError(f'--out {out}: it would replace the input {real[r]} '
                                   f'(as {os.path.basename(name)}); allowed is a folder that '
                                   'holds none of the inputs under these names')
        if r in seen:
            raise CalibrationError(f'--out {out}: two rides would write the figure '
                                   f'{os.path.basename(name)}; give them other names')
        seen.add(r)


def write_outputs(ev: Evaluator, result, line: str, rides_files: list[str], out: str,
                  settings: dict) -> dict[str, str]:
    """Write every output into a staging folder inside ``out``, then rename each in place.

    A failure part way leaves ``out`` as it was (the staging folder is removed).
    """
    import shutil
    import tempfile

    from slide_sim.calibrate import report
    os.makedirs(out, exist_ok=True)
    stage = tempfile.mkdtemp(prefix='.calibrate-', dir=out)
    try:
        final = {'calibrated': os.path.join(out, 'calibrated.yaml'),
                 'fit': os.path.join(out, 'fit.json'),
                 'report': os.path.join(out, 'report.html'),
                 'plots': os.path.join(out, 'plots')}
        outputs.write_calibrated(line, os.path.join(stage, 'calibrated.yaml'), rides_files,
                                 ev.rides, result)
        outputs.write_fit_json(os.path.join(stage, 'fit.json'), line, rides_files, ev.rides,
                               result, settings)
        x = np.array([result.values[n] for n in result.names])
        x0 = np.array([result.initial[n] for n in result.names])
        fitted, initial = ev.traces(x), ev.traces(x0)
        plots = os.path.join(stage, 'plots')
        os.makedirs(plots)
        images = []
        if report.plot_joint(result, os.path.join(plots, 'joint_interval.png')):
            images.append(os.path.join(plots, 'joint_interval.png'))
        for ride, tr, tr0 in zip(ev.rides, fitted, initial, strict=True):
            p = os.path.join(plots, report.figure_name(ride))
            report.plot_ride(ride, tr, tr0, result, p)
            images.append(p)
        report.write_html(os.path.join(stage, 'report.html'), line, ev.rides, result, images,
                          final['calibrated'])
        os.makedirs(final['plots'], exist_ok=True)
        for p in images:
            os.replace(p, os.path.join(final['plots'], os.path.basename(p)))
        for key in ('calibrated', 'fit', 'report'):
            os.replace(os.path.join(stage, os.path.basename(final[key])), final[key])
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    return final
