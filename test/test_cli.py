"""The headless ``slide_sim`` console script, run as a user runs it."""

import json
import os
import subprocess

from conftest import bin_dir
import pytest

BIN = bin_dir()


def slide_sim(*args, check=False):
    return subprocess.run([os.path.join(BIN, 'slide_sim'), *args], capture_output=True,
                          text=True, timeout=120, check=check)


def test_simulate_json_has_the_documented_fields_on_the_last_line():
    out = slide_sim('simulate', 'paper_long_mass', '--json', check=True)
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    for key in ('arrival_time_s', 'arrival_speed_kmh', 'rider_arrival_speed_kmh',
                'trolley_arrival_speed_kmh', 'passed_support', 'max_speed_kmh',
                'rider_max_speed_kmh', 'trolley_max_speed_kmh', 'max_tension_n', 'max_sag_m',
                'theta_min_rad', 'theta_max_rad', 'rider_max_decel_g', 'trolley_max_decel_g',
                'energy_drift_rel', 'sim_time_s', 'wall_time_s', 'criteria', 'criteria_failed'):
        assert key in summary
    assert summary['sim_time_s'] == pytest.approx(60.0)
    assert summary['max_speed_kmh'] == pytest.approx(127.0, abs=1.0)
    assert summary['energy_drift_rel'] < 1e-7


def test_stop_on_arrival_ends_at_the_arrival_and_set_overrides(repo):
    out = slide_sim('simulate', os.path.join(repo, 'config', 'paper_short_mass.yaml'),
                    '--json', '--stop-on-arrival', '--set', 'body.mass=100', check=True)
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    assert summary['arrival_time_s'] is not None
    assert summary['sim_time_s'] == pytest.approx(summary['arrival_time_s'], abs=1e-12)
    assert summary['arrival_speed_kmh'] > 50.0


def test_duration_flag_and_a_run_that_never_arrives():
    out = slide_sim('simulate', 'zipline', '--json', '--duration', '2', check=True)
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    assert summary['sim_time_s'] == pytest.approx(2.0)
    assert summary['arrival_time_s'] is None and summary['arrival_speed_kmh'] is None


def test_human_summary_is_a_table():
    out = slide_sim('simulate', 'zipline', '--duration', '1', check=True)
    assert 'trolley max speed' in out.stdout and 'km/h' in out.stdout
    # Every acceleration is named for its body; an event that did not happen reads "never",
    # another missing figure "not reached", either without a unit.
    assert 'rider max deceleration' in out.stdout and 'trolley max deceleration' in out.stdout
    assert ' max deceleration' not in out.stdout.replace('rider max', '').replace(
        'trolley max', '')
    arrival = next(t for t in out.stdout.splitlines() if 'arrival at the lower support' in t)
    assert arrival.split()[-1] == 'never'
    entry = next(t for t in out.stdout.splitlines() if 'entry speed into the first' in t)
    assert entry.split()[-2:] == ['not', 'reached']


def test_passing_a_support_is_said_on_stderr_and_in_the_json():
    out = slide_sim('simulate', 'paper_long_mass', '--json', '--duration', '30', check=True)
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    assert summary['passed_support']['support'] == 'lower'
    assert 'stays_on_line' in summary['criteria_failed']
    assert 'passed the lower support at t = 25.19' in out.stderr
    ok = slide_sim('simulate', 'paper_long_mass', '--json', '--stop-on-arrival', check=True)
    assert 'passed' not in ok.stderr


@pytest.mark.parametrize('args, fragment', [
    (['--set', 'body.mass=-5'], "'body.mass' = -5"),
    (['--set', 'initial.position=700'], 'strictly between the supports'),
    (['--set', 'trolley.mass=0', '--set', 'body.radius_of_gyration=0'], 'singular'),
    (['--set', 'cable.length=nan'], 'finite number'),
    (['--set', 'nonsense'], 'name=value'),
    (['--duration', '0'], '--duration'),
])
def test_bad_input_exits_2_with_a_clear_message_and_no_traceback(args, fragment):
    out = slide_sim('simulate', 'zipline', *args)
    assert out.returncode == 2
    assert fragment in out.stderr
    assert 'Traceback' not in out.stderr


def test_missing_config_names_the_shipped_scenarios():
    out = slide_sim('simulate', 'no_such_scenario')
    assert out.returncode == 2 and 'paper_long_mass' in out.stderr


def test_scenarios_lists_the_shipped_configs():
    out = slide_sim('scenarios', '--paths', check=True)
    for name in ('zipline', 'paper_long_mass', 'paper_short_pendulum'):
        assert name in out.stdout
    assert 'share/slide_sim/config' in out.stdout
