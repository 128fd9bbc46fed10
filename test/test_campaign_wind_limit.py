"""A campaign's wind limit: per direction, the largest mean wind every rider passes.

The post-processing is checked on a hand-built results table, whose answer is known by
construction (a limit, none, beyond the grid, non-monotone, an error, an unfinished case); the
spec's wind_limit section and same_as axes on their mistakes; and one small real campaign
end to end through the command line.
"""

import csv
import json
from pathlib import Path
import subprocess

from conftest import executable
import pandas as pd
import pytest
import yaml

from slide_sim import campaign
from slide_sim.campaign import wind_limit

SPEEDS = (0.0, 2.0, 4.0)
MASSES = (40.0, 140.0)


def _table(fail, errors=(), missing=()):
    """Build a results table over direction x speed x mass; ``fail`` names failed criteria."""
    rows = []
    for d in (0.0, 90.0, 180.0, 270.0, 45.0):
        for v in SPEEDS:
            for m in MASSES:
                if (d, v, m) in missing:
                    continue
                failed = fail.get((d, v, m), ())
                error = 'integration failed' if (d, v, m) in errors else ''
                a, b = 'a' not in failed and not error, 'b' not in failed and not error
                rows.append({'wind.direction': d, 'wind.speed': v, 'body.mass': m,
                             'error': error, 'a': a, 'b': b, 'passed': a and b})
    return pd.DataFrame(rows)


FAIL = {
    (0.0, 4.0, 40.0): ('a',),                 # 0 deg: the light rider fails at 4 m/s
    (180.0, 0.0, 140.0): ('b',),              # 180 deg: fails even in calm air
    (180.0, 2.0, 40.0): ('a', 'b'),
    (180.0, 4.0, 40.0): ('a',),
    (270.0, 2.0, 140.0): ('b',),              # 270 deg: fails at 2, passes again at 4
    (45.0, 4.0, 40.0): ('a',),                # 45 deg: but 2 m/s did not finish (below)
}


@pytest.fixture
def found():
    df = _table(FAIL, errors={(0.0, 4.0, 140.0)}, missing={(45.0, 2.0, 140.0)})
    out = wind_limit.limits(df, 'wind.speed', 'wind.direction', ['a', 'b'], SPEEDS,
                            others=['body.mass'])
    return {x.direction_deg: x for x in out}


def test_the_limit_is_the_largest_speed_below_the_first_failure(found):
    x = found[0.0]
    assert (x.limit_mps, x.first_failure_mps) == (2.0, 4.0)
    # The criteria failed there, and the case that did not run, are named.
    assert x.failed_criteria == ('a', 'error')
    assert x.text() == '2 m/s' and x.note == '' and not x.non_monotone and x.cases == 6
    # Which riders fail first: both there (the heavy one's case did not run).
    assert x.who() == 'body.mass = 40, 140 (2 cases)'


def test_every_speed_passing_is_a_limit_beyond_the_grid(found):
    x = found[90.0]
    assert x.beyond_grid and x.limit_mps == 4.0 and x.first_failure_mps is None
    assert x.text() == 'at least 4 m/s' and 'beyond the grid' in x.note


def test_a_failure_at_the_lowest_speed_is_no_limit(found):
    x = found[180.0]
    assert x.limit_mps is None and x.first_failure_mps == 0.0 and x.failed_criteria == ('b',)
    assert x.text() == 'none' and x.note.startswith('none: even the lowest speed (0 m/s)')
    assert not x.beyond_grid and not x.non_monotone


def test_a_pass_above_a_failure_keeps_the_limit_below_it_and_is_flagged(found):
    x = found[270.0]
    assert (x.limit_mps, x.first_failure_mps) == (0.0, 2.0)
    assert x.non_monotone and x.passes_above == (4.0,)
    assert x.failing == (('body.mass', (140.0,)),) and x.who() == 'body.mass = 140 (1 case)'
    assert 'non-monotone: 4 m/s pass above the first failure at 2 m/s' in x.note


