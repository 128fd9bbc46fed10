"""Several riders on one line through the command line: simulate's JSON, bad input, campaigns."""

import json
import os
import subprocess

from conftest import REPO, executable
import pandas as pd
import pytest
import yaml

from slide_sim import campaign, summary_text
from slide_sim.campaign import dispatch_limit


def slide_sim(*args, timeout=300):
    return subprocess.run([executable('slide_sim'), *args], capture_output=True, text=True,
                          timeout=timeout)


def _json(out):
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.timeout(600)
def test_two_riders_a_minute_apart_give_two_summaries_the_first_as_alone():
    alone = _json(slide_sim('simulate', 'zipline', '--json'))
    two = _json(slide_sim('simulate', 'zipline', '--set', 'dispatch.count=2', '--set',
                          'dispatch.interval_s=60', '--json'))
    assert len(two['riders']) == 2
    first, second = two['riders']
    # The default ride peaks long before the second rider leaves at 60 s.  The first rider's
    # peaks are folded on the fleet's 100 Hz grid, the lone rider's on the continuous ride
    # (docs/model.md, "Several riders"; test_riders compares the grid's with the grid's): a
    # sample cannot beat the located peak, and the figures both locate on the continuous ride
    # (the first device's entry, the furthest position) agree.
    assert first['max_speed_kmh'] <= alone['max_speed_kmh'] + 1e-9
    for key in ('first_device_entry_speed_kmh', 'max_position_m'):
        assert first[key] == pytest.approx(alone[key], abs=1e-6), key
    assert set(alone) - {'wall_time_s', 'steps', 'stop_reason', 'controller',
                         'line_controller', 'uncontrolled', 'config'} <= set(first)
    assert second['release_time_s'] == 60.0 and second['released'] is True
    assert two['collision_count'] == 0 and two['criteria']['no_collision']['pass']
    # The run's 90 s end the second rider's ride 30 s in: its figures are of the ride so far,
    # and the table says so (the first rider's ride was whole).
    assert second['max_position_m'] < 505.0 and second['rest_time_s'] is None
    rows = [line for line in summary_text.fleet_table(two).split('\n') if 'leaves at' in line]
    assert rows == ['  rider 0 (leaves at 0.0 s)', '  rider 1 (leaves at 60.0 s; still riding '
                    'at the end, 90.0 s: its ride so far)']


@pytest.mark.timeout(600)
def test_a_heavy_rider_eight_seconds_behind_a_light_one_in_a_headwind_collides():
    s = _json(slide_sim('simulate', 'zipline', '--set', 'dispatch.count=2', '--set',
                        'dispatch.interval_s=8', '--set', 'dispatch.masses=[40.0, 90.0]',
                        '--set', 'wind.speed=4', '--set', 'wind.direction=180', '--json'))
    assert s['collisions'] and s['min_gap_m'] is not None
    for key in ('time_s', 'position_m', 'riders', 'relative_speed_kmh'):
        assert key in s['collisions'][0]
    assert s['criteria']['no_collision']['pass'] is False
    table = slide_sim('simulate', 'zipline', '--set', 'dispatch.count=2', '--set',
                      'dispatch.interval_s=8', '--set', 'dispatch.masses=[40.0, 90.0]',
                      '--set', 'wind.speed=4', '--set', 'wind.direction=180')
    assert 'collision at t =' in table.stdout and 'rider 1 (leaves at 8.0 s)' in table.stdout


