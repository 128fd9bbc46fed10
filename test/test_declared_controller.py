"""A line that declares its brake controller (``control.controller``) is ridden with it.

``slide_sim simulate`` runs the declared controller in-process by default and names it in the
JSON; ``--controller none`` rides the line uncontrolled only when asked, and says so; a
campaign on such a line runs the same controller without a ``controller:`` section.
"""

import json
import os
import subprocess

from conftest import bin_dir
import pytest

from slide_sim.campaign import spec as campaign_spec
from slide_sim.control import declared
from slide_sim.core.params import ParameterError, Params

BIN = bin_dir()


def simulate(*args):
    out = subprocess.run([os.path.join(BIN, 'slide_sim'), 'simulate', *args],
                         capture_output=True, text=True, timeout=120)
    return out


def last_json(out) -> dict:
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_the_controlled_line_brakes_with_its_declared_controller_by_default():
    s = last_json(simulate('zipline_controlled', '--json'))
    assert s['controller'] == 'example' and s['line_controller'] == 'example'
    assert s['uncontrolled'] is False
    # The brake, not the EAD, brings the rider to rest in the landing zone (505-560 m).
    assert s['devices']['ead']['entry_time_s'] is None
    assert s['landing_rest_position_m'] is not None
    assert 505.0 <= s['landing_rest_position_m'] <= 560.0
    assert s['criteria_pass'], s['criteria_failed']


def test_none_rides_the_controlled_line_uncontrolled_only_when_asked_and_says_so():
    s = last_json(simulate('zipline_controlled', '--json', '--controller', 'none'))
    assert s['controller'] == 'none' and s['uncontrolled'] is True
    assert s['devices']['ead']['entry_time_s'] is not None  # the EAD catches the rider
    assert not s['criteria_pass']
    text = simulate('zipline_controlled', '--controller', 'none')
    assert text.returncode == 0, text.stderr
    assert 'UNCONTROLLED' in text.stdout and 'control.controller = example' in text.stdout
    # The default text names the line's own controller, and a line without one is no warning.
    assert 'controller: example' in simulate('zipline_controlled').stdout
    plain = last_json(simulate('zipline', '--json'))
    assert plain['controller'] == 'none' and plain['uncontrolled'] is False


def test_the_flag_runs_a_controller_on_a_line_that_declares_none():
    s = last_json(simulate('zipline_controlled', '--json', '--controller',
                           'slide_sim.control.braking_curve:for_ride'))
    # The factory given by its path, with the line's own settings: the same ride.
    same = last_json(simulate('zipline_controlled', '--json'))
    assert s['landing_rest_position_m'] == same['landing_rest_position_m']


@pytest.mark.parametrize('flag, why', [('nonsense', "'module:callable'"),
                                       ('no_such_module:f', 'cannot import')])
def test_a_bad_controller_is_one_line_and_exit_status_2(flag, why):
    out = simulate('zipline_controlled', '--controller', flag)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and '--controller' in lines[0] and why in lines[0]
    assert 'Traceback' not in out.stderr


def test_declared_settings_are_read_and_checked_by_the_controllers_table():
    p = Params({'control.controller': 'example', 'control.settings': 'zone.stop=530 '
                'target.arrival_speed=1.5'})
    assert declared.settings_of(p) == {'zone.stop': 530, 'target.arrival_speed': 1.5}
    brake, name = declared.brake_for(p)
    assert name == 'example' and brake is not None
    bad = Params({'control.controller': 'example', 'control.settings': 'zone.stopp=530'})
    with pytest.raises(ParameterError, match='control.settings'):
        declared.brake_for(bad)
    assert declared.brake_for(Params({}))[0] is None  # the default: no controller


def test_a_campaign_on_the_line_runs_its_declared_controller(tmp_path):
    doc = {'base': 'zipline_controlled', 'axes': {'body.mass': {'values': [80.0]}},
           'criteria': {'line_criteria': {}}}
    spec = campaign_spec.parse(doc, str(tmp_path / 'spec.yaml'))
    assert spec.controller == declared.NAMED['example']
    assert spec.controller_settings == {'zone.stop': 515, 'hold.deceleration': 1.5}
    plain = campaign_spec.parse({**doc, 'base': 'zipline'}, str(tmp_path / 'spec.yaml'))
    assert plain.controller is None
