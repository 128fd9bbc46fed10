"""Both install routes: colcon (ament_python) on a workspace, and pip into this virtualenv."""

import os
import shutil
import subprocess
import sys

from slide_sim.venv_setup import console_scripts

BIN = os.path.dirname(sys.executable)


def test_the_install_satisfies_the_ros2_run_layout(repo):
    # The venv (prefix = sys.prefix, make setup links lib/slide_sim) and a colcon workspace
    # (prefix = install/slide_sim) alike: the ament index finds an install of these sources.
    from ament_index_python.packages import get_package_prefix, get_package_share_directory

    import slide_sim
    prefix = get_package_prefix('slide_sim')
    share = get_package_share_directory('slide_sim')
    with open(os.path.join(share, 'package.xml'), 'rb') as a, \
            open(os.path.join(repo, 'package.xml'), 'rb') as b:
        assert a.read() == b.read(), f'{share} holds another version: rebuild'
    # pytest from the venv imports the installed package; colcon test runs `python -m pytest`
    # in the source folder, which puts the sources first on sys.path.
    module = os.path.realpath(slide_sim.__file__)
    assert any(module.startswith(os.path.realpath(p) + os.sep) for p in (prefix, repo)), module
    assert os.path.isfile(os.path.join(share, 'config', 'zipline.yaml'))
    names = console_scripts()
    assert 'slide_sim' in names
    for name in names:
        exe = os.path.join(prefix, 'lib', 'slide_sim', name)
        assert os.access(exe, os.X_OK), exe
        if os.path.realpath(prefix) == os.path.realpath(sys.prefix):  # pip: also on PATH
            assert os.access(os.path.join(BIN, name), os.X_OK)
    out = subprocess.run([os.path.join(prefix, 'lib', 'slide_sim', 'slide_sim'), '--help'],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and 'simulate' in out.stdout


# What a source tree holds that is not the package's source: never copied.
_NOT_SOURCE = ('.git', '.venv', 'build', 'install', 'log', '__pycache__', '.pytest_cache',
               '.ruff_cache', '.hypothesis')


def _source_files(repo):
    """Relative paths of the package's source files: git's list in a checkout, else the tree.

    colcon test runs in a workspace whose src/ copy need not be a git checkout.
    """
    out = subprocess.run(['git', 'ls-files'], cwd=repo, capture_output=True, text=True)
    if out.returncode == 0 and out.stdout.strip():
        return [rel for rel in out.stdout.splitlines() if os.path.isfile(os.path.join(repo, rel))]
    found = []
    for folder, dirs, files in os.walk(repo):
        dirs[:] = sorted(d for d in dirs if d not in _NOT_SOURCE and not d.endswith('.egg-info'))
        rel = os.path.relpath(folder, repo)
        found.extend(os.path.normpath(os.path.join(rel, f)) for f in sorted(files)
                     if not f.endswith('.pyc'))
    return found


def test_source_files_are_found_with_and_without_git(repo, tmp_path):
    with_git = set(_source_files(repo))
    assert {'package.xml', 'setup.py', 'config/zipline.yaml',
            'slide_sim/cli/__init__.py'} <= with_git
    plain = tmp_path / 'plain'
    for rel in with_git:
        (plain / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(os.path.join(repo, rel), plain / rel)
    (plain / 'build' / 'x').mkdir(parents=True)
    (plain / 'build' / 'x' / 'junk.py').write_text('')
    assert set(_source_files(str(plain))) == with_git


def test_colcon_build_installs_an_ament_python_package(repo, tmp_path):
    # The venv's colcon (requirements-dev.txt), else the one on PATH (a ROS install).
    colcon = os.path.join(BIN, 'colcon')
    colcon = colcon if os.access(colcon, os.X_OK) else shutil.which('colcon')
    assert colcon, 'colcon-common-extensions is in requirements-dev.txt'
    src = tmp_path / 'src' / 'slide_sim'
    for rel in _source_files(repo):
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
                   AMENT_PREFIX_PATH=os.pathsep.join(
                       [str(install), os.environ.get('AMENT_PREFIX_PATH', sys.prefix)]))
    out = subprocess.run([sys.executable, str(install / 'lib' / 'slide_sim' / 'slide_sim'),
                          'scenarios', '--paths'], env=run_env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert str(install / 'share' / 'slide_sim' / 'config') in out.stdout


# Python modules whose rosdep key is not the module's name (rosdistro rosdep/python.yaml).
_PYTHON_KEYS = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
                'numba': 'python3-numba', 'mcap': 'mcap-ros2-support',
                'mcap_ros2': 'mcap-ros2-support', 'matplotlib': 'python3-matplotlib',
                # mcap's own requirements (importlib.metadata.requires('mcap')), installed
                # with it by the mcap-ros2-support key
                'zstandard': 'mcap-ros2-support', 'lz4': 'mcap-ros2-support',
                'pytest': 'python3-pytest', 'hypothesis': 'python3-hypothesis',
                'rosbags': 'python3-rosbags-pip', 'pandas': 'python3-pandas',
                'tqdm': 'python3-tqdm', 'gpxpy': 'python3-gpxpy', 'sympy': 'python3-sympy'}
# Imported, but with no rosdep key in rosdistro's python.yaml (package.xml says why): on the
# colcon route they come from requirements.txt (pip) until keys exist.
_NO_ROSDEP_KEY = {'dask', 'distributed', 'pyarrow', 'pymoo'}


def _imported(paths):
    """Top-level modules imported by the files (stdlib and slide_sim's own left out)."""
    import ast
    found = set()
    for path in paths:
        tree = ast.parse(open(path, encoding='utf-8').read())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                found.update(alias.name.split('.')[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split('.')[0])
    return {m for m in found if m not in sys.stdlib_module_names and m != 'slide_sim'}


def test_package_xml_declares_every_package_the_code_imports(repo):
    import glob
    import xml.etree.ElementTree as ET
    root = ET.parse(os.path.join(repo, 'package.xml')).getroot()
    exec_keys = {e.text for e in root if e.tag in ('exec_depend', 'depend')}
    test_keys = exec_keys | {e.text for e in root if e.tag == 'test_depend'}
    code = glob.glob(os.path.join(repo, 'slide_sim', '**', '*.py'), recursive=True)
    code += glob.glob(os.path.join(repo, 'launch', '*.py'))
    # matplotlib is optional at run time (slide_sim report --plot says how to get it).
    missing = {m for m in _imported(code) - {'matplotlib'} - _NO_ROSDEP_KEY
               if _PYTHON_KEYS.get(m, m) not in exec_keys}
    assert not missing, f'package.xml lacks exec_depend for {sorted(missing)}'
    local = {os.path.basename(p)[:-3] for p in glob.glob(os.path.join(repo, 'test', '*.py'))}
    local |= {os.path.basename(p)[:-3] for p in glob.glob(os.path.join(repo, 'bench', '*.py'))}
    tests = glob.glob(os.path.join(repo, 'test', '*.py'))
    # The code's own keyless imports come to the tests the way they come to the code.
    missing = {m for m in _imported(tests) - local - _NO_ROSDEP_KEY
               if _PYTHON_KEYS.get(m, m) not in test_keys}
    assert not missing, f'package.xml lacks test_depend for {sorted(missing)}'
