"""The one params reader: values typed as rcl types them, hostile files refused with the reason.

The reference for the typing is rcl itself: a file of values is loaded by real rclpy/rcl
(``rclpy.init`` with ``--params-file``) and every value's type and value compared with
:func:`slide_sim.core.params_file.rcl_scalar`, and libc's ``strtod`` for the range errors.
Hostile files go through the CLI and the node's pre-init check (the node exits 2 on them,
``test_node_lifecycle.py`` runs one end to end here as well).
"""

import ctypes
import ctypes.util
import math
import os
import re
import subprocess

from conftest import executable
from hypothesis import example, given, settings
from hypothesis import strategies as st
import pytest
from rclpy.node import Node
from rosutil import ros_context

from slide_sim.core.params import ParameterError, Params
from slide_sim.core.params_file import (
    MAX_DEPTH,
    LeadingZero,
    load_params_file,
    parse_assignment,
    parse_params_text,
    rcl_scalar,
)
from slide_sim.ros import ros_params

HEAD = '/**:\n  ros__parameters:\n'


def rcl_values(tmp_path, texts: list[str]) -> list:
    """Return the values rcl gives ``p0: texts[0]``, ... in a params file (real rclpy)."""
    path = tmp_path / 'values.yaml'
    path.write_text(HEAD + ''.join(f'    p{i}: {t}\n' for i, t in enumerate(texts)))
    with ros_context('--params-file', str(path)) as ctx:
        node = Node('probe', context=ctx, automatically_declare_parameters_from_overrides=True)
        try:
            return [node.get_parameter(f'p{i}').value for i in range(len(texts))]
        finally:
            node.destroy_node()


def same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


NUMBERS = ['8.0e1', '1e308', '1.0e10', '1e-10', '80', '-0', '+5', '0x1F', '1:20', '1e999',
           '1e-310', '1e-400', '2.2e-308', '0e5', '0.0', '.5', '1.', '1e', '1_0', '0o17',
           '99999999999999999999', '0x1p3', '.inf', '-.Inf', 'nan', 'inf', '-infinity',
           'yes', 'Off', 'True', 'max', '~', 'null', "'5'", '"1e3"', '1.5e+3']


def test_values_are_typed_as_rcl_types_them(tmp_path):
    ours = parse_params_text(HEAD + ''.join(f'    p{i}: {t}\n' for i, t in enumerate(NUMBERS)),
                             'x')['/**']['ros__parameters']
    theirs = rcl_values(tmp_path, NUMBERS)
    for i, text in enumerate(NUMBERS):
        assert same(ours[f'p{i}'], theirs[i]), (text, ours[f'p{i}'], theirs[i])
    # The cases the issue names: numbers, not strings (YAML 1.1 would give '8.0e1').
    assert [ours[f'p{i}'] for i in range(4)] == [80.0, 1e308, 1e10, 1e-10]


def _strtod(text: str):
    libc = ctypes.CDLL(ctypes.util.find_library('c'), use_errno=True)
    libc.strtod.restype = ctypes.c_double
    libc.strtod.argtypes = [ctypes.c_char_p, ctypes.POINTER(ctypes.c_char_p)]
    end = ctypes.c_char_p()
    text_c = ctypes.c_char_p(text.encode())  # kept alive: ``end`` points into it
    ctypes.set_errno(0)
    value = libc.strtod(text_c, ctypes.byref(end))
    return value, ctypes.get_errno(), end.value


def _strtol(text: str):
    """Return libc's strtoll in base 0, as rcl reads an integer: '010' is octal 8."""
    libc = ctypes.CDLL(ctypes.util.find_library('c'), use_errno=True)
    libc.strtoll.restype = ctypes.c_longlong
    libc.strtoll.argtypes = [ctypes.c_char_p, ctypes.POINTER(ctypes.c_char_p), ctypes.c_int]
    end = ctypes.c_char_p()
    text_c = ctypes.c_char_p(text.encode())  # kept alive: ``end`` points into it
    ctypes.set_errno(0)
    value = libc.strtoll(text_c, ctypes.byref(end), 0)
    return value, ctypes.get_errno(), end.value


@settings(max_examples=300, deadline=None)
@given(st.from_regex(r'\A[+-]?(\d{1,4}(\.\d{0,3})?|\.\d{1,3})([eE][+-]?\d{1,3})?\Z'))
@example('010')   # octal 8 for rcl (strtol base 0): the case hypothesis once found
@example('-0755')
@example('080')
@example('.0\u0660')  # an Arabic-Indic zero: strtod stops before it
def test_decimal_numbers_follow_strtod_with_its_range_errors(text):
    value, errno, rest = _strtod(text)
    if re.fullmatch(r'[+-]?0[0-9]+', text):
        # rcl and YAML 1.2 disagree (octal 8 or a double, against a decimal integer): refused
        with pytest.raises(LeadingZero):
            rcl_scalar(text)
        return
    got = rcl_scalar(text)
    if isinstance(got, int):  # an integer is strtol's (base 0: a leading 0 is octal)
        assert (got, 0, b'') == _strtol(text)
    elif errno or rest:
        assert got == text  # rcl keeps what strtod cannot take whole as a string
    else:
        assert isinstance(got, float) and got == value


