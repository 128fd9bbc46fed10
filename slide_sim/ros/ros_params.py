"""ROS parameter declarations generated from the one table in :mod:`slide_sim.core.params`."""

import difflib
import re
import sys
from typing import Any, Iterable, Mapping, Sequence

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.exceptions import (
    InvalidNamespaceException,
    InvalidNodeNameException,
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterNotDeclaredException,
)
from rclpy.node import Node
from rclpy.parameter import Parameter

from slide_sim.core.params import SPEC_BY_NAME, ParameterError, Params, Spec
from slide_sim.core.params_file import (
    flatten,
    int_for_double,
    params_sections,
    parse_params_text,
    read_params_yaml,
)

_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}


def descriptor(spec: Spec) -> ParameterDescriptor:
    """Build the ROS descriptor of a spec: description, unit, when it applies, range."""
    when = 'applies live' if spec.live else 'applies on ~/reset'
    unit = f' [{spec.unit}]' if spec.unit and spec.unit != '1' else ''
    d = ParameterDescriptor(
        name=spec.name, type=_TYPES[spec.kind],
        description=f'{spec.description}{unit} ({when})',
        additional_constraints=spec.allowed())
    # rclpy enforces these closed ranges on every set; open ends are checked by Spec.coerce.
    if spec.kind is float and (spec.low is not None or spec.high is not None):
        d.floating_point_range = [FloatingPointRange(
            from_value=float(spec.low if spec.low is not None else -1.7976931348623157e308),
            to_value=float(spec.high if spec.high is not None else 1.7976931348623157e308),
            step=0.0)]
    elif spec.kind is int and (spec.low is not None or spec.high is not None):
        d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high),
                                        step=1)]
    return d


def _given(node: Node, name: str) -> Any:
    """Return the start-up value given for ``name`` (-p or a params file), else None."""
    # rclpy has no public getter for the overrides; this dict is what declare_parameter reads.
    override = node._parameter_overrides.get(name)
    return None if override is None else override.value


def declare_all(node: Node, specs: Iterable[Spec]) -> dict[str, Any]:
    """Declare every spec on ``node``; return the values in force (overrides applied).

    Raises ParameterError naming the parameter, the value it was given and what is allowed,
    when an override has the wrong type (``600`` or ``'heavy'`` for a double) or lies outside
    the declared range (``body.mass:=-3.0``), instead of rclpy's exceptions.
    """
    values = {}
    for spec in specs:
        try:
            param = node.declare_parameter(spec.name, spec.default, descriptor(spec))
        except InvalidParameterTypeException:
            given = _given(node, spec.name)
            if spec.kind is float and isinstance(given, int) and not isinstance(given, bool):
                raise int_for_double(spec.name, given) from None
            raise ParameterError(spec.name, given, spec.allowed()) from None
        except InvalidParameterValueException:
            raise ParameterError(spec.name, _given(node, spec.name), spec.allowed()) from None
        values[spec.name] = param.value
    return values


# Names rclpy itself reads from the overrides without declaring them: QoS overrides are
# declared only for publishers created with QoSOverridingOptions, which slide_sim does not use.
_RCLPY_PREFIXES = ('qos_overrides.',)


def unknown_overrides(node: Node, specs: Iterable[Spec], others: Iterable[str] = ()
                      ) -> list[str]:
    """Names the node was given at start-up (``-p``, params files) that it does not declare.

    Call after ``declare_all``.  A typo such as ``body.mas: 90`` would otherwise be ignored
    by rclpy and the node would run on the default.  ``others``: names of another node's
    parameters that a shared ``/**:`` file may give this node too (not typos).  Sorted;
    empty when all are known.
    """
    known = {spec.name for spec in specs} | set(others)
    return sorted(name for name in node._parameter_overrides
                  if name not in known and not node.has_parameter(name)
                  and not name.startswith(_RCLPY_PREFIXES))


def _with_closest(name: str, known: Sequence[str], node: str) -> str:
    """``'rider.mas' (did you mean 'rider.mass'?)``: the three closest names at most."""
    close = difflib.get_close_matches(name, known, n=3, cutoff=0.6)
    return (f'{name!r} (did you mean {", ".join(map(repr, close))}?)' if close
            else f'{name!r} (no known name is close; {node} --help lists them)')


