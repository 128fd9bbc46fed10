"""The one table of summary figures: every list of figures comes from it.

Checked two ways: every figure any summary holds (a run's, a recorded run's, a criterion's)
is a row of the table, and the kernel's slots start where the table says; and, in a copy of
the package, one new row plus its fold in the kernel is all it takes for a figure to appear in
``slide_sim simulate --json``, its text table, the node's summary line, a campaign's results
column, its criteria and its report.
"""

import json
import math
import os
import shutil
import subprocess
import sys

from conftest import scenario
import pytest

import slide_sim
from slide_sim import summary_text
from slide_sim.core import criteria, figures
from slide_sim.core import extremes as xt
from slide_sim.core.params import Params
from slide_sim.core.run import Run

# Keys a summary holds that are verdicts or run bookkeeping, not figures.
VERDICTS = ('criteria', 'criteria_pass', 'criteria_failed')


def _flat_figures(summary: dict) -> list[str]:
    flat = criteria.flatten({k: v for k, v in summary.items() if k not in VERDICTS})
    return list(flat)


@pytest.mark.parametrize('name, sets', [
    ('zipline', {}),
    ('real_12mm_rope', {}),
    ('zipline', {'wind.speed': 8.0, 'wind.direction': 90.0, 'obstacle1.enabled': True,
                 'obstacle1.x': 300.0, 'obstacle1.z': -40.0}),
])
def test_every_figure_of_a_run_summary_is_a_row_of_the_table(name, sets):
    params = scenario(name, **{k.replace('.', '__'): v for k, v in sets.items()})
    run = Run(params.replace({'sim.duration': 5.0})).run_to_end()
    keys = _flat_figures(run.summary())
    missing = [k for k in keys if figures.figure_of(k) is None]
    assert missing == []
    # And the other way round: every row the run itself gives is in the summary.
    run_rows = [f.key for f in figures.FIGURES if f.source == 'run' and f.per is None]
    assert [k for k in run_rows if k not in keys] == []


def test_every_criterion_names_a_figure_of_the_table():
    params = Params({'obstacle1.enabled': True, 'obstacle1.x': 300.0})
    for name, make in criteria.LIBRARY.items():
        rule = make(params)
        assert figures.figure_of(rule.figure) is not None, (name, rule.figure)


def test_the_kernel_slots_start_where_the_table_says():
    fresh = xt.new_extremes()
    for f in figures.FIGURES:
        if f.slot is None:
            continue
        if f.per is None:
            values = [fresh[getattr(xt.X, f.slot)]]
        elif f.per == 'device':
            values = [fresh[xt.X_DEV + xt.XD_N * d + getattr(xt.XD, f.slot)]
                      for d in range(len(xt.dev.DEVICE_NAMES))]
        else:
            values = [fresh[xt.X_CLEAR + xt.XO_N * i + getattr(xt.XO, f.slot)]
                      for i in range(xt.N_OBST)]
        for v in values:
            assert v == f.start or (math.isnan(v) and math.isnan(f.start)), f.key


def test_the_text_table_and_the_line_show_the_rows_the_table_shows():
    run = Run(scenario('zipline').replace({'sim.duration': 3.0})).run_to_end()
    s = {**run.summary(), 'wall_time_s': 0.5}
    text, line = summary_text.table(s), summary_text.line(s)
    for f in figures.FIGURES:
        if f.when or not f.label or f.key == 'lockstep_timeouts':
            continue
        assert (f'  {f.label:<34} ' in text) == ('table' in f.shown), f.key
        assert (f'; {f.label}: ' in line) == ('line' in f.shown), f.key


def test_a_figure_declared_twice_is_refused():
    twice = (*figures.FIGURES, figures.Figure('max_speed_kmh', 'again'))
    with pytest.raises(ValueError, match='declared twice'):
        figures._check(twice)


# The new figure: the trolley's lowest point (z up) over the ride, one row and one fold. Its
# value must be minus the table's max f, which the kernel folds independently.
NEW_ROW = ("    Figure('trolley_lowest_z_m', 'trolley lowest point (z)', 'm', '.3f', 'trolley',\n"
           "           TLR, slot='trolley_z_min', fold='min', start=INF),\n")