def test_unfinished_cases_stop_the_search(found):
    x = found[45.0]
    assert x.incomplete and x.limit_mps == 0.0 and x.first_failure_mps is None
    assert not x.beyond_grid and 'incomplete' in x.note


def test_a_run_with_no_case_finished_claims_no_limit():
    empty = _table({}).iloc[0:0]
    out = wind_limit.limits(empty, 'wind.speed', 'wind.direction', ['a', 'b'], SPEEDS,
                            directions=[0.0, 90.0])
    assert [(x.limit_mps, x.incomplete, x.beyond_grid, x.text()) for x in out] == [
        (None, True, False, 'unknown')] * 2
    assert 'not known' in wind_limit.line(out) and 'none at' not in wind_limit.line(out)


def test_the_csv_and_the_line_say_the_same(found, tmp_path):
    ordered = [found[d] for d in sorted(found)]
    wind_limit.write_csv(ordered, str(tmp_path / 'w.csv'))
    rows = {float(r['direction_deg']): r for r in csv.DictReader(open(tmp_path / 'w.csv'))}
    assert rows[0.0]['limit_mps'] == '2' and rows[0.0]['first_failure_mps'] == '4'
    assert rows[0.0]['failed_criteria'] == 'a error'
    assert rows[180.0]['limit_mps'] == '' and rows[90.0]['first_failure_mps'] == ''
    assert rows[270.0]['note'] == found[270.0].note
    assert rows[270.0]['failing_cases'] == 'body.mass = 140 (1 case)'
    assert rows[90.0]['failing_cases'] == ''
    text = wind_limit.line(ordered)
    assert 'none at 180 deg' in text and '90 deg at least 4 m/s' in text
    assert '270 deg 0 m/s*' in text and 'non-monotone' in text


BASE = {'name': 'wl', 'base': 'zipline', 'duration': 5.0,
        'axes': {'wind.direction': {'values': [0.0, 90.0]},
                 'wind.speed': {'values': [0.0, 4.0]},
                 'body.mass': {'values': [60.0]}},
        'wind_limit': {'speed': 'wind.speed', 'direction': 'wind.direction'}}


def _with(**changes):
    doc = json.loads(json.dumps(BASE))
    for key, value in changes.items():
        if key.startswith('axes.'):
            doc['axes'][key[5:]] = value
        else:
            doc[key] = value
    return doc


@pytest.mark.parametrize('doc, message', [
    (_with(wind_limit={'speed': 'wind.sped'}),
     "wind_limit.speed = 'wind.sped': not an axis of this spec; allowed: a grid axis in m/s "
     '(wind.speed)'),
    (_with(wind_limit={'speed': 'body.mass'}), "wind_limit.speed = 'body.mass': not a wind "
     'speed in m/s'),
    (_with(wind_limit={'direction': 'wind.speed'}), "wind_limit.direction = 'wind.speed': not a"
     ' wind direction in deg'),
    (_with(**{'axes.wind.speed': {'uniform': [0.0, 8.0]}}, seed=1),
     "wind_limit.speed = 'wind.speed': a uniform axis; the limit is read off a grid"),
    (_with(wind_limit={'speed': 'wind.speed', 'angle': 'wind.direction'}),
     'wind_limit = {'),
    (_with(wind_limit=['wind.speed']), 'allowed is {speed: <axis>, direction: <axis>}'),
    (_with(**{'axes.resistance.wind_speed': {'values': [-2.0, 2.0]}},
           wind_limit={'speed': 'resistance.wind_speed'}),
     'must be speeds >= 0'),
    (_with(**{'axes.wind.direction': {'values': [0.0, 360.0]}}),
     '0 and 360 deg are the same direction'),
    (_with(**{'axes.wind.gust_direction': {'same_as': 'wind.dir'}}),
     "axes.wind.gust_direction.same_as = 'wind.dir': not another axis of this spec"),
    (_with(**{'axes.wind.gust_direction': {'same_as': 'wind.direction'},
              'axes.wind.vertical': {'same_as': 'wind.gust_direction'}}),
     "that axis is itself same_as 'wind.direction'"),
    (_with(**{'axes.wind.direction': {'values': [0.0, 90.0]},
              'axes.wind.vertical': {'same_as': 'wind.direction'}}),
     "axes.wind.vertical.same_as = 'wind.direction': parameter 'wind.vertical' = 90.0 is not "
     'allowed'),
    (_with(**{'axes.wind.gust_direction': {'same_as': 3}}), 'allowed is the name of another'),
])
def test_a_bad_wind_limit_or_link_is_named(doc, message):
    with pytest.raises(campaign.SpecError) as info:
        campaign.parse(doc)
    assert message in str(info.value)


