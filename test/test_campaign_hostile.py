"""Campaigns under hostile input: each is refused before any ride, or ends cleanly.

The real ``slide_sim campaign`` command, a real process pool, real signals; every case has a
subprocess timeout, so a regression to a hang fails the test instead of freezing the run.
"""

import json
import os
import signal
import subprocess
import time

from conftest import bin_dir
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
import pandas as pd
import pytest
import yaml

from slide_sim import campaign
from slide_sim.campaign.spec_criteria import RESERVED
from slide_sim.campaign.store import JOURNAL

SLIDE_SIM = os.path.join(bin_dir(), 'slide_sim')
BASE = {'name': 'hostile', 'base': 'paper_short_mass', 'duration': 3.0,
        'axes': {'body.mass': {'values': [80.0, 90.0]}},
        'criteria': {'arrival_speed': {}}}


def write_spec(tmp_path, doc, name='spec.yaml'):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def cli(*args, timeout=300):
    return subprocess.run([SLIDE_SIM, 'campaign', *map(str, args)], capture_output=True,
                          text=True, timeout=timeout)


def refused(out, fragment):
    assert out.returncode == 2, out.stderr
    assert fragment in out.stderr and 'Traceback' not in out.stderr, out.stderr


@pytest.mark.parametrize('name', ['error', 'case_id', 'passed', 'case_index',
                                  'max_speed_kmh', 'arrival_speed_kmh'])
def test_a_criterion_named_like_a_results_column_is_refused_before_any_ride(tmp_path, name):
    doc = {**BASE, 'duration': 1e5,  # a ride would take long: the refusal comes first
           'criteria': {name: {'figure': 'max_speed_kmh', 'max': 100.0}}}
    out = tmp_path / 'out'
    refused(cli(write_spec(tmp_path, doc), '--out', out, '--serial', timeout=120),
            f'the name {name!r} is' if name in RESERVED
            else f'the name {name!r} is a figure of the summary')
    assert not out.exists()


@pytest.mark.parametrize('where, fragment', [
    ('file', 'that is a file'), ('under_file', 'is a file, not a folder'),
    ('/sys/kernel/slide_sim_out', 'cannot write results there')])
def test_an_out_that_cannot_take_results_is_refused_before_the_probe_ride(tmp_path, where,
                                                                          fragment):
    (tmp_path / 'file').write_text('mine\n')
    out = {'file': tmp_path / 'file', 'under_file': tmp_path / 'file' / 'out'}.get(where, where)
    doc = {**BASE, 'duration': 1e5}  # the probe ride would take long
    refused(cli(write_spec(tmp_path, doc), '--out', out, '--serial', timeout=120), fragment)
    assert (tmp_path / 'file').read_text() == 'mine\n'


def test_an_out_holding_another_specs_results_is_refused_unless_replace(tmp_path):
    out = tmp_path / 'out'
    first = cli(write_spec(tmp_path, BASE, 'a.yaml'), '--out', out, '--serial')
    assert first.returncode == 0, first.stderr
    before = {p: (out / p).read_bytes() for p in ('summary.json', 'report.html', JOURNAL)}
    other = {**BASE, 'name': 'other', 'axes': {'body.mass': {'values': [100.0, 110.0]}}}
    spec = write_spec(tmp_path, other, 'b.yaml')
    refused(cli(spec, '--out', out, '--serial'), "campaign 'hostile'")
    assert {p: (out / p).read_bytes() for p in before} == before  # nothing replaced
    # The same spec again resumes (its cases are all there); a grown grid too.
    grown = {**BASE, 'axes': {'body.mass': {'values': [80.0, 90.0, 100.0]}}}
    again = cli(write_spec(tmp_path, grown, 'a2.yaml'), '--out', out, '--serial')
    assert again.returncode == 0 and '(1 run now, 2 already done)' in again.stdout
    replaced = cli(spec, '--out', out, '--serial', '--replace')
    assert replaced.returncode == 0, replaced.stderr
    aside = [p for p in out.iterdir() if p.name.startswith('replaced-')]
    assert len(aside) == 1 and 'moved into' in replaced.stderr
    assert (aside[0] / JOURNAL).read_bytes().count(b'\n') == 3   # every old result kept
    assert json.loads((out / 'summary.json').read_text())['name'] == 'other'


def test_a_report_figure_that_is_no_figure_is_refused_and_nothing_is_moved(tmp_path):
    # A typo in report.figures was left out of envelope.png without a word.
    out = tmp_path / 'out'
    assert cli(write_spec(tmp_path, BASE, 'a.yaml'), '--out', out, '--serial').returncode == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    other = {**BASE, 'name': 'other', 'axes': {'body.mass': {'values': [100.0, 110.0]}},
             'report': {'x': 'body.mass', 'figures': ['max_speed_kmh', 'arival_speed_kmh']}}
    spec = write_spec(tmp_path, other, 'b.yaml')
    refused(cli(spec, '--out', out, '--serial', '--replace'),
            "report.figures: 'arival_speed_kmh' not in this ride's summary")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before  # nothing moved
    with pytest.raises(campaign.SpecError, match='arrival_speed_kmh, '):  # the list of names
        campaign.run(campaign.parse(other), str(tmp_path / 'new'), serial=True)
    assert not (tmp_path / 'new').exists()