ANCHOR_ROW = "    Figure('max_sag_below_chord_m',"
NEW_FOLD = '    vals[V.trolley_z_min] = -y[Y_F]\n'
ANCHOR_FOLD = '    vals[V.f_max] = y[Y_F]\n'


def _copy_with_new_figure(tmp_path) -> str:
    root = tmp_path / 'pkg'
    shutil.copytree(os.path.dirname(slide_sim.__file__), root / 'slide_sim',
                    ignore=shutil.ignore_patterns('__pycache__'))
    table = root / 'slide_sim' / 'core' / 'figures.py'
    text = table.read_text()
    assert ANCHOR_ROW in text
    table.write_text(text.replace(ANCHOR_ROW, NEW_ROW + ANCHOR_ROW, 1))
    kernel = root / 'slide_sim' / 'core' / 'extremes.py'
    text = kernel.read_text()
    assert ANCHOR_FOLD in text
    kernel.write_text(text.replace(ANCHOR_FOLD, ANCHOR_FOLD + NEW_FOLD, 1))
    return str(root)


@pytest.mark.timeout(600)
def test_one_row_and_its_fold_add_a_figure_everywhere(tmp_path):
    root = _copy_with_new_figure(tmp_path)
    # The copy's kernels run as plain Python: compiling a new set would take minutes, and
    # the named slots the row adds are compiled by every other test.
    env = {**os.environ, 'PYTHONPATH': root, 'SLIDE_SIM_DISABLE_JIT': '1'}
    cli = [sys.executable, '-m', 'slide_sim.cli']

    def run(*args):
        out = subprocess.run([*cli, *args], capture_output=True, text=True, env=env,
                             cwd=str(tmp_path), timeout=600)
        assert out.returncode == 0, out.stderr
        return out.stdout

    summary = json.loads(run('simulate', 'paper_short_mass', '--json', '--duration', '8'
                             ).splitlines()[-1])
    assert summary['trolley_lowest_z_m'] == pytest.approx(-summary['max_sag_m'], abs=1e-12)
    table = run('simulate', 'paper_short_mass', '--duration', '8')
    row = next(t for t in table.splitlines() if 'trolley lowest point (z)' in t)
    assert float(row.split()[-2]) == pytest.approx(-summary['max_sag_m'], abs=1e-3)
    spec = tmp_path / 'spec.yaml'
    spec.write_text('name: lowest\nbase: paper_short_mass\nduration: 5.0\n'
                    'axes:\n  body.mass: {values: [40.0, 80.0]}\n'
                    'criteria:\n  low_enough: {figure: trolley_lowest_z_m, max: 0.0}\n')
    run('campaign', str(spec), '--out', str(tmp_path / 'out'), '--serial')
    header = (tmp_path / 'out' / 'results.csv').read_text().splitlines()[0].split(',')
    assert 'trolley_lowest_z_m' in header and 'low_enough' in header
    assert 'trolley_lowest_z_m' in (tmp_path / 'out' / 'report.html').read_text()
    # And the node's summary line, from the same row (summary_text.line over a run's summary).
    code = ('from slide_sim import summary_text\nfrom slide_sim.core.params import Params\n'
            'from slide_sim.core.run import Run\n'
            'r = Run(Params({"sim.duration": 1.0})).run_to_end()\n'
            'print(summary_text.line({**r.summary(), "wall_time_s": 0.1}))\n')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, env=env,
                         cwd=str(tmp_path), timeout=600)
    assert '; trolley lowest point (z): -' in out.stdout, out.stderr


def test_every_figure_of_a_recorded_run_is_a_row_of_the_table(tmp_path):
    from slide_sim import analysis
    from slide_sim.recording.headless import record_run
    params = scenario('zipline', wind__speed=6.0, wind__direction=90.0)
    result = record_run(params.replace({'sim.duration': 3.0}), str(tmp_path / 'run.mcap'))
    keys = _flat_figures(analysis.load(result.path).summary)
    assert 'wind_max_mps' in keys
    assert [k for k in keys if figures.figure_of(k) is None] == []