def test_a_linked_axis_takes_the_other_axis_value_and_adds_no_case():
    from slide_sim.campaign.cases import generate
    spec = campaign.parse(_with(**{'axes.wind.gust_direction': {'same_as': 'wind.direction'}}))
    cases = generate(spec)
    assert spec.n_cases == len(cases) == 4
    assert all(c.varied['wind.gust_direction'] == c.varied['wind.direction'] for c in cases)
    assert {c.varied['wind.gust_direction'] for c in cases} == {0.0, 90.0}


def test_a_small_campaign_writes_the_limits_end_to_end(tmp_path):
    # The default line, a gust along the mean wind: 3 directions x 3 speeds x 2 riders, 12 s
    # rides judged by a limit on the lateral swing: only a wind across the line swings the
    # rider (the gust of IEC 61400-1 blows even in calm air, 2.6 m/s in class B).
    doc = {'name': 'small_wind', 'base': 'zipline', 'duration': 12.0,
           'overrides': {'resistance.side_drag_area': 0.7, 'wind.gust': 'eog',
                         'wind.gust_time': 2.0},
           'axes': {'wind.direction': {'values': [0.0, 90.0, 180.0]},
                    'wind.speed': {'values': [0.0, 5.0, 10.0]},
                    'body.mass': {'values': [40.0, 140.0]},
                    'wind.gust_direction': {'same_as': 'wind.direction'}},
           'criteria': {'swing': {'figure': 'lateral_swing_max_rad', 'max': 0.1},
                        'stays_on_line': {}},
           'wind_limit': {}}
    path = tmp_path / 'small.yaml'
    path.write_text(yaml.safe_dump(doc))
    out = tmp_path / 'out'
    done = subprocess.run([executable('slide_sim'), 'campaign', str(path),
                           '--out', str(out), '--serial'], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert 'wind limit (largest mean wind every rider passes):' in done.stdout
    table = pd.read_csv(out / 'results.csv')
    assert (table['wind.gust_direction'] == table['wind.direction']).all()
    rows = list(csv.DictReader(open(out / 'wind_limits.csv', encoding='utf-8')))
    assert [r['direction_deg'] for r in rows] == ['0', '90', '180']
    # The same limits, read off the table by hand: the largest speed up to which all pass.
    for r in rows:
        at = table[table['wind.direction'] == float(r['direction_deg'])]
        ok = at.groupby('wind.speed')['passed'].all()
        below = ok.index[~ok.to_numpy()]
        first = below.min() if len(below) else None
        expect = ok.index.max() if first is None else ok.index[ok.index < first].max()
        assert r['limit_mps'] == ('' if pd.isna(expect) else f'{expect:g}')
        assert r['first_failure_mps'] == ('' if first is None else f'{first:g}')
    by_direction = {r['direction_deg']: r for r in rows}
    assert by_direction['90']['limit_mps'] == '0'
    assert by_direction['90']['first_failure_mps'] == '5'
    assert by_direction['90']['failed_criteria'] == 'swing'
    assert by_direction['90']['failing_cases'].startswith('body.mass = ')
    assert by_direction['0']['limit_mps'] == by_direction['180']['limit_mps'] == '10'
    assert 'beyond the grid' in by_direction['0']['note']
    assert '90 deg 0 m/s' in done.stdout and '180 deg at least 10 m/s' in done.stdout
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['wind_limit']['speed'] == 'wind.speed'
    assert len(summary['wind_limit']['limits']) == 3
    assert {'wind_limits.csv', 'wind_limits.png'} <= set(summary['outputs'])
    assert (out / 'wind_limits.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    page = (out / 'report.html').read_text()
    assert '<h2>Wind limit</h2>' in page and 'alt="wind_limits.png"' in page
    # Resumed without its wind_limit section: the old limits do not stay beside the new
    # report as if they were its own; they are moved aside, not deleted.
    del doc['wind_limit']
    path.write_text(yaml.safe_dump(doc))
    again = subprocess.run([executable('slide_sim'), 'campaign', str(path),
                            '--out', str(out), '--serial'], capture_output=True, text=True,
                           timeout=120)
    assert again.returncode == 0, again.stderr
    assert not (out / 'wind_limits.csv').exists() and not (out / 'wind_limits.png').exists()
    moved = json.loads((out / 'summary.json').read_text())['stale_outputs']
    assert sorted(moved['files']) == ['wind_limits.csv', 'wind_limits.png']
    assert (Path(moved['moved_to']) / 'wind_limits.csv').read_text().startswith('direction')


def test_the_chart_draws_every_kind_of_limit(found, tmp_path):
    # none (at the centre), beyond the grid, non-monotone and unfinished, one chart.
    spec = campaign.parse(_with(**{'axes.wind.direction': {'values': [0.0, 45.0, 90.0, 180.0,
                                                                        270.0]},
                                   'axes.wind.speed': {'values': list(SPEEDS)}}))
    path = tmp_path / 'w.png'
    assert wind_limit.plot(spec, [found[d] for d in sorted(found)], str(path))
    assert path.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert not wind_limit.plot(spec, [], str(tmp_path / 'none.png'))


def test_the_shipped_wind_limit_campaign_parses_and_its_gust_follows_the_wind():
    spec = campaign.load('wind_limits')
    assert spec.wind_limit == {'speed': 'wind.speed', 'direction': 'wind.direction'}
    assert spec.overrides['wind.gust'] == 'eog'
    linked = {a.name: a.args for a in spec.axes if a.linked}
    assert linked == {'wind.gust_direction': ('wind.direction',)}
    assert spec.n_cases == 7 * 15 * 3
    # A heavy rope (its wind load includes the gust), the ground, and the wind's criteria.
    assert spec.base.endswith('zipline_controlled.yaml') and spec.overrides['ground.profile']
    for name in ('lateral_swing', 'rider_lateral_offset', 'ground_clearance',
                 'reaches_landing_zone', 'comes_to_rest_in_landing_zone'):
        assert name in spec.criteria


def test_the_gust_and_its_class_are_axes_the_report_draws(tmp_path):
    # Choice parameters as axes (wind.gust: none or eog; the turbulence class): the rides take
    # them, and the envelope and the pass map (a choice on one of its axes) are drawn.
    doc = {'name': 'gusts', 'base': 'zipline', 'duration': 4.0,
           'overrides': {'resistance.side_drag_area': 0.7, 'wind.gust_direction': 90.0,
                         'wind.gust_time': 0.5, 'wind.gust_period': 3.0},
           'axes': {'wind.gust': {'values': ['none', 'eog']},
                    'wind.turbulence_class': {'values': ['A', 'C']}},
           'report': {'x': 'wind.gust', 'series': 'wind.turbulence_class',
                      'figures': ['lateral_swing_max_rad']}}
    result = campaign.run(campaign.parse(doc), str(tmp_path), serial=True)
    swing = result.table.set_index(['wind.gust', 'wind.turbulence_class'])[
        'lateral_swing_max_rad']
    assert swing['none', 'A'] == swing['none', 'C'] == 0.0
    # The gust across the line swings the rider, more in class A (I_ref 0.16) than C (0.12).
    assert swing['eog', 'A'] > swing['eog', 'C'] > 0.0
    assert {'envelope.png', 'pass_map.png'} <= set(result.summary['outputs'])
