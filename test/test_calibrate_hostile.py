"""slide_sim calibrate on hostile input and its process pool.

Each bad input gets exit status 2 and one line naming the file, key or row and what is
allowed; nothing is written outside ``--out``, no input is overwritten, no partial outputs.
The pool path is forced (it starts only where a serial evaluation is slow).
"""

import os
import subprocess

from conftest import REPO, executable
import numpy as np
import pytest
import yaml

from slide_sim.calibrate import rides
from slide_sim.calibrate.evaluator import Evaluator
from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file

LINE = os.path.join(REPO, 'config', 'zipline.yaml')
GOOD_CSV = 't,v\n' + ''.join(f'{t:.1f},{1.5 * t:.2f}\n' for t in np.arange(1.0, 8.0, 0.5))


def write_rides(folder, entries, text=None):
    path = folder / 'rides.yaml'
    path.write_text(text if text is not None else yaml.safe_dump({'rides': entries}))
    return str(path)


def csv_ride(folder, text=GOOD_CSV, file='r1.csv', **extra):
    (folder / file).write_text(text)
    return {'file': file, 'columns': {'time': 't', 'speed': 'v'}, 'set': {'body.mass': 80.0},
            **extra}


def calibrate_cli(*args, timeout=120):
    return subprocess.run([executable('slide_sim'), 'calibrate', *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def assert_refused(run, *words):
    assert run.returncode == 2, (run.returncode, run.stdout, run.stderr)
    assert 'Traceback' not in run.stderr, run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1, run.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])


def test_a_forced_pool_predicts_what_this_process_predicts(tmp_path):
    base = load_params_file(LINE)
    base = {**Params(base).physics(), **base}
    ride_list = []
    for k, mass in enumerate((60.0, 90.0, 120.0)):
        entry = {**csv_ride(tmp_path, file=f'r{k}.csv'), 'set': {'body.mass': mass}}
        ride_list += rides.load(write_rides(tmp_path, [entry]))
    names = ['resistance.rolling']
    x = [np.array([0.004]), np.array([0.006])]
    serial = Evaluator(base, ride_list, names, serial=True)
    expected = serial.predict_many(x)
    ev = Evaluator(base, ride_list, names, workers=2)
    try:
        ev.start_pool()
        assert ev.parallel
        got = ev.predict_many(x)
    finally:
        ev.close()
    for a, b in zip(expected, got, strict=True):
        for ra, rb in zip(a, b, strict=True):
            np.testing.assert_array_equal(ra, rb)


GPX_MIXED = """<?xml version="1.0" encoding="UTF-8"?>
<gpx version="1.1" creator="test" xmlns="http://www.topografix.com/GPX/1/1"><trk><trkseg>
<trkpt lat="46.3" lon="13.85"><ele>1100</ele><time>2026-05-01T09:00:00Z</time></trkpt>
<trkpt lat="46.2999" lon="13.8502"><ele>1099</ele><time>2026-05-01T09:00:01</time></trkpt>
</trkseg></trk></gpx>
"""
SUPPORTS = {'upper': {'lat': 46.3, 'lon': 13.85, 'ele': 1100.0},
            'lower': {'lat': 46.297, 'lon': 13.857, 'ele': 1040.0}}
BOMB = ('a: &a [x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n'
        'c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: &d [*c, *c, *c, *c, *c, *c, *c, *c]\n'
        'e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]\nf: &f [*e, *e, *e, *e, *e, *e, *e, *e]\n'
        'h: &h [*f, *f, *f, *f, *f, *f, *f, *f, *f]\n')