@pytest.mark.parametrize('doc, fragment', [
    ({**BASE, 'duration': 1.0e7, 'axes': {'body.mass': {'values': [80.0]}}},
     'duration = 10000000.0: at sim.rate 100 Hz a ride is 1e+09 steps, allowed is at most'),
    ({**BASE, 'duration': 10000.0, 'overrides': {'sim.rate': 10000.0}},
     'a ride is 1e+08 steps'),
    ({**BASE, 'duration': 9e4, 'axes': {'body.mass': {'linspace': [60.0, 120.0, 2000]}}},
     '2000 cases of duration 90000 s'),
])
def test_a_campaign_that_could_not_finish_is_refused_before_any_ride(tmp_path, doc, fragment):
    out = tmp_path / 'out'
    refused(cli(write_spec(tmp_path, doc), '--out', out, '--serial', timeout=120), fragment)
    assert not out.exists()


@pytest.mark.parametrize('value', [['wind.speed'], {'a': 'wind.speed'}, 3])
def test_a_wind_limit_naming_no_axis_name_is_refused(tmp_path, value):
    doc = {**BASE, 'wind_limit': {'speed': value}}
    refused(cli(write_spec(tmp_path, doc), '--out', tmp_path / 'out', '--serial',
                timeout=120), f'wind_limit.speed = {value!r}: not an axis of this spec')


def test_an_out_that_holds_the_spec_or_the_base_as_an_output_is_refused(tmp_path):
    out = tmp_path / 'out'
    out.mkdir()
    spec = write_spec(out, BASE, 'results.csv')
    before = (out / 'results.csv').read_bytes()
    refused(cli(spec, '--out', out, '--serial'), f'the spec {spec} is its results.csv')
    assert (out / 'results.csv').read_bytes() == before and len(list(out.iterdir())) == 1
    base = out / 'summary.json'
    base.write_text('{"/**": {"ros__parameters": {"body.mass": 80.0}}}\n')
    spec = write_spec(tmp_path, {**BASE, 'base': str(base)})
    refused(cli(spec, '--out', out, '--serial'), 'the base')
    assert len(list(out.iterdir())) == 2 and 'ros__parameters' in base.read_text()


@pytest.mark.parametrize('n', ['0', '-1', '100000'])
def test_a_worker_count_beyond_the_machine_is_refused_before_any_ride(tmp_path, n):
    # A forking pool starts every worker at once: 100000 was 100000 processes.
    doc = {**BASE, 'duration': 1e5}  # the probe ride would take long
    out = tmp_path / 'out'
    result = cli(write_spec(tmp_path, doc), '--out', out, '--workers', n, timeout=120)
    limit = 4 * len(os.sched_getaffinity(0))
    refused(result, f'--workers {n}: allowed is an integer from 1 to {limit} (4 x the')
    assert not out.exists()


def test_an_unreachable_dask_scheduler_is_named(tmp_path):
    out = cli(write_spec(tmp_path, BASE), '--out', tmp_path / 'out', '--dask',
              'tcp://127.0.0.1:1', timeout=180)
    refused(out, '--dask tcp://127.0.0.1:1: no Dask scheduler answered there within')


@pytest.mark.parametrize('axes, fragment', [
    ({'body.mass': {'linspace': [40.0, 150.0, 10**9]}}, 'give 1e+09 cases'),
    ({'body.mass': {'range': [40.0, 150.0, 1e-7]}}, 'at most 1000000'),
    ({'body.mass': {'linspace': [40.0, 150.0, 10**4]},
      'resistance.wind_speed': {'linspace': [-5.0, 5.0, 10**3]}}, 'give 1e+07 cases'),
])
def test_huge_case_counts_are_refused_before_anything_is_built(tmp_path, axes, fragment):
    doc = {**BASE, 'axes': axes}
    refused(cli(write_spec(tmp_path, doc), '--out', tmp_path / 'out', timeout=60), fragment)


def test_damaged_journal_lines_are_skipped_with_a_warning_and_run_again(tmp_path):
    spec = write_spec(tmp_path, BASE)
    out = tmp_path / 'out'
    assert cli(spec, '--out', out, '--serial').returncode == 0
    journal = out / JOURNAL
    lines = journal.read_bytes().splitlines(keepends=True)
    # One good row replaced by {}, plus a row of another shape and a line of garbage.
    journal.write_bytes(lines[0] + b'{}\n{"case_id": 5}\nnot json\n')
    again = cli(spec, '--out', out, '--serial')
    assert again.returncode == 0, again.stderr
    assert '3 damaged line(s) skipped' in again.stderr and 'Traceback' not in again.stderr
    assert '(1 run now, 1 already done)' in again.stdout
    table = pd.read_parquet(out / 'results.parquet')
    assert table['case_index'].tolist() == [0, 1]


