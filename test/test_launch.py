"""The launch files: inspected as source everywhere, loaded with launch_ros where it exists."""

import ast
import os

from conftest import REPO
import pytest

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


def test_launch_files_load_with_launch_ros():
    pytest.importorskip('launch_ros', reason='launch_ros is not on PyPI, so not on this '
                        'machine; on a ROS install this loads both launch files')
    from launch.launch_description_sources import PythonLaunchDescriptionSource
    for name in ('zipline.launch.py', 'closed_loop.launch.py'):
        source = PythonLaunchDescriptionSource(os.path.join(LAUNCH, name))
        assert source.get_launch_description(None).entities
