"""Start-up parameters through real rclpy: params-file keying, ranges, typos, bad files."""

import glob
import json
import os
import subprocess
import sys

from conftest import REPO, executable
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosutil import ros_context

from slide_sim.core.params import SPEC_BY_NAME, SPECS, ParameterError, Params
from slide_sim.core.params_file import load_params_file, params_from_sources
from slide_sim.ros import ros_params

CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')
SHIPPED = sorted(glob.glob(os.path.join(REPO, 'config', '*.yaml')))


def _declared(*ros_args, name='zipline_sim', namespace=None):
    """Declare the node's table on a real node started with ``ros_args``; return the values."""
    with ros_context(*ros_args) as ctx:
        node = Node(name, namespace=namespace, context=ctx)
        try:
            return node.get_fully_qualified_name(), ros_params.declare_all(node, SPECS)
        finally:
            node.destroy_node()


# _declared for several argument lists in a process of its own: Fast DDS's node teardown has
# been seen to hang in this test's 36 contexts (docs/RELIABILITY.md), holding the GIL, where
# neither pytest-timeout nor the watchdog can save the worker's other tests.
DECLARE = """
import json, sys
sys.path.insert(0, sys.argv[2])
from rclpy.node import Node
from rosutil import ros_context
from slide_sim.core.params import SPECS
from slide_sim.ros import ros_params
out = []
for args in json.loads(sys.argv[1]):
    with ros_context(*args) as ctx:
        node = Node('zipline_sim', context=ctx)
        try:
            out.append([node.get_fully_qualified_name(), ros_params.declare_all(node, SPECS)])
        finally:
            node.destroy_node()
print(json.dumps(out))
"""


def _declared_apart(arg_lists):
    """Return ``_declared(*args)`` for each of ``arg_lists``, declared in a fresh process."""
    for _ in range(2):
        try:
            out = subprocess.run([sys.executable, '-c', DECLARE, json.dumps(arg_lists),
                                  os.path.dirname(os.path.abspath(__file__))],
                                 capture_output=True, text=True, timeout=90)
        except subprocess.TimeoutExpired:
            continue  # the teardown hang above: the process is killed; once more
        assert out.returncode == 0, out.stderr
        return json.loads(out.stdout.strip().splitlines()[-1])
    pytest.fail('the node teardown hung in two fresh processes (docs/RELIABILITY.md)')


@pytest.mark.parametrize('path', SHIPPED, ids=os.path.basename)
def test_shipped_configs_apply_under_any_namespace_and_node_name(path):
    expected = load_params_file(path)
    assert any(SPEC_BY_NAME[n].default != v for n, v in expected.items())  # not the defaults
    assert open(path, encoding='utf-8').read().count('\n/**:\n') == 1  # keyed for any node
    remaps = ((['-r', '__ns:=/line2'], '/line2/zipline_sim'), (['-r', '__node:=x'], '/x'),
              (['-r', '__ns:=/line2', '-r', '__node:=x'], '/line2/x'))
    found = _declared_apart([['--params-file', path, *args] for args, _ in remaps])
    for (args, fqn), (name, values) in zip(remaps, found, strict=True):
        assert name == fqn
        assert {n: values[n] for n in expected} == expected, (path, args)


def test_a_file_keyed_by_node_name_misses_a_namespaced_node_but_loads_headless(tmp_path):
    # Why the shipped files are keyed /**: rcl matches `zipline_sim:` to /zipline_sim only.
    old = tmp_path / 'old.yaml'
    old.write_text('zipline_sim:\n  ros__parameters:\n    body.mass: 91.0\n')
    assert _declared('--params-file', str(old))[1]['body.mass'] == 91.0
    assert _declared('--params-file', str(old), '-r', '__ns:=/line2')[1]['body.mass'] == 150.0
    # The headless loader keeps reading the files written before, and the new ones.
    assert params_from_sources([str(old)])['body.mass'] == 91.0
    assert params_from_sources([CONFIG])['body.mass'] == 80.0


@pytest.mark.parametrize('how', ['-p', 'file'])
@pytest.mark.parametrize('name, text, given, fragment', [
    ('body.mass', '-3.0', -3.0, '[1e-06, 1000000.0] kg'),
    ('cable.length', '1.0e9', 1.0e9, '[0.001, 200000.0] m'),
    ('body.mass', 'heavy', 'heavy', 'a finite number'),
    ('body.mass', '600', 600, 'write 600.0, not 600'),
    ('sim.rate', '-5.0', -5.0, 'sim.rate'),
])
def test_a_bad_start_up_value_raises_parameter_error_with_the_value_given(
        how, name, text, given, fragment, tmp_path):
    if how == '-p':
        args = ['-p', f'{name}:={text}']
    else:
        path = tmp_path / 'bad.yaml'
        path.write_text(f'/**:\n  ros__parameters:\n    {name}: {text}\n')
        args = ['--params-file', str(path)]
    with pytest.raises(ParameterError) as info:
        _declared(*args)
    assert info.value.name == name and info.value.value == given
    assert type(info.value.value) is type(given)
    assert fragment in str(info.value) and '(override)' not in str(info.value)


