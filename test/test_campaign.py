"""Design campaigns: executors agree to the bit, resume after kill -9, bad specs, the paper.

Real parts: a real process pool, a real Dask LocalCluster with worker processes, the real
``slide_sim`` command, Parquet and CSV files read back with pandas/pyarrow.
"""

import json
import os
import signal
import subprocess
import sys
import time

from conftest import executable
import pandas as pd
import pytest
import yaml

from slide_sim import campaign
from slide_sim.campaign.store import JOURNAL

SLIDE_SIM = executable('slide_sim')  # through the ament index, as on a colcon workspace

# 3 masses x 2 winds x 2 draws = 12 short rides, with a Monte Carlo axis and the controller.
SMALL = {
    'name': 'small', 'base': 'paper_long_mass',
    'overrides': {'resistance.drag_area': 0.5, 'brake.max_force': 3000.0},
    'duration': 30.0, 'stop_on_arrival': True,
    'axes': {'body.mass': {'values': [40.0, 90.0, 150.0]},
             'resistance.wind_speed': {'range': [-4.0, 4.0, 8.0]},
             'resistance.rolling': {'uniform': [0.0, 0.004]}},
    'samples': 2, 'seed': 7,
    'controller': {'callable': 'slide_sim.control.braking_curve:for_ride',
                   'settings': {'zone.start': 300.0, 'zone.stop': 560.0}},
    'criteria': {'arrival_speed': {}, 'rider_deceleration': {}},
}


def write_spec(tmp_path, doc, name='spec.yaml'):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def cli(*args, **kwargs):
    return subprocess.run([SLIDE_SIM, 'campaign', *args], capture_output=True, text=True,
                          timeout=600, **kwargs)


def test_serial_pool_and_dask_give_identical_tables(tmp_path):
    spec = campaign.parse(SMALL)
    serial = campaign.run(spec, str(tmp_path / 'serial'), serial=True)
    pool = campaign.run(spec, str(tmp_path / 'pool'), workers=2, batch=1)
    dask = campaign.run(spec, str(tmp_path / 'dask'), dask='local', workers=2, batch=3)
    assert serial.ran == pool.ran == dask.ran == 12
    assert serial.table['error'].eq('').all()
    for other in (pool, dask):
        assert serial.table.equals(other.table)
        for name in ('results.parquet', 'results.csv'):
            a = (tmp_path / 'serial' / name).read_bytes()
            assert a == (tmp_path / other.out.rsplit('/', 1)[1] / name).read_bytes(), name
    # What was written is what was computed: Parquet read back by pyarrow, CSV by pandas.
    back = pd.read_parquet(tmp_path / 'pool' / 'results.parquet', engine='pyarrow')
    assert back.equals(serial.table)
    csv = pd.read_csv(tmp_path / 'dask' / 'results.csv')
    assert csv['max_speed_kmh'].tolist() == serial.table['max_speed_kmh'].tolist()
    # Columns: case_id, every varied parameter by name, the simulate --json keys, verdicts.
    for column in ('case_id', 'body.mass', 'resistance.rolling', 'arrival_speed_kmh',
                   'rider_max_decel_g', 'max_tension_n', 'arrival_speed', 'rider_deceleration',
                   'passed'):
        assert column in serial.table.columns
    # The draws are seeded: inside their bounds, two per grid point, all different.
    rolling = serial.table['resistance.rolling']
    assert rolling.between(0.0, 0.004).all() and rolling.nunique() == 12
    # A second run into the same folder runs nothing and gives the same table.
    again = campaign.run(spec, str(tmp_path / 'serial'), serial=True)
    assert again.ran == 0 and again.skipped == 12 and again.table.equals(serial.table)
    # Changed criteria judge the kept rides anew, without running them again.
    strict = campaign.parse({**SMALL, 'criteria': {'rider_deceleration': {'max': 0.0}}})
    judged = campaign.run(strict, str(tmp_path / 'serial'), serial=True)
    assert judged.ran == 0 and not judged.table['rider_deceleration'].any()
    assert serial.table['rider_deceleration'].all()


def test_the_collector_is_kept_off_the_live_objects_only_while_a_campaign_runs(tmp_path,
                                                                              monkeypatch):
    """A campaign freezes what is alive (0.45 s of collections a run) and gives it back."""
    import gc

    from slide_sim.campaign import report
    seen = []
    write_all = report.write_all

    def watched(*args, **kwargs):
        seen.append(gc.get_freeze_count())
        return write_all(*args, **kwargs)
    monkeypatch.setattr(report, 'write_all', watched)
    before = gc.get_freeze_count()
    small = campaign.parse({**SMALL, 'axes': {'body.mass': {'values': [40.0, 90.0]}},
                            'samples': 1, 'controller': None})
    for how in ({'serial': True}, {'workers': 2}):
        campaign.run(small, str(tmp_path / str(len(seen))), **how)
        assert gc.get_freeze_count() == before  # a caller that goes on keeps no garbage
    assert len(seen) == 2 and all(n > before for n in seen)  # frozen before the report


