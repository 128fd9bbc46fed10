"""One table drives every list of a device: a new device is one table entry.

``core/device_table.py`` holds the devices; the parameter rows, the packed slots the kernels
read, the engagement positions and strokes, the on-the-line checks, the read-outs and the
criteria are all generated from it.  Shown here by adding a device, a second spring arrestor
("bumper"), as one entry of a copy of the package, and riding into it.
"""

import json
import os
import shutil
import subprocess
import sys
import textwrap

from conftest import scenario

from slide_sim.core import criteria as crit
from slide_sim.core import device_table as table
from slide_sim.core import devices as dev
from slide_sim.core.params import SPEC_BY_NAME, ParameterError

ENTRY = """
DEVICES = DEVICES + (Device('bumper', 'spring', 'bumper', 'a second, softer spring arrestor',
                            {'position': 540.0, 'stiffness': 40.0, 'preload': 50.0,
                             'damping': 60.0, 'stroke': 30.0, 'stiffening': 0.0},
                            rated_entry_speed=20.0),)
NAMES = tuple(d.name for d in DEVICES)
BY_NAME = {d.name: d for d in DEVICES}
"""

RIDE = """
import json, sys
from slide_sim.core.params import Params, ParameterError
from slide_sim.core.params_file import load_params_file
from slide_sim.core.run import Run
from slide_sim.core.scenarios import resolve
values = load_params_file(resolve('zipline_arrest_failed'))
values.update({'bumper.enabled': True, 'sim.duration': 50.0})
try:
    Params({**values, 'bumper.position': 700.0})
    refused = ''
except ParameterError as exc:
    refused = str(exc)
s = Run(Params(values)).run_to_end().summary()
print(json.dumps({'refused': refused, 'bumper': s['devices']['bumper'],
                  'criteria': list(s['criteria']), 'drift': s['energy_drift_rel']}))
"""


def test_every_device_list_comes_from_the_table():
    names = table.NAMES
    assert dev.DEVICE_NAMES == names and len(dev.DEV_KIND) == len(names)
    for d in table.DEVICES:
        for row in table.spec_rows(d) + table.rating_rows(d):
            assert row['name'] in SPEC_BY_NAME
        position = table.position_name(d)
        if position is not None:
            with_device = scenario('zipline', **{f'{d.name}__enabled': True})
            bad = {position.replace('.', '__'): 700.0}
            try:
                scenario('zipline', **{f'{d.name}__enabled': True}, **bad)
            except ParameterError as exc:
                assert position in str(exc)
            else:
                raise AssertionError(f'{position} = 700 m (past the span) was accepted')
            assert table.engagement(with_device, d)[0] == with_device[position]
    assert set(crit.RATED) == {d.name for d in table.DEVICES if table.kind(d).rated}
    assert set(crit.STROKED) <= set(names)


def test_a_new_device_is_one_table_entry(tmp_path):
    # A copy of the package with one entry more, its own kernel cache: nothing else edited.
    here = os.path.dirname(os.path.dirname(os.path.abspath(dev.__file__)))
    copy = tmp_path / 'pkg' / 'slide_sim'
    shutil.copytree(here, copy, ignore=shutil.ignore_patterns('__pycache__'))
    with open(copy / 'core' / 'device_table.py', 'a', encoding='utf-8') as stream:
        stream.write(ENTRY)
    env = dict(os.environ, PYTHONPATH=str(tmp_path / 'pkg'),
               NUMBA_CACHE_DIR=str(tmp_path / 'numba'))
    out = subprocess.run([sys.executable, '-c', textwrap.dedent(RIDE)], capture_output=True,
                         text=True, env=env, timeout=900, cwd=str(tmp_path))
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout.strip().splitlines()[-1])
    # Its rows exist and are checked on the line ...
    assert 'bumper.position' in got['refused'] and 'before the lower support' in got['refused']
    # ... its read-outs and criteria are there, it engaged and did work, and E + W holds.
    bumper = got['bumper']
    assert bumper['enabled'] and bumper['position_m'] == 540.0
    assert bumper['entry_speed_kmh'] > 10.0 and bumper['work_j'] > 100.0
    assert bumper['stroke_available_m'] == 30.0 and bumper['rated_entry_speed_kmh'] == 72.0
    assert {'bumper_stroke', 'bumper_entry_speed', 'bumper_rider_mass'} <= set(got['criteria'])
    assert got['drift'] < 1e-7
