"""slide_sim calibrate says what its data can carry: correlated rows, a misfit, odd values.

Synthetic speed tests of the massless default line (test/data/zipline_massless.yaml) with a
known truth (rolling 0.003, drag area 0.40 m^2): sliding-mass riders (no pendulum), the
trolley's speed at 5 Hz with 0.1 m/s seeded noise. The coverage of the intervals over 40 such
data sets is a bench (bench/calibrate_coverage.py, figures in bench/RESULTS.md), not a test.
"""

import os

from conftest import REPO
import numpy as np
import pytest

from slide_sim.calibrate import calibrate
from slide_sim.calibrate.trace import Query, simulate
from slide_sim.core.params_file import load_params_file

# The massless default line the intervals' coverage was measured on (see the file's head).
LINE = os.path.join(REPO, 'test', 'data', 'zipline_massless.yaml')
TRUTH = {'resistance.rolling': 0.003, 'resistance.drag_area': 0.40}
SLIDING = {'body.pendulum_length': 0.0, 'body.radius_of_gyration': 0.0}


def ride_file(folder, name, mass, seed, to=28.0, hz=5.0, offset=0.0, scale=1.0, rows=None,
              truth=TRUTH, extra=''):
    """Write one ride's CSV (times shifted by ``offset``, speeds times ``scale``)."""
    values = {**load_params_file(LINE), **truth, **SLIDING, 'body.mass': mass}
    ts = np.arange(1, int(round(to * hz)) + 1) / hz
    tr = simulate(Query('truth', values, 'trolley', 'speed', 'time', ts, 100.0))
    v = np.abs(np.interp(ts, tr.t, tr.speed)
               + np.random.default_rng(seed).normal(0.0, 0.1, len(ts)))
    if rows is not None:  # the same measurements linearly interpolated to many rows
        fine = np.linspace(ts[0], ts[-1], rows)
        ts, v = fine, np.interp(fine, ts, v)
    with open(os.path.join(folder, name + '.csv'), 'w', encoding='utf-8') as out:
        out.write('t,v\n' + ''.join(f'{a + offset:.4f},{b * scale:.5f}\n'
                                    for a, b in zip(ts, v, strict=True)))
    return (f'  - file: {name}.csv\n    columns: {{time: t, speed: v}}\n    body: trolley\n'
            f'    set: {{body.mass: {mass!r}, body.pendulum_length: 0.0, '
            'body.radius_of_gyration: 0.0}\n' + extra)


def rides_yaml(folder, entries):
    path = os.path.join(folder, 'rides.yaml')
    with open(path, 'w', encoding='utf-8') as out:
        out.write('rides:\n' + ''.join(entries))
    return path


def halfwidth(result, name):
    low, high = result.intervals[name]
    return (high - low) / 2.0


def test_rows_interpolated_from_the_same_measurements_do_not_narrow_the_interval(tmp_path):
    a, b = tmp_path / 'measured', tmp_path / 'interpolated'
    a.mkdir()
    b.mkdir()
    same = [(f'r{k}', m, 10 + k) for k, m in enumerate((60.0, 120.0))]
    # Drag area as the line says: rolling alone is fitted.
    truth = {**TRUTH, 'resistance.drag_area': load_params_file(LINE)['resistance.drag_area']}
    measured = calibrate(LINE, rides_yaml(a, [ride_file(a, n, m, s, truth=truth)
                                              for n, m, s in same]),
                         'resistance.rolling', serial=True).result
    fine = calibrate(LINE, rides_yaml(b, [ride_file(b, n, m, s, rows=14000, truth=truth)
                                          for n, m, s in same]),
                     'resistance.rolling', serial=True).result
    ratio = halfwidth(measured, 'resistance.rolling') / halfwidth(fine, 'resistance.rolling')
    # 100 rows per measurement: counted as independent, the interval would be ~10x narrower.
    assert 0.5 < ratio < 2.0, (ratio, measured.intervals, fine.intervals)
    assert fine.values['resistance.rolling'] == pytest.approx(
        measured.values['resistance.rolling'], rel=0.05)


def test_a_clock_offset_is_a_misfit_said_out_loud_naming_the_ride(tmp_path):
    # The ride says its clock is the release's (release_time: 0): nothing is fitted for it.
    entries = [ride_file(tmp_path, 'early', 70.0, 1),
               ride_file(tmp_path, 'late', 110.0, 2, offset=-3.0,
                         extra='    release_time: 0.0\n')]
    result = calibrate(LINE, rides_yaml(tmp_path, entries),
                       'resistance.rolling,resistance.drag_area', serial=True).result
    said = ' '.join(result.statements)
    assert 'The model does not fit these rides' in said and "'late'" in said, said
    ratio = {r['ride']: r['rms_m_s'] / r['noise_m_s'] for r in result.residuals}
    assert ratio['late'] > 10.0 and ratio['late'] > 5.0 * ratio['early'], ratio
    assert not any(s.startswith('Every fitted parameter is determined')
                   for s in result.statements)
    late = [r for r in result.residuals if r['ride'] == 'late'][0]
    assert late['misfit_from'] is not None and late['misfit_from'].startswith('from ')