def test_batches_are_sized_from_a_warm_ride_where_the_ride_time_sets_them(monkeypatch):
    # The probe is the process's first ride, slowed by the kernels' load: a cold time that
    # would set the batch size (a second here: one case a batch) is replaced by a second,
    # warm ride's; where the balance bound sets the size anyway, no second ride is run.
    from slide_sim.campaign import execute, runner
    spec = campaign.parse({**SMALL, 'controller': None})
    warm = []
    real = runner.probe

    def probe(s):
        summary, seconds = real(s)
        warm.append(seconds)
        return summary, seconds

    monkeypatch.setattr(runner, 'probe', probe)
    size = runner._batch_size(spec, 10_000, 2, 1.0)
    assert len(warm) == 1 and size == execute.batch_size(10_000, 2, warm[0])
    assert execute.batch_size(10_000, 2, 1.0) == 1  # what the cold time alone gave
    warm.clear()
    assert runner._batch_size(spec, 12, 2, 0.1) == execute.batch_size(12, 2, 0.1) == 2
    assert warm == []


def test_resume_after_kill_9_loses_only_cases_in_flight_and_duplicates_none(tmp_path):
    doc = {**SMALL, 'controller': None, 'duration': 60.0, 'samples': 8,
           'criteria': {'arrival_speed': {}}}
    del doc['controller']
    spec_path = write_spec(tmp_path, doc)
    out = tmp_path / 'out'
    journal = out / JOURNAL
    proc = subprocess.Popen([SLIDE_SIM, 'campaign', spec_path, '--out', str(out), '--workers',
                             '2', '--batch-size', '2'], start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:
        if journal.exists() and journal.read_bytes().count(b'\n') >= 6:
            break
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)   # the run and its workers, mid-run
    proc.wait()
    kept = journal.read_bytes().count(b'\n')
    assert 6 <= kept < 48, kept
    # Tear the journal as a kill during a write would: half a line at the end.
    with open(journal, 'ab') as stream:
        stream.write(b'{"case_id": "0123')
    done = cli(spec_path, '--out', str(out), '--workers', '2')
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['skipped_already_done'] == kept       # nothing finished was lost
    assert summary['ran'] == 48 - kept                   # only the rest ran
    ids = [json.loads(line)['case_id'] for line in journal.read_text().splitlines()]
    assert len(ids) == len(set(ids)) == 48               # no duplicate, nothing missing
    table = pd.read_parquet(out / 'results.parquet')
    assert table['case_index'].tolist() == list(range(48))
    fresh = campaign.run(campaign.load(spec_path), str(tmp_path / 'fresh'), serial=True)
    assert table.equals(fresh.table)                     # resumed = uninterrupted, to the bit


BAD = [
    ({'axes': {'body.mas': {'values': [80.0]}}}, "unknown parameter 'body.mas'"),
    ({'axes': {'body.mass': {'values': [80.0, -3.0]}}}, "'body.mass' = -3.0"),
    ({'overrides': {'resistance.wind_speed': 500.0}}, "'resistance.wind_speed' = 500.0"),
    ({'axes': {'body.mass': {'uniform': [90.0, 40.0]}}, 'seed': 1},
     'impossible distribution'),
    ({'axes': {'body.mass': {'normal': [90.0, 0.0]}}, 'seed': 1}, 'impossible distribution'),
    ({'axes': {'body.mass': {'normal': [90.0, 200.0]}}, 'seed': 1, 'samples': 50},
     "'body.mass' = -"),
    ({'axes': {'body.mass': {'uniform': [40.0, 150.0]}}}, 'need an integer seed'),
    ({'criteria': {'no_impact': {'figure': 'end_stop_impact_speed_kmhh', 'max': 0.0}}},
     "figure 'end_stop_impact_speed_kmhh' does not exist"),
    ({'criteria': {'anchor_force': {}}}, 'needs breaking_load_n'),
    ({'base': 'no_such_scenario'}, "base = 'no_such_scenario'"),
    ({'controller': {'callable': 'no_such_module:law'}}, "cannot import 'no_such_module'"),
    ({'controller': {'callable': 'slide_sim.control.braking_curve:for_ride',
                     'settings': {'zone.start': 600.0}}}, 'greater than zone.start'),
    ({'axes': {'body.mass': {'range': [40.0, 150.0, 0.0]}}}, 'step > 0'),
    ({'colour': 'red'}, "unknown key(s) 'colour'"),
]