def refuse_unknown(node: Node, specs: Iterable[Spec], others: Iterable[str] = ()) -> None:
    """Raise ParameterError naming each unknown start-up name with the closest known names.

    ``others`` as in :func:`unknown_overrides`.  Also names an undeclared name set later
    (``ros2 param set``) the same way (:func:`name_undeclared`).
    """
    specs = tuple(specs)
    name_undeclared(node)
    unknown = unknown_overrides(node, specs, others)
    if not unknown:
        return
    known = sorted(spec.name for spec in specs)
    parts = [_with_closest(name, known, node.get_name()) for name in unknown]
    given = ({n: _given(node, n) for n in unknown} if len(unknown) > 1
             else _given(node, unknown[0]))
    raise ParameterError(', '.join(unknown), given,
                         f'unknown to {node.get_name()}: ' + '; '.join(parts))


class UndeclaredParameter(ParameterNotDeclaredException):
    """rclpy's refusal of an undeclared name, saying the name and the closest known ones."""

    def __init__(self, text: str):
        Exception.__init__(self, text)


def name_undeclared(node: Node) -> None:
    """Make a set of an undeclared name answer with the name and the closest declared ones.

    rclpy's parameter service answers ``Invalid access to undeclared parameter(s): []`` (its
    list is an exhausted generator); its service calls ``node.set_parameters_atomically``
    and reports the exception's text, so the node's method is wrapped here.
    """
    inner = node.set_parameters_atomically

    def set_parameters_atomically(parameter_list):
        try:
            return inner(parameter_list)
        except ParameterNotDeclaredException:
            known = sorted(node._parameters)
            names = [p.name for p in parameter_list if p.name not in node._parameters]
            raise UndeclaredParameter(
                f'unknown to {node.get_name()}: '
                + '; '.join(_with_closest(n, known, node.get_name()) for n in names)
                + ' (a parameter cannot be added at run time)') from None

    node.set_parameters_atomically = set_parameters_atomically


def ros_arguments(args: Sequence[str]) -> list[tuple[str, str]]:
    """Return the ``(flag, value)`` pairs of ``--params-file`` and ``-p`` in ``--ros-args``."""
    pairs = []
    in_ros = False
    items = list(args)
    for i, arg in enumerate(items):
        if arg == '--ros-args':
            in_ros = True
        elif arg == '--':
            in_ros = False
        elif in_ros and arg in ('--params-file', '-p', '--param') and i + 1 < len(items):
            pairs.append(('-p' if arg == '--param' else arg, items[i + 1]))
        elif in_ros and arg in ('--params-file', '-p', '--param'):
            pairs.append((arg, None))
    return pairs


def params_file_paths(args: Sequence[str]) -> list[str]:
    """Return the ``--params-file PATH`` paths inside the ``--ros-args`` blocks of ``args``."""
    return [v for flag, v in ros_arguments(args) if flag == '--params-file' and v is not None]


def check_params_files(args: Sequence[str] | None = None) -> None:
    """Refuse a bad ``--params-file`` or ``-p name:=value`` before rclpy.init, with the reason.

    ``args`` is what ``rclpy.init`` will get (None: ``sys.argv``, as rclpy does).  A params
    file is read by the same reader as the CLI's (:func:`slide_sim.core.params_file.
    read_params_yaml`): missing, a folder or a FIFO, not UTF-8, not YAML, a key given twice,
    anchors, a nesting too deep, a section without a non-empty ``ros__parameters:`` mapping.
    A ``-p`` value must be YAML as rcl reads it, and not empty.  Raises ParameterError naming
    the first fault; rcl would raise an RCLError traceback from ``rclpy.init`` instead, or
    silently take the last of two values.
    """
    for flag, value in ros_arguments(sys.argv if args is None else args):
        if value is None:
            raise ParameterError(flag, None, f'{flag} needs a value after it')
        if flag == '--params-file':
            doc = read_params_yaml(value)
            for _, values in params_sections(doc, f'params file {value}'):
                flatten(values)  # a name given twice, dotted and nested
            continue
        name, sep, text = value.partition(':=')
        if not sep or not name:
            raise ParameterError('-p', value, 'name:=value, for example -p body.mass:=80.0')
        if not text.strip():
            raise ParameterError('-p', value, f"a value after ':=' (ROS 2 refuses an empty "
                                 f"one; -p \"{name}:=''\" for an empty string)")
        parse_params_text(text, f'-p {name}')