def _case(folder, case):
    """Write the inputs of one hostile case; return (extra CLI arguments, words expected)."""
    if case == 'gpx time zones':
        (folder / 'g.gpx').write_text(GPX_MIXED)
        return write_rides(folder, None, yaml.safe_dump(
            {'supports': SUPPORTS, 'rides': [{'file': 'g.gpx', 'set': {'body.mass': 80.0}}]})
        ), [], ['g.gpx, point 2', 'time zone']
    if case == 'speed_unit list':
        return write_rides(folder, [csv_ride(folder, speed_unit=['km/h'])]), [], \
            ["speed_unit = ['km/h']", 'allowed is one of']
    if case == 'rate inf':
        return write_rides(folder, [csv_ride(folder)]), ['--rate', 'inf'], \
            ['--rate inf', 'allowed is']
    if case == 'rate 10000':
        return write_rides(folder, [csv_ride(folder)]), ['--rate', '10000'], \
            ['--rate 10000', 'allowed is']
    if case == 'sigma tiny':
        return write_rides(folder, [csv_ride(folder, sigma=1.0e-300)]), [], \
            ['sigma = 1e-300', 'allowed is']
    if case == 'long name':
        return write_rides(folder, [csv_ride(folder, name='n' * 300)]), [], \
            ['rides[0]', 'name =', 'allowed is 1 to 64']
    if case == 'name traversal':
        return write_rides(folder, [csv_ride(folder, name='../../../x')]), [], \
            ["name = '../../../x'", 'allowed is']
    if case == 'name slash':
        return write_rides(folder, [csv_ride(folder, name='a/b')]), [], \
            ["name = 'a/b'", 'allowed is']
    if case == 'set nested deep':
        text = ('rides:\n  - file: r1.csv\n    columns: {time: t, speed: v}\n    set: '
                + '{a: ' * 5000 + '1' + '}' * 5000 + '\n')
        (folder / 'r1.csv').write_text(GOOD_CSV)
        return write_rides(folder, None, text), [], ['rides.yaml', 'nested deeper than']
    if case == 'milliseconds':
        ms = 't,v\n' + ''.join(f'{t * 1000:.0f},{1.5 * t:.2f}\n' for t in np.arange(1.0, 400.0))
        return write_rides(folder, [csv_ride(folder, ms)]), [], \
            ['r1.csv, line', 'after the release: allowed is at most 1200 s']
    if case.startswith('alias bomb'):
        # The anchors are laid under the key itself: a..h, nine times more each level.
        key = case.split()[-1]
        (folder / 'r1.csv').write_text(GOOD_CSV)
        nest = ''.join(f'      {line}\n' for line in BOMB.splitlines())
        if key == 'description':
            text = 'description:\n' + nest.replace('      ', '  ') + 'rides:\n  - file: r1.csv\n'
            text += '    columns: {time: t, speed: v}\n'
        elif key == 'set':
            text = ('rides:\n  - file: r1.csv\n    columns: {time: t, speed: v}\n    set:\n'
                    + nest + '      body.mass: *h\n')
        else:
            text = 'rides:\n  - file: r1.csv\n    columns:\n' + nest + '      time: *h\n'
        assert len(text) < 1000
        return write_rides(folder, None, text), [], ['rides.yaml', 'anchor or alias']
    if case == 'stuck radar':
        zeros = 't,v\n' + ''.join(f'{t:.1f},0.0\n' for t in np.arange(1.0, 8.0, 0.5))
        return write_rides(folder, [csv_ride(folder, zeros)]), [], \
            ['every speed is below 1 m/s']
    raise AssertionError(case)


CASES = ['gpx time zones', 'speed_unit list', 'rate inf', 'rate 10000', 'sigma tiny',
         'long name', 'name traversal', 'name slash', 'set nested deep', 'milliseconds',
         'alias bomb description', 'alias bomb set', 'alias bomb columns', 'stuck radar']


@pytest.mark.parametrize('case', CASES)
def test_hostile_rides_exit_2_with_one_line_and_write_nothing(tmp_path, case):
    folder = tmp_path / 'in'
    folder.mkdir()
    path, extra, words = _case(folder, case)
    before = sorted(os.listdir(folder))
    run = calibrate_cli(LINE, path, '--fit', 'resistance.rolling', '--out', tmp_path / 'out',
                        *extra)
    assert_refused(run, *words)
    assert not (tmp_path / 'out').exists()
    assert sorted(os.listdir(folder)) == before
    assert sorted(os.listdir(tmp_path)) == ['in']   # nothing beside --out either