@pytest.mark.parametrize('change, message', BAD, ids=[m for _, m in BAD])
def test_a_bad_spec_is_named_and_no_case_runs(tmp_path, change, message):
    doc = {'name': 'bad', 'base': 'paper_long_mass', 'duration': 5.0,
           'axes': {'body.mass': {'values': [80.0]}}, **change}
    out = tmp_path / 'out'
    result = cli(write_spec(tmp_path, doc), '--out', str(out))
    assert result.returncode == 2, result.stderr
    assert message in result.stderr
    assert 'Traceback' not in result.stderr
    assert not out.exists()                              # nothing ran, nothing written


def test_bad_command_lines_exit_2(tmp_path):
    for args, message in ((['/nonexistent.yaml', '--out', str(tmp_path)], 'no such file'),
                          ([str(tmp_path), '--out', str(tmp_path / 'o')], 'a directory'),
                          (['paper_envelope', '--out', str(tmp_path), '--dask', 'foo'],
                           '--dask'),
                          (['paper_envelope'], '--out DIR')):
        result = cli(*args)
        assert result.returncode == 2 and message in result.stderr, (args, result.stderr)
        assert 'Traceback' not in result.stderr


def test_the_paper_envelope_agrees_with_single_simulate_runs(tmp_path):
    out = tmp_path / 'paper'
    result = cli('paper_envelope', '--out', str(out), '--workers', '2')
    assert result.returncode == 0, result.stderr
    table = pd.read_parquet(out / 'results.parquet')
    assert len(table) == 12 * 9 and set(table['body.mass']) == {40.0 + 10 * k
                                                                 for k in range(12)}
    assert (out / 'report.html').read_text().count('data:image/png;base64,') == 2
    # Physics sanity of the envelope (outside the code): heavier and downwind arrive faster.
    calm = table[table['resistance.wind_speed'] == 0.0].sort_values('body.mass')
    assert calm['arrival_speed_kmh'].is_monotonic_increasing
    heavy = table[table['body.mass'] == 150.0].sort_values('resistance.wind_speed')
    assert heavy['arrival_speed_kmh'].is_monotonic_increasing
    for index in (0, 53, 107):
        row = table.iloc[index]
        run = subprocess.run(
            [SLIDE_SIM, 'simulate', 'paper_long_mass', '--json', '--stop-on-arrival',
             '--duration', '60', '--set', 'resistance.drag_area=0.5',
             '--set', f"body.mass={float(row['body.mass'])!r}",
             '--set', f"resistance.wind_speed={float(row['resistance.wind_speed'])!r}"],
            capture_output=True, text=True, timeout=120, check=True)
        single = json.loads(run.stdout.splitlines()[-1])
        for key in ('arrival_time_s', 'arrival_speed_kmh', 'max_speed_kmh', 'max_tension_n',
                    'max_sag_m', 'rider_max_decel_g', 'energy_drift_rel', 'integrator_steps'):
            value = row[key]
            expected = single[key]
            if expected is None:
                assert pd.isna(value), key
            else:
                assert value == expected, (index, key, value, expected)


def test_rerun_records_the_campaigns_ride(tmp_path):
    from slide_sim import analysis
    spec_path = write_spec(tmp_path, SMALL)
    out = tmp_path / 'out'
    assert cli(spec_path, '--out', str(out), '--serial').returncode == 0
    table = pd.read_parquet(out / 'results.parquet')
    case = table.loc[table['max_speed_kmh'].idxmax()]    # the fastest: it brakes
    mcap = tmp_path / 'case.mcap'
    result = cli(spec_path, '--rerun', case['case_id'], '--out', str(mcap))
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout.splitlines()[-1])
    assert summary['matches_campaign'] is True
    assert summary['max_speed_kmh'] == case['max_speed_kmh']
    run = analysis.load(str(mcap))                  # the recording reads back
    assert run.summary['complete'] and max(run.derived['brake_force']) > 0.0
    bad = cli(spec_path, '--rerun', 'ffffffffffffffff', '--out', str(mcap))
    assert bad.returncode == 2 and 'no case of this spec' in bad.stderr


def test_rerun_of_a_ride_without_a_controller_matches_its_row(tmp_path):
    # The campaign integrated it in one call; the recording steps it tick by tick.  Its
    # figures agree to the integrator's accuracy (not to the bit), and the rerun says so.
    from slide_sim.campaign.ride import same_ride
    doc = {k: v for k, v in SMALL.items() if k != 'controller'}
    spec_path = write_spec(tmp_path, doc)
    out = tmp_path / 'out'
    assert cli(spec_path, '--out', str(out), '--serial').returncode == 0
    case = pd.read_parquet(out / 'results.parquet').iloc[0]
    result = cli(spec_path, '--rerun', case['case_id'], '--out', str(tmp_path / 'c.mcap'))
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout.splitlines()[-1])
    assert summary['matches_campaign'] is True
    assert summary['integrator_steps'] > 2 * case['integrator_steps']  # it was stepped
    assert summary['max_speed_kmh'] == pytest.approx(case['max_speed_kmh'], rel=1e-6)
    # The comparison is not blind: one figure 1e-5 off is another ride.
    row = {'max_speed_kmh': 100.0, 'integrator_steps': 700}
    assert same_ride(row, {'max_speed_kmh': 100.0 + 1e-7, 'integrator_steps': 6000})
    assert not same_ride(row, {'max_speed_kmh': 100.001, 'integrator_steps': 700})