def test_speeds_in_another_unit_give_implausible_values_and_the_unit_is_named(tmp_path):
    # A file in m/s declared as km/h: every speed read 3.6 times too small.
    entries = [ride_file(tmp_path, f'r{k}', m, k, scale=1.0 / 3.6)
               for k, m in enumerate((60.0, 90.0, 120.0))]
    result = calibrate(LINE, rides_yaml(tmp_path, entries),
                       'resistance.rolling,resistance.drag_area', serial=True).result
    said = ' '.join(result.statements)
    assert 'outside what is plausible' in said and 'speed_unit' in said, said
    assert not any(s.startswith('Every fitted parameter is determined')
                   for s in result.statements)


def test_a_ride_into_the_arrest_device_is_cut_before_its_stop_and_says_so(tmp_path):
    # The 140 kg rider enters the arrest device and stops in it (on a lighter rope it
    # bottoms the device out) before 40 s: the ride is compared up to there.
    entries = [ride_file(tmp_path, 'heavy', 140.0, 5, to=40.0),
               ride_file(tmp_path, 'light', 60.0, 6, to=28.0)]
    cal = calibrate(LINE, rides_yaml(tmp_path, entries),
                    'resistance.rolling,resistance.drag_area', serial=True)
    heavy = [r for r in cal.rides if r.name == 'heavy'][0]
    assert any(('bottoms out' in n or 'comes to rest' in n) and 'left out' in n
               for n in heavy.notes), heavy.notes
    assert heavy.x[-1] < 35.0
    for name, value in TRUTH.items():
        low, high = cal.result.intervals[name]
        assert low <= value <= high, (name, cal.result.intervals)


@pytest.mark.parametrize('how', ['found', 'asked'])
def test_a_clock_started_3_s_after_the_release_is_fitted_back(tmp_path, how):
    extra = '    release_time: fit\n' if how == 'asked' else ''
    entries = [ride_file(tmp_path, 'a', 60.0, 1), ride_file(tmp_path, 'b', 120.0, 2),
               ride_file(tmp_path, 'late', 90.0, 3, offset=-3.0, extra=extra)]
    cal = calibrate(LINE, rides_yaml(tmp_path, entries),
                    'resistance.rolling,resistance.drag_area', serial=True)
    off = cal.result.offsets['release_time[late]']
    low, high = off['interval']
    assert low <= 3.0 <= high and high - low < 0.5, off
    assert set(cal.result.offsets) == {'release_time[late]'}
    if how == 'found':
        late = [r for r in cal.rides if r.name == 'late'][0]
        assert any('its release time is fitted' in n for n in late.notes), late.notes
    assert not any('does not fit' in s for s in cal.result.statements), cal.result.statements
    for name, value in TRUTH.items():
        lo, hi = cal.result.intervals[name]
        assert lo <= value <= hi, (name, cal.result.intervals)


def test_positions_at_a_support_are_left_out_with_a_note(tmp_path):
    from slide_sim.calibrate import rides
    a = np.arange(0.5, 120.0, 4.0)
    (tmp_path / 'g.csv').write_text('a,v\n' + ''.join(f'{x:.1f},{2.0 + x / 20:.2f}\n'
                                                      for x in a))
    path = rides_yaml(tmp_path, ['  - file: g.csv\n    columns: {position: a, speed: v}\n'])
    [ride] = rides.load(path, 600.0)
    assert ride.x[0] >= 5.0 and ride.n == int(np.sum(a >= 5.0))
    assert any('within 5 m of a support left out' in n for n in ride.notes), ride.notes


@pytest.mark.timeout(600)
def test_a_bootstrap_gives_intervals_saying_their_method_and_cost(tmp_path):
    import json
    import subprocess

    from conftest import executable
    entries = [ride_file(tmp_path, f'r{k}', m, 20 + k) for k, m in enumerate((60.0, 120.0))]
    out = tmp_path / 'out'
    run = subprocess.run([executable('slide_sim'), 'calibrate', LINE,
                          rides_yaml(tmp_path, entries), '--fit',
                          'resistance.rolling,resistance.drag_area', '--bootstrap', '20',
                          '--serial', '--out', str(out)],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert 'intervals: parametric bootstrap: 20 refits' in run.stdout, run.stdout
    fit = json.loads((out / 'fit.json').read_text())
    assert fit['interval_method'].startswith('parametric bootstrap: 20 refits')
    for name, value in TRUTH.items():
        low, high = fit['intervals'][name]
        wlow, whigh = fit['linearised_intervals'][name]
        assert low <= value <= high, (name, fit['intervals'])
        # The model fits these rides: the two methods agree on the width within 2x.
        assert 0.5 < (high - low) / (whigh - wlow) < 2.0, (fit['intervals'],
                                                           fit['linearised_intervals'])
    bad = subprocess.run([executable('slide_sim'), 'calibrate', LINE,
                          rides_yaml(tmp_path, entries), '--fit', 'resistance.rolling',
                          '--bootstrap', '1', '--out', str(tmp_path / 'none')],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and '--bootstrap 1: allowed is' in bad.stderr, bad.stderr
    assert not (tmp_path / 'none').exists()
