"""Hostile start-up arguments and parameter names on the three nodes: exit 2 and one line.

The installed executables as a user runs them (subprocess timeouts: a hang fails), and the
real parameter service of an in-process node, called through DDS as ``ros2 param set`` does.
"""

import os
import subprocess

from conftest import executable
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rosutil import call_answered, executor_for, ros_context

from slide_sim.core.params import ParameterError
from slide_sim.ros.brake_controller import BrakeController


def run(name, *args, timeout=120):
    return subprocess.run([executable(name), *args], capture_output=True, text=True,
                          timeout=timeout)


def refused(out, fragment):
    assert out.returncode == 2, (out.returncode, out.stderr)
    assert fragment in out.stderr and 'Traceback' not in out.stderr, out.stderr


@pytest.mark.parametrize('node', ['zipline_sim', 'brake_controller', 'zipline_replay'])
@pytest.mark.parametrize('rule', ['__ns:=/1bad', '__node:=1bad'])
def test_a_bad_remap_rule_exits_2_naming_it(node, rule):
    refused(run(node, '--ros-args', '-r', rule, '-p', 'sim.duration:=0.1'),
            "--ros-args: rcl refused them: Couldn't parse remap rule: '-r " + rule + "'")


def test_brake_controller_refuses_an_unknown_parameter_naming_the_closest():
    out = run('brake_controller', '--ros-args', '-p', 'rider.mas:=150.0')
    refused(out, "'rider.mas' (did you mean 'rider.mass'")


def test_an_unknown_name_is_said_with_three_close_names_not_every_name():
    out = run('zipline_sim', '--ros-args', '-p', 'body.mas:=90.0', '-p',
              'record.enabled:=false')
    refused(out, "unknown to zipline_sim: 'body.mas' (did you mean 'body.mass'")
    line = next(x for x in out.stderr.splitlines() if 'body.mas' in x)
    assert 'Known:' not in line and line.count("'") <= 2 * 5, line


def test_a_record_path_in_a_missing_folder_is_refused_and_no_folder_made(tmp_path):
    missing = tmp_path / 'nonexistent' / 'dir'
    out = run('zipline_sim', '--ros-args', '-p', f'record.path:={missing}/x.mcap',
              '-p', 'sim.duration:=0.1', '-p', 'sim.time_mode:=max')
    refused(out, f'{missing} is not an existing folder')
    assert not (tmp_path / 'nonexistent').exists()


def test_setting_an_undeclared_name_answers_with_it_and_the_closest():
    with ros_context() as ctx:
        node = BrakeController(context=ctx)
        client = node.create_client(SetParameters, '/brake_controller/set_parameters')
        ex = executor_for(ctx, node)
        try:
            assert client.wait_for_service(timeout_sec=10.0)
            request = SetParameters.Request(
                parameters=[Parameter('rider.mas', value=150.0).to_parameter_msg()])
            answer = call_answered(ex, client, request)
            reason = answer.results[0].reason
            assert not answer.results[0].successful
            assert "'rider.mas' (did you mean 'rider.mass'" in reason, reason
            assert node.get_parameter('rider.mass').value != 150.0
        finally:
            ex.shutdown()
            node.destroy_node()


def test_bad_parameters_are_refused_before_the_kernels_compile(tmp_path):
    """An empty kernel cache (a fresh install): the refusal comes first, nothing compiles."""
    env = {**os.environ, 'NUMBA_CACHE_DIR': str(tmp_path / 'cache')}
    out = subprocess.run([executable('zipline_sim'), '--ros-args', '-p', 'body.mass:=80'],
                         capture_output=True, text=True, timeout=300, env=env)
    refused(out, 'write 80.0, not 80')
    assert 'compil' not in out.stderr, out.stderr
    assert not list((tmp_path / 'cache').rglob('*.nbc'))


@pytest.mark.timeout(900)
def test_a_first_start_says_it_compiles_before_it_does(tmp_path):
    env = {**os.environ, 'NUMBA_CACHE_DIR': str(tmp_path / 'cache')}
    out = subprocess.run([executable('zipline_sim'), '--ros-args', '-p', 'sim.duration:=0.1',
                          '-p', 'sim.time_mode:=max', '-p', 'record.enabled:=false'],
                         capture_output=True, text=True, timeout=800, env=env)
    assert out.returncode == 0, out.stderr
    before = out.stderr.index('compiling the physics kernels (once after an install, about ')
    assert before < out.stderr.index('compiled the physics kernels in'), out.stderr


def test_the_harness_takes_a_shipped_scenario_by_name_and_names_a_missing_file(
        tmp_path, monkeypatch):
    from slide_sim.testing import closed_loop
    monkeypatch.chdir(tmp_path)  # outside the repository, as a user's project is
    with pytest.raises(ParameterError, match='neither a file nor a shipped scenario'):
        with closed_loop({}, params_file='config/zipline_controlled.yaml'):
            pass
    (tmp_path / 'typo.yaml').write_text('/**:\n  ros__parameters:\n    body.mass: 070\n')
    with pytest.raises(ParameterError, match='leading zero'):
        with closed_loop({}, params_file='typo.yaml'):
            pass
    with closed_loop({}, params_file='zipline_controlled') as loop:
        assert loop.context.ok()


def test_brake_controller_takes_a_shared_file_with_the_simulators_names(tmp_path):
    """A ``/**:`` file for both nodes (the harness's, a launch's) is no typo to either."""
    path = tmp_path / 'shared.yaml'
    path.write_text('/**:\n  ros__parameters:\n    body.mass: 90.0\n    rider.mass: 95.0\n')
    with ros_context('--params-file', str(path)) as ctx:
        node = BrakeController(context=ctx)
        try:
            assert node.get_parameter('rider.mass').value == 95.0
        finally:
            node.destroy_node()
    path.write_text('/**:\n  ros__parameters:\n    body.mass: 90.0\n    rider.mas: 95.0\n')
    with ros_context('--params-file', str(path)) as ctx:
        with pytest.raises(ParameterError, match="'rider.mas' \\(did you mean 'rider.mass'"):
            BrakeController(context=ctx)