@settings(max_examples=15, deadline=None)
@given(st.lists(st.one_of(
    st.from_regex(r'\A[+-]?(\d{1,3}\.?\d{0,2}|0[xX][0-9a-f]{1,3})([eE][+-]?\d{1,3})?\Z'),
    st.sampled_from(NUMBERS)).filter(lambda t: not re.fullmatch(r'[+-]?0[0-9]+', t)),
    min_size=1, max_size=30))
def test_a_fuzzed_params_file_is_read_as_rcl_reads_it(tmp_path_factory, texts):
    tmp = tmp_path_factory.mktemp('fuzz')
    ours = parse_params_text(HEAD + ''.join(f'    p{i}: {t}\n' for i, t in enumerate(texts)),
                             'x')['/**']['ros__parameters']
    theirs = rcl_values(tmp, texts)
    for i, text in enumerate(texts):
        assert same(ours[f'p{i}'], theirs[i]), (text, ours[f'p{i}'], theirs[i])


DEEP = HEAD + '    a: ' + '{b: ' * 5000 + '1' + '}' * 5000 + '\n'
HOSTILE = [
    (HEAD.replace('ros__parameters:\n', 'ros__parameters: [1, 2]\n'), 'is a list'),
    (HEAD.replace('ros__parameters:\n', 'ros__parameters: 5\n'), 'is the scalar 5'),
    (HEAD, "'ros__parameters' has no value"),
    ('/**:\n', "'/**' has no value"),
    ('/**: ~\n', 'must hold ros__parameters'),
    (HEAD + '    body.mass: &m 80.0\n    trolley.mass: *m\n', 'anchor or alias'),
    (DEEP, f'nested deeper than {MAX_DEPTH} levels'),
    (HEAD + '    body.mass: 80.0\n    body.mass: 90.0\n', "'body.mass' is given again"),
    (HEAD + '    body.mass: 80.0\n' + HEAD + '    body.mass: 90.0\n', "'/**' is given again"),
    (HEAD + '    body.mass: 80.0\n    body:\n      mass: 90.0\n', 'given twice'),
    (HEAD + '    body.mass: 80\n', 'write 80.0, not 80'),
    (HEAD + '    body.mass: !!float 80\n', 'a tag'),
    (HEAD + '    body.mass: 80.0\n---\n' + HEAD, 'a second YAML document'),
    (HEAD + '    body.mass: 070\n', '070 has a leading zero, which ROS 2 reads as octal 56'),
    (HEAD + '    body.mass: 080\n', 'write 80 (or 80.0 for a double)'),
    ('42\n', 'a mapping of node names'),
]