class RosArgumentsError(ParameterError):
    """``--ros-args`` that rcl refuses (a remap rule, a node name or namespace, a log level)."""

    def __init__(self, reason: str):
        self.name, self.value, self.allowed = '--ros-args', None, reason
        ValueError.__init__(self, f'--ros-args: {reason}')


_RCL_DETAIL = re.compile(r'(?:failed to initialize rcl: )?(.*?)(?:\. Error: .*|, at /.*)?$',
                         re.DOTALL)
_NAME_RULES = ('a node name is letters, digits and _, not starting with a digit; a namespace '
               'is /name/name... of such names')


def init(argv: Sequence[str], **kwargs) -> None:
    """Call ``rclpy.init``; raise RosArgumentsError (exit 2) for arguments rcl refuses.

    rcl answers a bad remap rule (``-r __ns:=/1bad``) with an RCLError traceback.
    """
    try:
        rclpy.init(args=argv, **kwargs)
    except RCLError as exc:
        rclpy.try_shutdown()
        detail = _RCL_DETAIL.match(' '.join(str(exc).split())).group(1)
        raise RosArgumentsError(f'rcl refused them: {detail} ({_NAME_RULES})') from None


def non_ros_args(argv: Sequence[str]) -> list[str]:
    """Return ``argv`` without its ROS arguments; RosArgumentsError for those rcl refuses."""
    from rclpy.utilities import remove_ros_args
    try:
        return remove_ros_args(list(argv))
    except RCLError as exc:
        detail = _RCL_DETAIL.match(' '.join(str(exc).split())).group(1)
        detail = detail.removeprefix('Failed to parse ROS arguments: ')
        raise RosArgumentsError(f'rcl refused them: {detail} ({_NAME_RULES})') from None


def create(node_class, **kwargs):
    """Create the node; RosArgumentsError for a node name or namespace rclpy refuses."""
    try:
        return node_class(**kwargs)
    except (InvalidNamespaceException, InvalidNodeNameException, RCLError) as exc:
        text = ' '.join(str(exc).split())
        if isinstance(exc, RCLError) and 'name' not in text.lower():
            raise  # not about the names: a fault of rcl, not of the arguments
        raise RosArgumentsError(f'{text} ({_NAME_RULES})') from None


def changed(current: Mapping[str, Any], changes: Iterable[Parameter]) -> list[str]:
    """Names of the declared parameters in ``changes`` whose value differs from ``current``.

    ``ros2 param load`` of an unchanged dump sets every parameter to the value it has; only
    those that really change are pending.  Values are compared after the spec's coercion
    (80 equals 80.0); a value the spec refuses counts as a change (validation reports it).
    """
    names = []
    for param in changes:
        spec = SPEC_BY_NAME.get(param.name)
        if spec is None or param.name not in current:
            continue
        try:
            same = spec.coerce(param.value) == current[param.name]
        except ParameterError:
            same = False
        if not same:
            names.append(param.name)
    return names


# What a running node cannot change, not even on ~/reset: its topics depend on it.
FIXED_FOR_THE_NODE = frozenset(('dispatch.count',))


def validate(current: Params, changes: Iterable[Parameter]) -> tuple[Params | None, str]:
    """Check a batch of parameter changes; return the new Params (or None) and a reason."""
    updates = {}
    for param in changes:
        spec = SPEC_BY_NAME.get(param.name)
        if spec is None:
            continue  # not ours (use_sim_time, qos overrides): rclpy handles those
        if param.type_ == Parameter.Type.NOT_SET:
            return None, f'parameter {param.name!r} cannot be undeclared'
        if param.name in FIXED_FOR_THE_NODE and param.value != current[param.name]:
            return None, (f'{param.name} = {param.value!r} refused: the node publishes '
                          f'{current[param.name]} rider(s), each on its own topics; restart '
                          'the node to change the number of riders')
        updates[param.name] = param.value
    try:
        return current.replace(updates), ''
    except ParameterError as exc:
        return None, str(exc)


def result(ok: bool, reason: str = '') -> SetParametersResult:
    return SetParametersResult(successful=ok, reason=reason)