@pytest.mark.parametrize('args, fragment', [
    (['--set', 'dispatch.count=0'], "'dispatch.count' = 0"),
    (['--set', 'dispatch.count=2', '--set', 'dispatch.masses=[40.0]'],
     'one value per rider: dispatch.count = 2'),
    (['--set', 'dispatch.count=2', '--set', 'dispatch.interval_s=-3'],
     "'dispatch.interval_s' = -3"),
    (['--set', 'dispatch.count=3', '--set', 'dispatch.release_times=[0, 20, 10]'],
     'no earlier than the one before'),
])
def test_bad_dispatch_input_exits_2_with_one_line_naming_the_key(args, fragment):
    out = slide_sim('simulate', 'zipline', *args)
    assert out.returncode == 2
    assert fragment in out.stderr
    assert 'Traceback' not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def test_a_campaign_varies_the_interval_and_one_riders_mass():
    doc = {'name': 'tiny', 'base': 'zipline', 'overrides': {'dispatch.count': 2},
           'axes': {'dispatch.interval_s': {'values': [10.0, 50.0]},
                    'dispatch.masses[1]': {'values': [50.0, 110.0]}},
           'criteria': {'no_collision': {}}}
    spec = campaign.parse(doc)
    from slide_sim.campaign.cases import case_params, generate
    cases = generate(spec)
    assert len(cases) == 4
    params, _ = case_params(spec.payload(), cases[1].varied)
    assert params['dispatch.masses'] == '80.0 110.0'   # rider 0 keeps body.mass
    with pytest.raises(campaign.SpecError, match='dispatch.masses'):
        campaign.parse({**doc, 'axes': {'dispatch.masses[0]': {'values': [-1.0]}}})


@pytest.mark.timeout(900)
def test_the_shipped_dispatch_campaign_finds_the_minimum_safe_interval(tmp_path):
    out = tmp_path / 'out'
    done = slide_sim('campaign', os.path.join(REPO, 'config', 'campaigns', 'dispatch.yaml'),
                     '--out', str(out), timeout=900)
    assert done.returncode == 0, done.stderr
    summary = json.load(open(out / 'summary.json', encoding='utf-8'))
    d = summary['dispatch']
    assert 'minimum safe dispatch interval' in done.stdout
    # Read the limit off the table by hand: per envelope point the smallest interval from
    # which all pass; over the envelope the largest of those.
    table = pd.read_csv(out / 'results.csv')
    others = ['dispatch.masses[0]', 'dispatch.masses[1]', 'wind.direction']
    worst = 0.0
    for _, rows in table.groupby(others):
        ok = rows.groupby('dispatch.interval_s')['passed'].all().sort_index()
        safe = None
        for interval in reversed(ok.index):
            if not ok[interval]:
                break
            safe = interval
        assert safe is not None
        worst = max(worst, safe)
    assert d['min_safe_interval_s'] == worst
    assert d['throughput_riders_per_hour'] == pytest.approx(3600.0 / worst)
    # Heavy after light in the headwind needs the longest interval; the shortest fails.
    assert not table[table['dispatch.interval_s'] == 10.0]['passed'].all()
    assert 'Dispatch interval' in (out / 'report.html').read_text(encoding='utf-8')


def test_the_dispatch_limit_of_a_table_by_hand():
    spec = campaign.parse({'name': 'x', 'base': 'zipline', 'overrides': {'dispatch.count': 2},
                           'axes': {'dispatch.interval_s': {'values': [10.0, 20.0, 30.0]},
                                    'wind.direction': {'values': [0.0, 180.0]}},
                           'criteria': {'no_collision': {}}})
    df = pd.DataFrame({'dispatch.interval_s': [10.0, 20.0, 30.0] * 2,
                       'wind.direction': [0.0] * 3 + [180.0] * 3,
                       'passed': [False, True, True, True, False, True]})
    found = dispatch_limit.of_campaign(spec, df)
    # Tailwind: safe from 20 s; headwind: 20 s fails though 10 s passed, so safe from 30 s.
    assert [e['min_safe_interval_s'] for e in found['envelope']] == [20.0, 30.0]
    assert found['min_safe_interval_s'] == 30.0
    assert found['throughput_riders_per_hour'] == 120.0
    df.loc[5, 'passed'] = False
    assert dispatch_limit.of_campaign(spec, df)['min_safe_interval_s'] is None


def test_the_shipped_dispatch_spec_parses():
    doc = yaml.safe_load(open(os.path.join(REPO, 'config', 'campaigns', 'dispatch.yaml'),
                              encoding='utf-8'))
    spec = campaign.parse(doc)
    assert spec.n_cases == 56
