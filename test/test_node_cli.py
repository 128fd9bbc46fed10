"""The executables' command lines: --help starts nothing, SIGTERM ends a replay still opening.

``zipline_sim --help`` once ran a full default simulation and recorded a file, and
``brake_controller --help`` started the node.
"""

import os
import signal
import subprocess
import time

import pytest
from rosutil import start

from slide_sim.control.braking_curve import SPECS as CONTROLLER_SPECS
from slide_sim.core.params import SPECS
from slide_sim.ros.replay_specs import REPLAY_SPECS


def runs_folder():
    return os.path.join(os.environ['ROS_HOME'], 'slide_sim', 'runs')


def _files():
    folder = runs_folder()
    return sorted(os.listdir(folder)) if os.path.isdir(folder) else []


@pytest.mark.parametrize('exe, flag, specs, doc', [
    ('zipline_sim', '--help', SPECS, 'The zipline_sim node'),
    ('zipline_sim', '-h', SPECS, 'The zipline_sim node'),
    ('brake_controller', '--help', CONTROLLER_SPECS, 'Testing a brake controller'),
    ('zipline_replay', '--help', REPLAY_SPECS, 'Replay and analysis'),
])
def test_help_prints_the_parameters_and_starts_nothing(exe, flag, specs, doc):
    before = _files()
    proc = start(exe, flag)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert out.startswith('usage: ' + exe), out
    for spec in specs:                # every parameter, with its allowed values
        assert f'{spec.name} (default' in out and spec.allowed() in out, spec.name
    assert 'README.md' in out and doc in out
    # Nothing ran: no node log, no recording.
    assert '[INFO] [' not in out + err and 'zipline_sim: ' not in err
    assert _files() == before


def test_help_after_ros_args_is_a_ros_argument_not_ours():
    # `--ros-args ... --help` would be rcl's; ours is the flag outside --ros-args.
    proc = start('zipline_sim', '--help', '--ros-args', '-p', 'sim.duration:=1.0')
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0 and out.startswith('usage: zipline_sim')


def test_slide_sim_help_lists_every_command():
    proc = start('slide_sim', '--help')
    out, _ = proc.communicate(timeout=60)
    assert proc.returncode == 0
    for command in ('simulate', 'report', 'recover', 'scenarios', 'campaign'):
        assert command in out.split('\n\n')[1], out  # in the description, not only usage


def test_zipline_replay_ends_on_sigterm_while_its_file_waits_for_a_writer(tmp_path):
    # A FIFO opens only once a writer comes: the replay blocks in open(). rclpy's signal
    # handler let SIGTERM pass by; ours ends the process with nothing played.
    fifo = tmp_path / 'run.mcap'
    os.mkfifo(fifo)
    proc = start('zipline_replay', str(fifo))
    try:
        time.sleep(3.0)  # started, and blocked on the FIFO (or refused it: exit 2)
        if proc.poll() is None:
            proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail('zipline_replay ignored SIGTERM while its file had no writer:\n' + err)
    assert 'Traceback' not in out + err, err
    if proc.returncode == 2:  # a reader that refuses a FIFO outright is right too
        assert str(fifo) in out + err
    else:
        assert proc.returncode == 0, err
        assert 'SIGTERM before playing' in out + err, err


def test_zipline_replay_skips_a_damaged_topic_name_and_says_so(tmp_path):
    # One damaged byte in a channel's topic ('/cable/ten{ion') made rclpy raise at
    # create_publisher: exit 1 with a traceback (found by test_reliability's mutants).
    from slide_sim.core.params import Params
    from slide_sim.core.params_file import load_params_file
    from slide_sim.core.scenarios import resolve
    from slide_sim.recording.headless import record_run
    values = load_params_file(resolve('zipline'))
    values.update({'sim.duration': 0.2, 'record.compression': 'none'})
    good = tmp_path / 'good.mcap'
    record_run(Params(values), str(good))
    data = good.read_bytes()
    assert data.count(b'/cable/tension') >= 1
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(data.replace(b'/cable/tension', b'/cable/ten{ion'))
    proc = start('zipline_replay', str(bad), '--rate', '1000')
    out, err = proc.communicate(timeout=120)
    assert 'Traceback' not in out + err, err
    assert proc.returncode in (0, 2), err
    if proc.returncode == 0:  # played the rest (a reader that checks chunk CRCs refuses it)
        assert "'/cable/ten{ion' is not played: not a valid topic name" in out + err, err
