"""slide_sim calibrate, the fit: synthetic speed tests and a recorded run fitted back.

Also the intervals, the confounding of rolling and drag, and the calibrated scenario.

The synthetic rides are simulated with known values (rolling 0.004, drag area 0.62 m^2, where
the line file says 0.005 and 0.5) and sampled as a radar gun (10 Hz, 0.2 m/s noise) and a 1 Hz
GPS (2 m, 0.15 m/s) with seeded noise (slide_sim.calibrate.synthetic).
"""

import json
import os
import subprocess

from conftest import REPO, executable
import numpy as np
import pytest
import yaml

from slide_sim.calibrate import calibrate, rides, synthetic
from slide_sim.calibrate.trace import Query, predict
from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file

LINE = os.path.join(REPO, 'config', 'zipline.yaml')
TRUTH = {'resistance.rolling': 0.004, 'resistance.drag_area': 0.62}
NAMES = 'resistance.rolling,resistance.drag_area'


def halfwidths(result):
    return {n: (iv[1] - iv[0]) / 2.0 for n, iv in result.intervals.items()}


def assert_truth_inside(result):
    for name, value in TRUTH.items():
        low, high = result.intervals[name]
        assert low <= value <= high, (name, value, result.intervals)


@pytest.fixture(scope='module')
def six_riders(tmp_path_factory):
    """Six riders of 45-125 kg in their own winds and temperatures, fitted by the command."""
    folder = tmp_path_factory.mktemp('six')
    path = synthetic.speed_tests(LINE, str(folder / 'rides'), 6, TRUTH, seed=3)
    out = folder / 'out'
    run = subprocess.run([executable('slide_sim'), 'calibrate', LINE, path, '--fit', NAMES,
                          '--out', str(out)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    with open(out / 'fit.json', encoding='utf-8') as stream:
        fit = json.load(stream)
    return path, out, fit, run.stdout


def test_synthetic_speed_tests_are_fitted_back_and_intervals_shrink_with_riders(six_riders):
    path, out, fit, stdout = six_riders
    for name, value in TRUTH.items():
        low, high = fit['intervals'][name]
        assert low <= value <= high, (name, fit['intervals'])
        assert fit['values'][name] != pytest.approx(load_params_file(LINE)[name], rel=0.05)
    assert 'resistance.rolling' in stdout and '95 %' in stdout
    # Two riders of the same kind of set: wider intervals, the truth inside them too.
    two = synthetic.speed_tests(LINE, str(out.parent / 'two'), 2, TRUTH, seed=3)
    result = calibrate(LINE, two, NAMES, serial=True).result
    assert_truth_inside(result)
    wide = halfwidths(result)
    for name in TRUTH:
        narrow = (fit['intervals'][name][1] - fit['intervals'][name][0]) / 2.0
        assert narrow < 0.75 * wide[name], (name, narrow, wide[name])
    # The residual per ride is the instruments' noise: radar 0.2 m/s; GPS 0.15 m/s of speed
    # plus 2 m of position where the speed changes with position.
    for r in fit['residuals']:
        limit = 0.3 if 'radar' in r['ride'] else 0.8
        assert r['rms_m_s'] < limit, r
        assert abs(r['bias_m_s']) < 3.0 * r['rms_m_s'] / np.sqrt(r['points']), r
    assert fit['points'] == sum(d['points'] for d in fit['data'])


def test_the_calibrated_scenario_reproduces_its_rides_and_runs_everywhere(six_riders, tmp_path):
    path, out, fit, _ = six_riders
    calibrated = str(out / 'calibrated.yaml')
    values = load_params_file(calibrated)
    for name in TRUTH:
        assert values[name] == fit['values'][name]  # to the bit
    text = open(calibrated, encoding='utf-8').read()
    assert text.startswith('# Calibrated by slide_sim calibrate from 6 measured ride(s) of '
                           'rides.yaml:')
    assert 'ride01_radar' in text and 'ride06_gps' in text
    Params(values)
    # Each ride, simulated from the calibrated file with its own set, has the residual the fit
    # reported (the file holds what was fitted, and nothing of a ride's own values) on the
    # points the fit compared (fit.json's data: a ride's window may leave some out).
    for ride, reported, data in zip(rides.load(path, 600.0), fit['residuals'], fit['data'],
                                    strict=True):
        x = np.array(data['x'])
        assert len(x) <= ride.n and np.array_equal(x, ride.x[:len(x)])
        q = Query(ride.name, {**values, **ride.set}, ride.body, ride.quantity, ride.at,
                  x, fit['settings']['rate_hz'])
        rms = float(np.sqrt(np.mean((predict(q) - np.array(data['measured_m_s'])) ** 2)))
        assert rms == pytest.approx(reported['rms_m_s'], rel=1e-9)
    sim = subprocess.run([executable('slide_sim'), 'simulate', calibrated, '--json'],
                         capture_output=True, text=True, timeout=300)
    assert sim.returncode == 0, sim.stderr
    assert json.loads(sim.stdout.splitlines()[-1])['config'] == calibrated
    spec = tmp_path / 'envelope.yaml'
    spec.write_text(yaml.safe_dump({
        'name': 'calibrated_envelope', 'base': calibrated, 'duration': 60.0,
        'axes': {'body.mass': {'values': [50.0, 120.0]}},
        'criteria': {'energy_balance': {}}}))
    camp = subprocess.run([executable('slide_sim'), 'campaign', str(spec), '--out',
                           str(tmp_path / 'camp'), '--serial'], capture_output=True, text=True,
                          timeout=600)
    assert camp.returncode == 0, camp.stderr
    rows = open(tmp_path / 'camp' / 'results.csv', encoding='utf-8').read().splitlines()
    assert len(rows) == 3


def test_one_rider_cannot_separate_rolling_from_drag_riders_of_other_mass_and_speed_can(
        tmp_path):
    # A radar gun at the landing platform sees the last 150 m, where a rider is near his
    # terminal speed: rolling (a constant deceleration c g) and drag (rho CdA v^2 / 2m) act
    # alike.  Riders of other masses in other winds ride at other air speeds.
    window = (330.0, None)
    one = synthetic.speed_tests(LINE, str(tmp_path / 'one'), truth=TRUTH, seed=7,
                                sets=[{'body.mass': 80.0}] * 4, kinds=('radar',),
                                radar_range=window)
    mixed = synthetic.speed_tests(
        LINE, str(tmp_path / 'mixed'), truth=TRUTH, seed=7, kinds=('radar',),
        radar_range=window,
        sets=[{'body.mass': m, 'resistance.wind_speed': w}
              for m, w in ((45.0, -4.0), (70.0, 3.0), (100.0, -2.0), (125.0, 4.0))])
    same = calibrate(LINE, one, NAMES, serial=True).result
    other = calibrate(LINE, mixed, NAMES, serial=True).result
    assert abs(same.correlation[0][1]) > 0.99
    assert any(s.startswith('The data cannot separate resistance.rolling and '
                            'resistance.drag_area') for s in same.statements)
    assert abs(other.correlation[0][1]) < abs(same.correlation[0][1]) - 0.005
    assert halfwidths(other)['resistance.rolling'] < 0.6 * halfwidths(same)['resistance.rolling']


def test_a_recorded_run_is_fitted_back_without_noise(tmp_path):
    # The node's message path (payload/twist as recorded) of a ride with rolling 0.003 and a
    # 95 kg rider; the line file says 0.005.
    run = str(tmp_path / 'run.mcap')
    out = subprocess.run([executable('slide_sim'), 'simulate', LINE, '--duration', '30',
                          '--set', 'resistance.rolling=0.003', '--set', 'body.mass=95.0',
                          '--out', run], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    (tmp_path / 'rides.yaml').write_text(yaml.safe_dump({'rides': [
        {'file': 'run.mcap', 'topic': 'payload/twist', 'set': {'body.mass': 95.0}}]}))
    result = calibrate(LINE, str(tmp_path / 'rides.yaml'), 'resistance.rolling',
                       out=str(tmp_path / 'out'), serial=True).result
    # 20 Hz ticks, interpolated: 3e-4 relative (50 Hz: 1e-4); the line file says 0.005.
    assert result.values['resistance.rolling'] == pytest.approx(0.003, rel=1e-3)
    assert result.residuals[0]['rms_m_s'] < 2e-3  # the interpolation between 20 Hz ticks
    # The same rider measured at the trolley is another body: the fit says so in its residual.
    trolley = calibrate(LINE, str(tmp_path / 'rides.yaml'), 'resistance.rolling',
                        serial=True, body='trolley').result
    assert trolley.residuals[0]['rms_m_s'] > 20 * result.residuals[0]['rms_m_s']


def test_the_report_names_each_figure_for_the_body_it_measures(six_riders):
    _, out, fit, _ = six_riders
    pngs = sorted(os.listdir(out / 'plots'))
    assert 'joint_interval.png' in pngs
    assert [p for p in pngs if p != 'joint_interval.png'] == sorted(
        f'{d["name"]}_rider_speed.png' for d in fit['data'])
    page = open(out / 'report.html', encoding='utf-8').read()
    assert page.count('src="data:image/png;base64,') == len(pngs)
    assert 'rider (body centre of mass)' in page


def test_a_robust_loss_discounts_radar_glitches(tmp_path):
    # One reading in ten of a radar gun locks onto something else (+8 m/s): least squares is
    # pulled off (rolling to its bound 0) and its intervals widen; the Cauchy loss with
    # f_scale 0.5 m/s, whose weight falls to 0 for a large residual, is not.
    path = synthetic.speed_tests(LINE, str(tmp_path / 'r'), truth=TRUTH, seed=5,
                                 kinds=('radar',), sets=[{'body.mass': 60.0},
                                                         {'body.mass': 110.0}])
    for name in ('ride01_radar', 'ride02_radar'):
        csv = tmp_path / 'r' / f'{name}.csv'
        lines = csv.read_text().splitlines()
        for k in range(2, len(lines), 10):
            t, v = lines[k].split(',')
            lines[k] = f'{t},{float(v) + 8.0 * 3.6:.2f}'
        csv.write_text('\n'.join(lines) + '\n')
    plain = calibrate(LINE, path, NAMES, serial=True).result
    robust = calibrate(LINE, path, NAMES, serial=True, loss='cauchy', f_scale=0.5).result
    assert_truth_inside(robust)
    for name, value in TRUTH.items():
        assert abs(plain.values[name] - value) > 3.0 * abs(robust.values[name] - value), name
        assert halfwidths(robust)[name] < 0.5 * halfwidths(plain)[name], name
    assert robust.loss == 'cauchy'