def test_out_is_checked_before_any_work_and_never_replaces_an_input(tmp_path):
    path = write_rides(tmp_path, [csv_ride(tmp_path)])
    a_file = tmp_path / 'taken'
    a_file.write_text('mine\n')
    run = calibrate_cli(LINE, path, '--fit', 'resistance.rolling', '--out', a_file)
    assert_refused(run, f'--out {a_file}', 'allowed is a folder', 'this is a file')
    assert a_file.read_text() == 'mine\n'
    # The line read from inside --out, under the name the calibrated line would take.
    out = tmp_path / 'out'
    out.mkdir()
    own = out / 'calibrated.yaml'
    own.write_bytes(open(LINE, 'rb').read())
    before = own.read_bytes()
    run = calibrate_cli(own, path, '--fit', 'resistance.rolling', '--out', out)
    assert_refused(run, f'--out {out}', f'replace the input {own}')
    assert own.read_bytes() == before and sorted(os.listdir(out)) == ['calibrated.yaml']
    # The RIDES file itself inside --out, under an output's name.
    (out / 'report.html').write_text(yaml.safe_dump({'rides': [
        {'file': os.path.join(tmp_path, 'r1.csv'), 'columns': {'time': 't', 'speed': 'v'}}]}))
    before = (out / 'report.html').read_text()
    run = calibrate_cli(LINE, out / 'report.html', '--fit', 'resistance.rolling',
                        '--out', out)
    assert_refused(run, 'replace the input', 'report.html')
    assert (out / 'report.html').read_text() == before


@pytest.mark.parametrize('text, expected', [
    ('8.0e1', 80.0), ('80.0', 80.0), ('1:20', None), ('1_0.0', None), ('070', 'leading zero')])
def test_rides_numbers_follow_the_params_reader(tmp_path, text, expected):
    (tmp_path / 'r1.csv').write_text(GOOD_CSV)
    path = write_rides(tmp_path, None, 'rides:\n  - file: r1.csv\n    columns: {time: t, '
                       f'speed: v}}\n    set: {{body.mass: {text}}}\n')
    if expected is None:
        with pytest.raises(rides.CalibrationError, match=f"body.mass' = '{text}'"):
            rides.load(path)
    elif isinstance(expected, str):  # refused by the reader itself, naming the line
        with pytest.raises(rides.CalibrationError, match=f'line 4: {text} has a {expected}'):
            rides.load(path)
    else:
        [r] = rides.load(path)
        assert r.set == {'body.mass': expected}


@pytest.mark.timeout(600)
def test_rate_100_runs_the_command_to_the_end_on_the_pool_where_it_pays(tmp_path):
    # Six rides of 28 s at 100 Hz: one serial evaluation takes over the pool's threshold on
    # this machine, so the command starts its pool (the path that crashed on an old function
    # name); on a faster one it runs serially, and the forced-pool test above covers the pool.
    entries = [{**csv_ride(tmp_path, 't,v\n' + ''.join(
        f'{t:.1f},{min(1.5 * t, 14.0 + 0.05 * m / 10):.2f}\n' for t in np.arange(0.5, 28.0, 0.5)),
        file=f'r{k}.csv'), 'set': {'body.mass': m}}
        for k, m in enumerate((50.0, 65.0, 80.0, 95.0, 110.0, 125.0))]
    run = calibrate_cli(LINE, write_rides(tmp_path, entries), '--fit', 'resistance.rolling',
                        '--rate', '100', '--workers', '2', '--out', tmp_path / 'out',
                        timeout=600)
    assert run.returncode == 0, run.stderr
    assert 'Traceback' not in run.stderr
    assert (tmp_path / 'out' / 'calibrated.yaml').is_file()