# The command line itself, with the Dask workers' heartbeat every 1 ms instead of 0.5 s: a
# heartbeat in flight when the cluster closes is then likely (a traceback on stderr in 4 of 10
# Ctrl-C's before the workers were quieted and the press held out of distributed's sync()).
RACY_HEARTBEAT = ('import sys, distributed.scheduler as s; s.heartbeat_interval = lambda n: '
                  '0.001; from slide_sim.cli import main; sys.exit(main(sys.argv[1:]))')


@pytest.mark.parametrize('command, how', [
    ([SLIDE_SIM], []), ([SLIDE_SIM], ['--dask', 'local']),
    ([sys.executable, '-c', RACY_HEARTBEAT], ['--dask', 'local'])],
    ids=['pool', 'dask', 'dask-1ms-heartbeat'])
def test_ctrl_c_keeps_everything_finished(tmp_path, command, how):
    out = tmp_path / 'out'
    journal = out / JOURNAL
    proc = subprocess.Popen([*command, 'campaign', 'paper_envelope', '--out', str(out),
                             '--workers', '2', '--batch-size', '2', *how],
                            start_new_session=True, stdout=subprocess.PIPE, cwd=tmp_path,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while not (journal.exists() and journal.read_bytes().count(b'\n') >= 4):
        assert time.monotonic() < deadline and proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)   # what a terminal's Ctrl-C does: the whole group
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    assert 'interrupted: everything finished is kept' in err
    assert 'Traceback' not in err
    kept = journal.read_bytes().count(b'\n')
    assert kept < 108
    table = pd.read_parquet(out / 'results.parquet')
    assert len(table) == kept and table['case_id'].is_unique


def test_a_ctrl_c_inside_a_dask_call_is_raised_at_the_wait_for_the_next_batch():
    # Raised inside distributed's sync() (future.result(), scatter...), a KeyboardInterrupt
    # makes its event loop log a NameError traceback; so the press is held until the wait.
    from slide_sim.campaign.execute import _held_ctrl_c
    # A run started in the background (nohup ... &) inherits SIGINT ignored: this test needs
    # Python's own Ctrl-C (KeyboardInterrupt) in place, as in a terminal, and puts back the
    # inherited one after.
    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _ctrl_c_held_then_raised_at_the_wait(_held_ctrl_c)
    finally:
        signal.signal(signal.SIGINT, inherited)


def _ctrl_c_held_then_raised_at_the_wait(_held_ctrl_c):
    before = signal.getsignal(signal.SIGINT)
    with _held_ctrl_c() as points:
        try:                                     # (not left to stop the whole test run)
            os.kill(os.getpid(), signal.SIGINT)  # as if during future.result()
            for _ in range(100):                 # the handler runs here, between bytecodes
                time.sleep(0.001)
        except KeyboardInterrupt:
            pytest.fail('Ctrl-C was raised inside the call, not held for the wait')
        with pytest.raises(KeyboardInterrupt):
            points.next(iter([1]))
        assert points.next(iter([2])) == 2       # that press is spent

    waited = []

    def slow_wait():                             # as_completed blocking on the next batch
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(30)
        waited.append(True)
        yield 3

    with _held_ctrl_c() as points:
        with pytest.raises(KeyboardInterrupt):
            points.next(slow_wait())
        assert not waited                        # raised in the wait, not after it
    assert signal.getsignal(signal.SIGINT) is before


def test_the_workers_of_our_own_local_cluster_log_nothing(capfd):
    # Their failures reach the client (a row's error, a future's exception); what they log
    # goes to this command's stderr, and at close it is a heartbeat's traceback.
    import logging

    from distributed import Client, LocalCluster

    from slide_sim.campaign.execute import _quiet_worker_logs

    def log(text):
        logging.getLogger('distributed.worker').error(text)

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        client.run(log, 'slide_sim-before-the-plugin')
        client.register_plugin(_quiet_worker_logs(), name='quiet')
        client.run(log, 'slide_sim-after-the-plugin')
    err = capfd.readouterr().err
    assert 'slide_sim-before-the-plugin' in err  # the worker's stderr is this one's
    assert 'slide_sim-after-the-plugin' not in err