def _children(pid: int) -> list[int]:
    out = subprocess.run(['ps', '-o', 'pid=', '--ppid', str(pid)], capture_output=True,
                         text=True, timeout=30)
    return [int(p) for p in out.stdout.split()]


def _alive(pid: int) -> bool:
    try:
        with open(f'/proc/{pid}/stat') as stream:
            return stream.read().split()[2] != 'Z'
    except OSError:
        return False


def test_the_pool_workers_end_with_a_parent_killed_with_sigkill(tmp_path):
    doc = {**BASE, 'duration': 60.0,
           'axes': {'body.mass': {'linspace': [40.0, 150.0, 400]}}}
    out = tmp_path / 'out'
    proc = subprocess.Popen([SLIDE_SIM, 'campaign', write_spec(tmp_path, doc), '--out',
                             str(out), '--workers', '2', '--batch-size', '1'],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    workers = []
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and len(workers) < 2:
        assert proc.poll() is None, proc.communicate()
        if (out / JOURNAL).exists() and (out / JOURNAL).read_bytes().count(b'\n') >= 2:
            workers = _children(proc.pid)
        time.sleep(0.1)
    assert len(workers) >= 2, workers
    os.kill(proc.pid, signal.SIGKILL)   # the parent alone, as the OOM killer would
    proc.wait(timeout=30)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.1)
    alive = [w for w in workers if _alive(w)]
    for w in alive:  # do not leave them behind for the next test
        os.kill(w, signal.SIGKILL)
    assert not alive, f'workers {alive} outlived their parent'


@pytest.mark.parametrize('how', [[], ['--dask', 'local']], ids=['pool', 'dask'])
def test_ctrl_c_twice_still_writes_the_summary_and_the_report(tmp_path, how):
    out = tmp_path / 'out'
    journal = out / JOURNAL
    proc = subprocess.Popen([SLIDE_SIM, 'campaign', 'paper_envelope', '--out', str(out),
                             '--workers', '2', '--batch-size', '2', *how],
                            start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while not (journal.exists() and journal.read_bytes().count(b'\n') >= 4):
        assert time.monotonic() < deadline and proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    # Then press again every 50 ms until it exits: some presses land while the pool shuts
    # down and some while the tables, the plots and the report are written.
    deadline = time.monotonic() + 300
    while proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
        try:
            os.killpg(proc.pid, signal.SIGINT)
        except ProcessLookupError:
            break
    _, err = proc.communicate(timeout=300)
    assert 'Ctrl-C is held' in err
    assert proc.returncode == 130, err
    assert 'Traceback' not in err and 'KeyboardInterrupt' not in err, err
    summary = json.loads((out / 'summary.json').read_text())
    assert summary['interrupted'] is True
    assert (out / 'report.html').stat().st_size > 0
    assert len(pd.read_parquet(out / 'results.parquet')) == journal.read_bytes().count(b'\n')


NAMES = st.sampled_from(['body.mass', 'body.mas', 'resistance.wind_speed', 'controller.x',
                         'gravity', 1, None, 'sim.rate'])
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8))
RULES = st.dictionaries(st.sampled_from(['values', 'range', 'linspace', 'uniform', 'normal',
                                         'truncnormal', 'other']),
                        st.one_of(SCALARS, st.lists(SCALARS, max_size=5)), max_size=2)
BASES = st.sampled_from(['paper_short_mass', 'nope', 3])
SPECS = st.fixed_dictionaries({'base': BASES}, optional={
    'name': SCALARS, 'duration': SCALARS, 'stop_on_arrival': SCALARS,
    'samples': SCALARS, 'seed': SCALARS,
    'axes': st.one_of(SCALARS, st.dictionaries(NAMES, st.one_of(RULES, SCALARS), max_size=3)),
    'overrides': st.one_of(SCALARS, st.dictionaries(NAMES, SCALARS, max_size=2)),
    'criteria': st.one_of(SCALARS, st.dictionaries(
        st.sampled_from(['arrival_speed', 'error', 'x', 'max_speed_kmh', 'bad name']),
        st.one_of(st.none(), st.dictionaries(st.sampled_from(
            ['figure', 'max', 'min', 'if_missing', 'colour']), SCALARS, max_size=3)),
        max_size=2)),
    'report': st.one_of(SCALARS, st.dictionaries(st.sampled_from(['x', 'map', 'y']),
                                                 SCALARS, max_size=2)),
    'colour': SCALARS})


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(doc=SPECS)
def test_fuzzed_specs_parse_or_are_refused_with_a_spec_error(doc):
    try:
        spec = campaign.parse(doc)
    except campaign.SpecError as exc:
        assert str(exc)
        return
    assert spec.n_cases <= campaign.spec.MAX_CASES
    if spec.n_cases <= 50:
        try:
            campaign.cases.generate(spec)
        except campaign.SpecError:
            pass