@pytest.mark.parametrize('text, fragment', HOSTILE)
def test_hostile_params_files_are_refused_with_the_reason_in_the_cli_and_the_node(
        tmp_path, text, fragment):
    path = tmp_path / 'hostile.yaml'
    path.write_text(text)
    with pytest.raises(ParameterError) as info:
        load_params_file(str(path))
    assert fragment in str(info.value)
    out = subprocess.run([executable('slide_sim'), 'simulate', str(path), '--duration', '0.1'],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and fragment in out.stderr, out.stderr
    assert 'Traceback' not in out.stderr
    if 'write 80.0' in fragment:
        return  # the node reads this file and refuses the value when it declares it
    with pytest.raises(ParameterError) as info:
        ros_params.check_params_files(['zipline_sim', '--ros-args', '--params-file', str(path)])
    assert fragment in str(info.value)


def test_the_node_refuses_hostile_files_and_arguments_with_exit_2(tmp_path):
    cases = [(HOSTILE[0][0], 'is a list'), (HOSTILE[5][0], 'anchor or alias'),
             (HOSTILE[10][0], 'write 80.0, not 80')]
    runs = []
    for k, (text, fragment) in enumerate(cases):
        path = tmp_path / f'h{k}.yaml'
        path.write_text(text)
        runs.append((['--params-file', str(path)], fragment))
    runs.append((['-p', 'record.path:='], "a value after ':='"))
    runs.append((['-p', 'body.mass:=[1'], 'not valid YAML'))
    runs.append((['-p', 'body.mass:=070'], 'leading zero'))
    for args, fragment in runs:
        out = subprocess.run([executable('zipline_sim'), '--ros-args', *args, '-p',
                              'record.enabled:=false', '-p', 'sim.duration:=0.1'],
                             capture_output=True, text=True, timeout=120)
        assert out.returncode == 2, (args, out.stderr)
        assert fragment in out.stderr and 'Traceback' not in out.stderr, out.stderr


@pytest.mark.parametrize('text, expected', [
    ('integrator.rtol=1e-10', 1e-10), ('body.mass=8.0e1', 80.0), ('body.mass=80', 80),
    ('sim.stop_on_arrival=true', True), ('sim.time_mode=max', 'max'), ("record.path=''", ''),
])
def test_set_reads_numbers_as_numbers(text, expected):
    name, value = parse_assignment(text)
    assert name == text.split('=')[0] and same(value, expected)


@pytest.mark.parametrize('arg, fragment', [
    ('body.mass=[1', 'not valid YAML'), ('body.mass=*a', 'anchor or alias'),
    ('body.mass=070', 'write 70 (or 70.0'), ('body.mass=080', 'leading zero'),
    ('body.mass=1:20', 'body.mass'), ('body.mass=1_0.0', 'body.mass'),
    ('record.path=', "a value after the '='"), ('integrator.rtol=1e-10', None),
])
def test_set_values_that_are_not_yaml_exit_2_and_rtol_1e_10_runs(arg, fragment):
    out = subprocess.run([executable('slide_sim'), 'simulate', 'zipline', '--duration', '0.05',
                          '--set', arg], capture_output=True, text=True, timeout=120)
    assert 'Traceback' not in out.stderr, out.stderr
    if fragment is None:
        assert out.returncode == 0, out.stderr
    else:
        assert out.returncode == 2 and fragment in out.stderr, out.stderr


def test_the_allowed_range_of_a_dimensionless_number_has_no_stray_unit():
    with pytest.raises(ParameterError) as info:
        Params({'integrator.rtol': 1.0})
    assert str(info.value).endswith('[1e-14, 0.01]'), str(info.value)


def test_a_fifo_as_params_file_or_campaign_spec_is_refused_without_blocking(tmp_path):
    from slide_sim import campaign
    fifo = tmp_path / 'params.yaml'
    os.mkfifo(fifo)
    with pytest.raises(ParameterError, match='a FIFO'):
        load_params_file(str(fifo))
    with pytest.raises(ParameterError, match='a FIFO'):
        ros_params.check_params_files(['zipline_sim', '--ros-args', '--params-file', str(fifo)])
    with pytest.raises(campaign.SpecError, match='FIFO'):
        campaign.load(str(fifo))


@pytest.mark.parametrize('text, expected', [
    ('8.0e1', 80.0), ('1.0e6', 1e6), ('0x1F', 31), ('0', 0), ('-0.5', -0.5), ('0.70', 0.7),
    ('1:20', '1:20'), ('1_0.0', '1_0.0'), ('0o17', '0o17'),
])
def test_numbers_follow_yaml_1_2_where_it_and_rcl_agree(text, expected):
    """YAML 1.2 (core schema): no sexagesimal, no '_' in numbers, 8.0e1 a number."""
    assert same(parse_params_text(text, 'x'), expected)


def test_a_key_is_a_name_in_the_cli_and_the_node_alike(tmp_path):
    """``y:`` under ``obstacle1:`` is obstacle1.y (rcl's reading), not YAML 1.1's True."""
    path = tmp_path / 'obstacle.yaml'
    path.write_text(HEAD + '    obstacle1:\n      y: 2.5\n      n: 1.0\n')
    assert load_params_file(str(path)) == {'obstacle1.y': 2.5, 'obstacle1.n': 1.0}
    path.write_text(HEAD + '    obstacle1:\n      y: 2.5\n')
    assert Params(load_params_file(str(path)))['obstacle1.y'] == 2.5


def test_the_yaml_loader_for_other_inputs_reads_numbers_as_the_params_files(tmp_path):
    """``read_yaml_file``: the loader the RIDES.yaml reader and campaign specs can share."""
    from slide_sim.core.params_file import read_yaml_file
    path = tmp_path / 'RIDES.yaml'
    path.write_text('rides:\n  - name: a\n    rate: 8.0e1\n    big: 1.0e6\n    ratio: 1:20\n'
                    '    id: 1_0.0\n    note:\n')
    assert read_yaml_file(str(path), 'rides file') == {'rides': [
        {'name': 'a', 'rate': 80.0, 'big': 1e6, 'ratio': '1:20', 'id': '1_0.0', 'note': None}]}
    for text, fragment in (('set: {body.mass: 070}\n', 'leading zero'),
                           ('a: &h [1, 2]\nb: *h\n', 'anchor or alias'),
                           ('a: ' + '[' * 100 + ']' * 100 + '\n', 'nested deeper'),
                           ('a: 1\na: 2\n', 'given again')):
        path.write_text(text)
        with pytest.raises(ParameterError, match=fragment) as info:
            read_yaml_file(str(path), 'rides file')
        assert 'rides file' in str(info.value) and str(path) in str(info.value)
    path.write_text('a: ' + 'x' * 100 + '\n')
    with pytest.raises(ParameterError, match='at most 50 bytes'):
        read_yaml_file(str(path), 'rides file', max_bytes=50)
