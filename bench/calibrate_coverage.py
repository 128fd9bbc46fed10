"""Coverage of the calibration's 95 % intervals on synthetic rides whose truth is known.

Each data set: six sliding-mass riders (``body.pendulum_length 0``, ``body.radius_of_gyration
0``) of 50-140 kg on ``--line`` (the shipped zipline on its rope, or the massless line it was
before, ``test/data/zipline_massless.yaml``), simulated
with the true values rolling 0.003 and drag area 0.40 m^2 (the line says 0.005 and 0.5); the
trolley's speed sampled at 5 Hz with 0.1 m/s Gaussian noise (seeded), from the release to 40 s
(the heavy riders meet the end stop: ``--to 40``) or to 28 s (before any impact: ``--to 28``).
Each is fitted by ``slide_sim.calibrate.calibrate`` (rolling and drag area, in this process)
and the truth is checked against each reported 95 % interval. A data set whose rides reach the
end stop must be windowed by default (a note says what is left out) or flagged as a
misfit ("the model does not fit these rides").

Run: ``.venv/bin/python bench/calibrate_coverage.py --sets 20 --to 40`` (and ``--to 28``).
"""

import argparse
import os
import tempfile
import time

import numpy as np

from slide_sim.calibrate import calibrate
from slide_sim.calibrate.trace import Query, simulate
from slide_sim.core.params_file import load_params_file
from slide_sim.core.scenarios import resolve

TRUTH = {'resistance.rolling': 0.003, 'resistance.drag_area': 0.40}
NAMES = 'resistance.rolling,resistance.drag_area'
MASSES = (50.0, 68.0, 86.0, 104.0, 122.0, 140.0)
SLIDING = {'body.pendulum_length': 0.0, 'body.radius_of_gyration': 0.0}
HZ, NOISE = 5.0, 0.1


def write_set(line: str, folder: str, seed: int, to: float) -> tuple[str, int]:
    """Write the six rides and RIDES.yaml; return its path and how many rides meet the stop."""
    rng = np.random.default_rng(seed)
    values = {**load_params_file(line), **TRUTH, **SLIDING}
    try:
        from slide_sim.calibrate import window
        first = min(p for p, _ in window.impacts(values))   # the first hard contact
    except ImportError:  # a version before the default window: the arrest's bottom-out
        first = values['arrest.engage_position'] + values['arrest.stroke']
    entries, impacts = [], 0
    ts = np.arange(1, int(round(to * HZ)) + 1) / HZ
    for k, mass in enumerate(MASSES):
        known = {'body.mass': mass, **SLIDING}
        tr = simulate(Query('truth', {**values, **known}, 'trolley', 'speed', 'time', ts,
                            100.0))
        reach = tr.position >= first - 0.05
        if reach[tr.t <= to].any():
            impacts += 1
        v = np.abs(np.interp(ts, tr.t, tr.speed) + rng.normal(0.0, NOISE, len(ts)))
        name = f'rider{k + 1}_{mass:.0f}kg'
        with open(os.path.join(folder, name + '.csv'), 'w', encoding='utf-8') as out:
            out.write('t,v\n' + ''.join(f'{a:.2f},{b:.4f}\n' for a, b in zip(ts, v, strict=True)))
        entries.append({'file': name + '.csv', 'columns': {'time': 't', 'speed': 'v'},
                        'body': 'trolley', 'set': known})
    path = os.path.join(folder, 'rides.yaml')
    # Written without anchors: the RIDES reader refuses them.
    with open(path, 'w', encoding='utf-8') as out:
        out.write('rides:\n' + ''.join(
            f'  - file: {e["file"]}\n    columns: {{time: t, speed: v}}\n    body: trolley\n'
            f'    set: {{body.mass: {e["set"]["body.mass"]!r}, body.pendulum_length: 0.0, '
            'body.radius_of_gyration: 0.0}\n' for e in entries))
    return path, impacts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--sets', type=int, default=20)
    parser.add_argument('--to', type=float, default=40.0, help='s of data from the release')
    parser.add_argument('--seed', type=int, default=1000, help='first seed')
    parser.add_argument('--verbose', action='store_true')
    parser.add_argument('--line', default='zipline',
                        help='the line: a shipped scenario name (default zipline, on its rope) '
                             'or a params file, e.g. test/data/zipline_massless.yaml')
    args = parser.parse_args()
    line = resolve(args.line)
    inside = {n: 0 for n in TRUTH}
    z = {n: [] for n in TRUTH}   # (fitted - true) / reported standard error
    with_impact = handled = 0
    print(f'load average {os.getloadavg()[0]:.1f} at the start; data to {args.to:g} s')
    start = time.perf_counter()
    for s in range(args.sets):
        with tempfile.TemporaryDirectory() as folder:
            path, impacts = write_set(line, folder, args.seed + s, args.to)
            t0 = time.perf_counter()
            cal = calibrate(line, path, NAMES, serial=True)
            fit = cal.result
        row = []
        for n, v in TRUTH.items():
            iv = fit.intervals[n]
            ok = iv is not None and iv[0] <= v <= iv[1]
            inside[n] += ok
            if fit.std_errors.get(n):
                z[n].append((fit.values[n] - v) / fit.std_errors[n])
            row.append(f'{n.split(".")[1]} {fit.values[n]:.5g} '
                       + ('[-]' if iv is None else f'[{iv[0]:.5g}, {iv[1]:.5g}]')
                       + (' in' if ok else ' OUT'))
        notes = [x for r in cal.rides for x in r.notes]
        windowed = any('in the model (window:' in x for x in notes)
        misfit = any('does not fit' in x for x in fit.statements)
        if impacts:
            with_impact += 1
            handled += windowed or misfit
        if args.verbose:
            for r in fit.residuals:
                print(f'    {r["ride"]}: {r["points"]} points, rms {r["rms_m_s"]:.3f}, noise '
                      f'{r.get("noise_m_s", 0):.3f}, tau {r.get("correlation_time", 1):.1f}, '
                      f'misfit from {r.get("misfit_from")}')
            for x in notes + fit.statements:
                print(f'    {x}')
        print(f'seed {args.seed + s}: {"; ".join(row)}; rides meeting a hard contact {impacts}, '
              f'windowed {windowed}, misfit said {misfit}; {time.perf_counter() - t0:.1f} s',
              flush=True)
    print(f'{args.sets} data sets to {args.to:g} s: truth inside the 95 % interval: '
          + ', '.join(f'{n} {k}/{args.sets}' for n, k in inside.items())
          + '; sd of (fitted - true) / reported standard error: '
          + ', '.join(f'{n} {np.std(k):.2f}' for n, k in z.items())
          + f'; data sets with an impact {with_impact}, handled (windowed or misfit said) '
          f'{handled}; {time.perf_counter() - start:.0f} s; load average '
          f'{os.getloadavg()[0]:.1f} at the end')


if __name__ == '__main__':
    main()
