"""The launch files: inspected as source everywhere, loaded with launch_ros where it exists."""

import ast
import os
import signal
import subprocess
import sys

from conftest import REPO
import pytest

from slide_sim.core.params import ParameterError
from slide_sim.ros import launch_args
from slide_sim.venv_setup import console_scripts

LAUNCH = os.path.join(REPO, 'launch')


def _nodes(path):
    """(package, executable, has use_sim_time) of each launch_ros Node(...) in a file."""
    tree = ast.parse(open(path, encoding='utf-8').read())
    found = []
    for call in ast.walk(tree):
        if isinstance(call, ast.Call) and getattr(call.func, 'id', '') == 'Node':
            kw = {k.arg: k.value for k in call.keywords}
            found.append((kw['package'].value, kw['executable'].value,
                          'use_sim_time' in ast.unparse(kw.get('parameters', ast.List([])))))
    return found


def test_launch_files_name_real_executables_and_are_installed():
    scripts = set(console_scripts())
    sim = _nodes(os.path.join(LAUNCH, 'zipline.launch.py'))
    loop = _nodes(os.path.join(LAUNCH, 'closed_loop.launch.py'))
    assert sim == [('slide_sim', 'zipline_sim', False)]
    assert ('slide_sim', 'brake_controller', True) in loop  # the controller on sim time
    assert {e for _, e, _ in sim + loop} <= scripts
    from ament_index_python.packages import get_package_share_directory
    share = get_package_share_directory('slide_sim')
    for name in ('zipline.launch.py', 'closed_loop.launch.py'):
        assert os.path.isfile(os.path.join(share, 'launch', name))


# launch_ros is on no package registry this machine reaches (PyPI's `launch` 0.1.3 is an
# unrelated project, Debian's python3-roslaunch is ROS 1); every ROS 2 install has it.
NO_LAUNCH_ROS = ('launch_ros is not installed (not on PyPI or Debian here; every ROS 2 '
                 'install and the colcon route have it)')


def _entities(name):
    """Return the actions a launch file creates with its default arguments (real launch)."""
    from launch.actions import DeclareLaunchArgument, OpaqueFunction
    from launch.launch_description_sources import PythonLaunchDescriptionSource

    from launch import LaunchContext
    context = LaunchContext()  # the source's path is a substitution performed on it
    source = PythonLaunchDescriptionSource(os.path.join(LAUNCH, name))
    top = source.get_launch_description(context).entities
    for action in top:
        if isinstance(action, DeclareLaunchArgument):
            context.launch_configurations[action.name] = action.default_value[0].text
    opaque = [a for a in top if isinstance(a, OpaqueFunction)]
    assert len(opaque) == 1, f'{name}: the nodes are made in one OpaqueFunction, after checks'
    return opaque[0].execute(context)


def test_launch_files_load_with_launch_ros():
    pytest.importorskip('launch_ros', reason=NO_LAUNCH_ROS)
    from launch.actions import RegisterEventHandler
    from launch.event_handlers import OnProcessExit
    from launch_ros.actions import Node
    for name in ('zipline.launch.py', 'closed_loop.launch.py'):
        entities = _entities(name)
        assert any(isinstance(e, Node) for e in entities)
    handlers = [e.event_handler for e in entities if isinstance(e, RegisterEventHandler)]
    assert any(isinstance(h, OnProcessExit) for h in handlers), 'closed_loop must end'


@pytest.mark.parametrize('mass, why', [('abc', 'a finite number'), ('nan', 'a finite number'),
                                       ('-3', 'a finite number in'), ('', 'a finite number')])
def test_launch_arguments_are_refused_with_the_reason_before_any_node(mass, why, tmp_path):
    # What the launch files run first (no launch needed): every argument, typed and ranged.
    default = os.path.join(REPO, 'config', 'zipline.yaml')
    with pytest.raises(ParameterError, match='rider_mass') as refused:
        launch_args.closed_loop({'params_file': default, 'rider_mass': mass})
    assert why in str(refused.value)
    with pytest.raises(ParameterError, match='params_file|params file'):
        launch_args.closed_loop({'params_file': str(tmp_path / 'none.yaml'),
                                 'rider_mass': '85'})
    assert launch_args.closed_loop({'params_file': default, 'rider_mass': '90'}) == {
        'params_file': default, 'rider_mass': 90.0}   # `rider_mass:=90` is a double


