"""Design search: a known optimum, resume after kill -9, the outputs, bad specs.

Real parts: the real ``slide_sim`` command, pymoo's NSGA-II, a real process pool, the
campaign runner for the chosen design's envelope and for an independent sweep that finds the
optimum by another way.
"""

import csv
import json
import os
import signal
import subprocess
import time

from conftest import executable
import pytest
import yaml

from slide_sim import campaign, design
from slide_sim.campaign.store import JOURNAL
from slide_sim.core.params_file import load_params_file

SLIDE_SIM = executable('slide_sim')

# One rider (150 kg, calm) on the default line; the arrest device's peak force is the only
# variable and its least value the objective: the optimum is the weakest arrest whose stroke
# still holds that rider, a boundary a campaign sweep finds independently.
FORCE = {
    'name': 'weakest_arrest', 'base': 'zipline',
    'variables': {'arrest.peak_force': [200.0, 1500.0, 1.0]},
    'envelope': {'duration': 90.0,
                 'axes': {'body.mass': {'values': [150.0]},
                          'resistance.wind_speed': {'values': [0.0]}}},
    'constraints': {'arrest_stroke': {}, 'end_stop_impact': {}},
    'objectives': {'force': {'variable': 'arrest.peak_force'}},
    'search': {'population': 8, 'generations': 14, 'seed': 3},
}

# Two variables, two objectives, two riders: a front, for the resume test.
TWO = {
    'name': 'two', 'base': 'zipline',
    'variables': {'arrest.peak_force': [300.0, 1500.0, 10.0],
                  'arrest.engage_position': [495.0, 515.0, 0.5]},
    'envelope': {'duration': 90.0,
                 'axes': {'body.mass': {'values': [80.0, 150.0]},
                          'resistance.wind_speed': {'values': [0.0]}}},
    'constraints': {'arrest_stroke': {}, 'end_stop_impact': {}},
    'objectives': {'force': {'variable': 'arrest.peak_force'},
                   'stroke_used': {'figure': 'devices.arrest.max_stroke_m', 'fold': 'max'}},
    'search': {'population': 8, 'generations': 12, 'seed': 5},
}


def write_spec(tmp_path, doc, name='spec.yaml'):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def cli(*args, timeout=600):
    return subprocess.run([SLIDE_SIM, 'design', *map(str, args)], capture_output=True,
                          text=True, timeout=timeout)


def read_csv(path):
    with open(path, newline='', encoding='utf-8') as stream:
        return list(csv.DictReader(stream))


def sweep_boundary(tmp_path, low, high, step):
    """Return the least arrest.peak_force on the grid that passes, found by a campaign."""
    doc = {'name': 'sweep', 'base': 'zipline', 'duration': 90.0,
           'axes': {'arrest.peak_force': {'range': [low, high, step]},
                    'body.mass': {'values': [150.0]},
                    'resistance.wind_speed': {'values': [0.0]}},
           'criteria': FORCE['constraints']}
    spec = campaign.parse(doc)
    result = campaign.run(spec, str(tmp_path / f'sweep_{low:g}_{step:g}'), workers=2,
                          progress=False)
    table = result.table.sort_values('arrest.peak_force')
    passed = table['passed'].tolist()
    # Monotone: every force below the boundary fails, every one from it on passes.
    first = passed.index(True)
    assert not any(passed[:first]) and all(passed[first:]), passed
    return float(table['arrest.peak_force'].iloc[first])


