"""Both install routes: colcon (ament_python) on a workspace, and pip into this virtualenv."""

import os
import shutil
import subprocess
import sys

import pytest

from slide_sim.venv_setup import console_scripts

BIN = os.path.dirname(sys.executable)


def test_pip_route_satisfies_the_ros2_run_layout():
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    prefix = get_package_prefix('slide_sim')
    assert os.path.realpath(prefix) == os.path.realpath(sys.prefix)
    share = get_package_share_directory('slide_sim')
    assert os.path.isfile(os.path.join(share, 'package.xml'))
    assert os.path.isfile(os.path.join(share, 'config', 'zipline.yaml'))
    names = console_scripts()
    assert 'slide_sim' in names
    for name in names:
        exe = os.path.join(prefix, 'lib', 'slide_sim', name)
        assert os.access(exe, os.X_OK), exe
        assert os.access(os.path.join(BIN, name), os.X_OK)
    out = subprocess.run([os.path.join(prefix, 'lib', 'slide_sim', 'slide_sim'), '--help'],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and 'simulate' in out.stdout


def _tracked_files(repo):
    out = subprocess.run(['git', 'ls-files'], cwd=repo, capture_output=True, text=True)
    if out.returncode != 0 or not out.stdout.strip():
        pytest.fail('git ls-files failed: the colcon test copies the tracked files of the repo')
    return out.stdout.split()


def test_colcon_build_installs_an_ament_python_package(repo, tmp_path):
    colcon = os.path.join(BIN, 'colcon')
    assert os.access(colcon, os.X_OK), 'colcon-common-extensions is in requirements-dev.txt'
    src = tmp_path / 'src' / 'slide_sim'
    for rel in _tracked_files(repo):
        target = src / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(os.path.join(repo, rel), target)
    env = dict(os.environ, PATH=BIN + os.pathsep + os.environ.get('PATH', ''))
    out = subprocess.run([colcon, 'build', '--base-paths', 'src'], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    install = tmp_path / 'install' / 'slide_sim'
    assert (install / 'share' / 'ament_index' / 'resource_index' / 'packages' /
            'slide_sim').is_file()
    assert (install / 'share' / 'slide_sim' / 'package.xml').is_file()
    assert (install / 'share' / 'slide_sim' / 'config' / 'zipline.yaml').is_file()
    for name in console_scripts():
        exe = install / 'lib' / 'slide_sim' / name
        assert os.access(exe, os.X_OK), exe
    # The installed executable starts, with the workspace's package on the path (the way
    # sourcing install/setup.bash would put it), and finds its config through the index.
    site = next((install / 'lib').glob('python3*/site-packages'))
    run_env = dict(env, PYTHONPATH=str(site),
                   AMENT_PREFIX_PATH=str(install) + os.pathsep + sys.prefix)
    out = subprocess.run([sys.executable, str(install / 'lib' / 'slide_sim' / 'slide_sim'),
                          'scenarios', '--paths'], env=run_env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert str(install / 'share' / 'slide_sim' / 'config') in out.stdout