def _launch(tmp_path, arguments, timeout=120):
    """Run closed_loop.launch.py through real launch in its own process group."""
    code = (
        'import sys\n'
        'from launch import LaunchDescription, LaunchService\n'
        'from launch.actions import IncludeLaunchDescription\n'
        'from launch.launch_description_sources import PythonLaunchDescriptionSource\n'
        'ls = LaunchService()\n'
        'ls.include_launch_description(LaunchDescription([IncludeLaunchDescription(\n'
        '    PythonLaunchDescriptionSource(sys.argv[1]),\n'
        '    launch_arguments=dict(a.split(":=", 1) for a in sys.argv[2:]).items())]))\n'
        'sys.exit(ls.run())\n')
    launch_file = os.path.join(LAUNCH, 'closed_loop.launch.py')
    proc = subprocess.Popen([sys.executable, '-c', code, launch_file, *arguments],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    try:
        log, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        log, _ = proc.communicate()
        pytest.fail(f'the launch did not end by itself within {timeout} s:\n' + log)
    return proc, log


def _group_gone(pgid):
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return True
    os.killpg(pgid, signal.SIGKILL)  # leave nothing behind, then fail
    return False


def test_closed_loop_launch_with_a_bad_argument_starts_no_node(tmp_path):
    # `rider_mass:=abc` once left zipline_sim running, orphaned in lockstep, for hours.
    pytest.importorskip('launch_ros', reason=NO_LAUNCH_ROS)
    proc, log = _launch(tmp_path, ['rider_mass:=abc'])
    assert proc.returncode != 0, log
    assert 'rider_mass' in log and 'no node was started' in log, log
    assert 'process started' not in log, log
    assert _group_gone(proc.pid), 'a process of the launch is still running'


def test_closed_loop_launch_ends_with_the_simulator_and_takes_an_int_mass(tmp_path):
    # Real launch, real processes: rider_mass:=90 (an int) once killed the controller and left
    # the lockstep simulator waiting, and the launch never ended after the simulator did.
    pytest.importorskip('launch_ros', reason=NO_LAUNCH_ROS)
    params = tmp_path / 'short.yaml'
    params.write_text('/**:\n  ros__parameters:\n    sim.duration: 2.0\n'
                      '    record.enabled: false\n')
    proc, log = _launch(tmp_path, [f'params_file:={params}', 'rider_mass:=90'])
    assert proc.returncode == 0, log
    assert 'process has died' not in log and 'InvalidParameterTypeException' not in log, log
    assert 'summary: t = 2.000 s' in log, log   # the simulator ran its duration in lockstep
    # ... and then launch ended the controller by itself (no Ctrl-C was sent).
    assert "sending signal 'SIGINT' to process[brake_controller" in log, log


def test_a_params_file_with_a_typo_is_refused_before_any_node(tmp_path):
    path = tmp_path / 'typo.yaml'
    path.write_text('/**:\n  ros__parameters:\n    body.mas: 90.0\n')
    with pytest.raises(ParameterError, match="'body.mas'.*did you mean 'body.mass'"):
        launch_args.closed_loop({'params_file': str(path), 'rider_mass': '85'})
    with pytest.raises(ParameterError, match='body.mas'):
        launch_args.params_file(str(path))


@pytest.mark.parametrize('code, why', [(0, None), (None, None),
                                       (2, 'zipline_sim exited with status 2'),
                                       (1, 'zipline_sim exited with status 1'),
                                       (-9, 'zipline_sim was killed by signal 9')])
def test_a_simulator_that_fails_fails_the_launch(code, why):
    """What the launch files' OnProcessExit handler raises (launch then exits 1)."""
    said = launch_args.simulator_failed('zipline_sim', code)
    assert (said is None) if why is None else said.startswith(why), said


def test_closed_loop_launch_fails_when_the_simulator_fails(tmp_path):
    pytest.importorskip('launch_ros', reason=NO_LAUNCH_ROS)
    taken = tmp_path / 'taken.mcap'
    taken.write_bytes(b'mine')  # an existing record.path: zipline_sim exits 2 at start
    params = tmp_path / 'fails.yaml'
    params.write_text(f'/**:\n  ros__parameters:\n    record.path: {taken}\n')
    proc, log = _launch(tmp_path, [f'params_file:={params}'])
    assert proc.returncode != 0, log
    assert 'zipline_sim exited with status 2' in log, log
    assert taken.read_bytes() == b'mine' and _group_gone(proc.pid)