def test_unknown_start_up_names_are_listed_with_the_closest_known_ones(tmp_path):
    typo = tmp_path / 'typo.yaml'
    typo.write_text('/**:\n  ros__parameters:\n    body.mas: 90.0\n    body.mass: 70.0\n')
    with ros_context('--params-file', str(typo), '-p', 'no_such:=1', '-p',
                     'use_sim_time:=false') as ctx:
        node = Node('renamed', namespace='/line2', context=ctx)
        values = ros_params.declare_all(node, SPECS)
        assert values['body.mass'] == 70.0
        # use_sim_time is rclpy's own, declared by every node: not unknown.
        assert ros_params.unknown_overrides(node, SPECS) == ['body.mas', 'no_such']
        with pytest.raises(ParameterError) as info:
            ros_params.refuse_unknown(node, SPECS)
        text = str(info.value)
        assert "'body.mas' (did you mean 'body.mass'" in text and "'no_such'" in text
        # At most the three closest names, not the ~180 known ones; --help lists them all.
        assert 'unknown to renamed' in text and 'cable.span' not in text
        assert 'renamed --help lists them' in text
        node.destroy_node()
    with ros_context('--params-file', CONFIG, '-p', 'body.mass:=70.0') as ctx:
        node = Node('zipline_sim', context=ctx)
        ros_params.declare_all(node, SPECS)
        assert ros_params.unknown_overrides(node, SPECS) == []
        ros_params.refuse_unknown(node, SPECS)  # no error
        node.destroy_node()


def _bad_files(tmp_path):
    binary = tmp_path / 'binary.yaml'
    binary.write_bytes(b'\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe')
    latin1 = tmp_path / 'latin1.yaml'
    latin1.write_bytes('/**:\n  ros__parameters:\n    frame_id: "Zürich"\n'.encode('latin-1'))
    nul = tmp_path / 'nul.yaml'
    nul.write_bytes(b'/**:\n  ros__parameters:\n    body.mass: 80.0\x00\n')
    broken = tmp_path / 'broken.yaml'
    broken.write_text('/**:\n  ros__parameters: [\n')
    folder = tmp_path / 'folder.yaml'
    folder.mkdir()
    return [(str(tmp_path / 'missing.yaml'), 'no such file'), (str(folder), 'a folder'),
            (str(binary), 'not UTF-8'), (str(latin1), 'not UTF-8'), (str(nul), 'NUL bytes'),
            (str(broken), 'valid YAML')]


def test_check_params_files_refuses_each_bad_file_before_rclpy_init(tmp_path):
    for path, fragment in _bad_files(tmp_path):
        with pytest.raises(ParameterError) as info:
            ros_params.check_params_files(['zipline_sim', '--ros-args', '-p', 'a:=1',
                                           '--params-file', CONFIG, '--params-file', path])
        assert info.value.value == path and fragment in str(info.value), str(info.value)
    scalar = tmp_path / 'scalar.yaml'
    scalar.write_text('42\n')
    with pytest.raises(ParameterError, match='a mapping of node names'):
        ros_params.check_params_files(['x', '--ros-args', '--params-file', str(scalar)])
    # Good files pass; a --params-file outside --ros-args is the program's own argument.
    ros_params.check_params_files(['x', '--ros-args', '--params-file', CONFIG, '--',
                                   '--params-file', str(tmp_path / 'missing.yaml')])
    ros_params.check_params_files(['x'])
    assert ros_params.params_file_paths(['x', '--ros-args', '--params-file', 'a', '--', 'b',
                                         '--ros-args', '--params-file', 'c']) == ['a', 'c']


def test_the_headless_loader_refuses_each_bad_file(tmp_path):
    for path, fragment in _bad_files(tmp_path):
        with pytest.raises(ParameterError) as info:
            load_params_file(path)
        assert info.value.value == path and fragment in str(info.value), str(info.value)


def test_slide_sim_simulate_exits_2_on_a_bad_config_file(tmp_path):
    for path, fragment in _bad_files(tmp_path):
        out = subprocess.run([executable('slide_sim'), 'simulate', path, '--duration', '0.1'],
                             capture_output=True, text=True, timeout=120)
        assert out.returncode == 2, (path, out.stderr)
        assert path in out.stderr and 'Traceback' not in out.stderr, out.stderr
        if 'missing' not in path:  # a missing name is looked up among the scenarios first
            assert fragment in out.stderr, out.stderr


def test_changed_names_only_the_values_that_really_differ():
    current = Params(load_params_file(CONFIG))
    dump = [Parameter(name, value=current[name]) for name in current]
    dump.append(Parameter('use_sim_time', value=False))  # not ours: never reported
    assert ros_params.changed(current, dump) == []
    # An int for a double of the same value is no change; a refused value is reported.
    same = [Parameter('body.mass', value=80), Parameter('cable.span', value=600.0)]
    assert ros_params.changed(current, same) == []
    edits = [Parameter('body.mass', value=81.0), Parameter('gravity', value=9.81),
             Parameter('sim.time_mode', value='max'), Parameter('cable.span', value=-1.0)]
    assert ros_params.changed(current, edits) == ['body.mass', 'sim.time_mode', 'cable.span']