@pytest.mark.timeout(400)
def test_search_finds_the_weakest_arrest_a_sweep_finds(tmp_path):
    out = tmp_path / 'out'
    done = cli(write_spec(tmp_path, FORCE), '--out', out, '--workers', '2')
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / 'summary.json').read_text())
    chosen = summary['chosen']['values']['arrest.peak_force']
    # The boundary by an independent way: a coarse sweep, then a fine one around it.
    coarse = sweep_boundary(tmp_path, 200.0, 1500.0, 50.0)
    fine = sweep_boundary(tmp_path, coarse - 50.0, coarse, 2.0)
    assert fine - 2.0 < chosen, (chosen, fine)        # it passes: it is not below the boundary
    assert chosen <= fine + 20.0, (chosen, fine)      # and it is within 20 N of the optimum
    c = summary['chosen']
    assert c['passes_every_case'] and c['same_rides_as_search']
    assert c['binding'] == 'arrest_stroke'            # the stroke is what sets the force
    assert 0.0 <= c['constraints']['arrest_stroke']['margin'] < 1.0
    # The base line (650 N) passes too, at a higher force: the search went below it.
    assert summary['baseline']['passed'] == 1 and summary['baseline']['objectives'][
        'force'] == 650.0 > chosen
    # The chosen line is a params file the simulator takes, with the chosen value in it.
    line = load_params_file(str(out / 'design.yaml'))
    assert line['arrest.peak_force'] == chosen
    assert line['arrest.engage_position'] == 505.0      # the rest is the base line's
    sim = subprocess.run([SLIDE_SIM, 'simulate', str(out / 'design.yaml'), '--set',
                          'body.mass=150.0', '--set', 'sim.duration=90.0', '--json'],
                         capture_output=True, text=True, timeout=120)
    assert sim.returncode == 0, sim.stderr
    ride = json.loads(sim.stdout.strip().splitlines()[-1])
    assert ride['devices']['arrest']['max_stroke_m'] <= 55.0
    # And the node takes it as its params file.
    node = subprocess.run([executable('zipline_sim'), '--ros-args', '--params-file',
                           str(out / 'design.yaml'), '-p', 'sim.duration:=2.0', '-p',
                           'sim.time_mode:=max', '-p', 'record.enabled:=false'],
                          capture_output=True, text=True, timeout=120)
    assert node.returncode == 0, node.stderr
    assert 'summary: t = 2.000 s' in node.stderr + node.stdout
    front = read_csv(out / 'pareto.csv')
    assert len(front) == 1 and float(front[0]['arrest.peak_force']) == chosen
    assert (out / 'pareto.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert (out / 'campaign' / 'report.html').exists()


def _comparable(out):
    summary = json.loads((out / 'summary.json').read_text())
    for key in ('seconds', 'rides_run_now', 'rides_already_done', 'spec'):
        summary.pop(key)
    return (summary, (out / 'designs.csv').read_text(), (out / 'pareto.csv').read_text(),
            (out / 'design.yaml').read_text())


@pytest.mark.timeout(600)
def test_resume_after_kill_9_ends_where_an_uninterrupted_run_ends(tmp_path):
    spec_path = write_spec(tmp_path, TWO)
    out = tmp_path / 'out'
    journal = out / JOURNAL
    proc = subprocess.Popen([SLIDE_SIM, 'design', spec_path, '--out', str(out), '--workers',
                             '2', '--batch-size', '2'], start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:
        if journal.exists() and journal.read_bytes().count(b'\n') >= 40:
            break
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.02)
    assert proc.poll() is None                 # killed mid-search, not after it
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    kept = journal.read_bytes().count(b'\n')
    assert not (out / 'summary.json').exists()
    done = cli(spec_path, '--out', out, '--workers', '2')
    assert done.returncode == 0, done.stderr
    resumed = json.loads((out / 'summary.json').read_text())
    assert resumed['rides_already_done'] >= kept > 0      # what was journalled was not rerun
    fresh_out = tmp_path / 'fresh'
    fresh = cli(spec_path, '--out', fresh_out, '--workers', '1')
    assert fresh.returncode == 0, fresh.stderr
    assert _comparable(out) == _comparable(fresh_out)       # resumed = uninterrupted
    ids = [json.loads(line)['case_id'] for line in journal.read_text().splitlines()]
    assert len(ids) == len(set(ids))                          # no ride journalled twice
    # And a rerun of a finished search runs no ride.
    again = cli(spec_path, '--out', out, '--workers', '2')
    assert again.returncode == 0, again.stderr
    assert json.loads((out / 'summary.json').read_text())['rides_run_now'] == 0


@pytest.mark.timeout(120)
def test_another_spec_into_the_same_folder_is_refused(tmp_path):
    small = {**FORCE, 'search': {'population': 4, 'generations': 1, 'seed': 1}}
    out = tmp_path / 'out'
    assert cli(write_spec(tmp_path, small), '--out', out, '--serial').returncode == 0
    other = {**small, 'search': {'population': 4, 'generations': 1, 'seed': 2}}
    done = cli(write_spec(tmp_path, other, 'other.yaml'), '--out', out, '--serial')
    assert done.returncode == 2
    assert 'holds the search of another design spec' in done.stderr


BAD = [
    ({'colour': 1}, "unknown key(s) 'colour'"),
    ({'variables': {'arrest.peak_forse': [1.0, 2.0]}}, "unknown parameter 'arrest.peak_forse'"),
    ({'variables': {'arrest.enabled': [0.0, 1.0]}}, 'variables.arrest.enabled: a bool'),
    ({'variables': {'arrest.peak_force': [900.0, 300.0]}}, 'allowed is low < high'),
    ({'variables': {'arrest.peak_force': [-5.0, 300.0]}}, "'arrest.peak_force' = -5.0"),
    ({'variables': {'arrest.peak_force': [300.0, 900.0, 0.0]}}, 'allowed is a step'),
    ({'variables': {'body.mass': [40.0, 90.0]}}, 'variables.body.mass: also an axis'),
    ({'variables': {}}, 'variables: a mapping'),
    ({'objectives': {'x': {'figure': 'anchor_peak_forse_n'}}},
     "objectives.x.figure = 'anchor_peak_forse_n'"),
    ({'objectives': {'x': {'margin': 'nope'}}}, "objectives.x.margin = 'nope'"),
    ({'objectives': {'x': {'variable': 'ead.position'}}}, 'objectives.x.variable'),
    ({'objectives': {'x': {'figure': 'max_tension_n', 'fold': 'median'}}},
     "objectives.x.fold = 'median'"),
    ({'objectives': {'x': {'figure': 'max_tension_n', 'goal': 'up'}}}, 'objectives.x.goal'),
    ({'choose': 'cheapest'}, "choose = 'cheapest'"),
    ({'search': {'population': 2}}, 'search.population = 2'),
    ({'search': {'algorithm': 'cmaes'}}, "search.algorithm = 'cmaes'"),
    ({'envelope': {'duration': 90.0}}, 'envelope: a mapping with axes'),
    ({'envelope': {'axes': {'body.mas': {'values': [80.0]}}}}, "unknown parameter 'body.mas'"),
    ({'constraints': {'mine': {'figure': 'max_tension_n'}}}, 'constraints.mine: needs max'),
    ({'constraints': {}}, 'constraints: a mapping'),
    ({'base': 'no_such_line'}, "base = 'no_such_line'"),
]


@pytest.mark.timeout(200)
@pytest.mark.parametrize(('change', 'message'), BAD, ids=[m for _, m in BAD])
def test_bad_spec_is_refused_with_one_line_and_nothing_written(tmp_path, change, message):
    doc = {**FORCE, **change}
    out = tmp_path / 'out'
    done = cli(write_spec(tmp_path, doc), '--out', out)
    assert done.returncode == 2, (done.stdout, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('slide_sim: error: '), done.stderr
    assert message in lines[0], lines[0]
    assert 'Traceback' not in done.stderr
    assert not out.exists()


@pytest.mark.timeout(60)
def test_bad_flags_and_files_exit_2(tmp_path):
    spec = write_spec(tmp_path, FORCE)
    for args, message in (((spec,), '--out DIR'),
                          ((spec, '--out', tmp_path / 'o', '--dask', 'udp://x'), '--dask'),
                          ((tmp_path / 'missing.yaml', '--out', tmp_path / 'o'), 'no such file'),
                          ((spec, '--out', tmp_path), 'the folder of the spec itself')):
        done = cli(*args)
        assert done.returncode == 2 and message in done.stderr, (args, done.stderr)
        assert len(done.stderr.strip().splitlines()) == 1


def test_shipped_design_spec_reads():
    spec = design.load('arrest')
    assert [v.name for v in spec.variables] == ['arrest.engage_position', 'arrest.stroke',
                                                'arrest.peak_force', 'arrest.critical_speed',
                                                'ead.position']
    assert [o.name for o in spec.objectives] == ['stroke_used', 'arrest_anchor_load',
                                                 'peak_anchor_load']
    assert set(spec.constraints) >= {'rider_deceleration', 'comes_to_rest_in_landing_zone',
                                     'end_stop_impact', 'arrest_entry_speed'}


@pytest.mark.timeout(600)
def test_dask_and_serial_give_the_same_search(tmp_path):
    small = {**FORCE, 'search': {'population': 4, 'generations': 2, 'seed': 2}}
    spec = write_spec(tmp_path, small)
    serial = cli(spec, '--out', tmp_path / 'serial', '--serial')
    dask = cli(spec, '--out', tmp_path / 'dask', '--dask', 'local', '--workers', '2')
    assert serial.returncode == 0 and dask.returncode == 0, (serial.stderr, dask.stderr)
    for name in ('designs.csv', 'pareto.csv', 'design.yaml'):
        assert (tmp_path / 'serial' / name).read_bytes() == (tmp_path / 'dask' / name).read_bytes()
