"""ROS parameter declarations generated from the one table in :mod:`slide_sim.core.params`."""

import difflib
import sys
from typing import Any, Iterable, Mapping, Sequence

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from slide_sim.core.params import (
    SPEC_BY_NAME,
    ParameterError,
    Params,
    Spec,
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
            hint = (' (write 600.0, not 600, for a double)'
                    if spec.kind is float and isinstance(given, int) else '')
            raise ParameterError(spec.name, given, spec.allowed() + hint) from None
        except InvalidParameterValueException:
            raise ParameterError(spec.name, _given(node, spec.name), spec.allowed()) from None
        values[spec.name] = param.value
    return values


# Names rclpy itself reads from the overrides without declaring them: QoS overrides are
# declared only for publishers created with QoSOverridingOptions, which slide_sim does not use.
_RCLPY_PREFIXES = ('qos_overrides.',)


def unknown_overrides(node: Node, specs: Iterable[Spec]) -> list[str]:
    """Names the node was given at start-up (``-p``, params files) that it does not declare.

    Call after ``declare_all``.  A typo such as ``body.mas: 90`` would otherwise be ignored
    by rclpy and the node would run on the default.  Sorted; empty when all are known.
    """
    known = {spec.name for spec in specs}
    return sorted(name for name in node._parameter_overrides
                  if name not in known and not node.has_parameter(name)
                  and not name.startswith(_RCLPY_PREFIXES))


def refuse_unknown(node: Node, specs: Iterable[Spec]) -> None:
    """Raise ParameterError listing each unknown start-up name with the closest known names."""
    specs = tuple(specs)
    unknown = unknown_overrides(node, specs)
    if not unknown:
        return
    known = sorted(spec.name for spec in specs)
    parts = []
    for name in unknown:
        close = difflib.get_close_matches(name, known, n=3, cutoff=0.6)
        parts.append(f'{name!r} (did you mean {", ".join(map(repr, close))}?)' if close
                     else f'{name!r}')
    given = ({n: _given(node, n) for n in unknown} if len(unknown) > 1
             else _given(node, unknown[0]))
    raise ParameterError(', '.join(unknown), given,
                         f'unknown to {node.get_name()}: ' + '; '.join(parts)
                         + '. Known: ' + ', '.join(known))


def params_file_paths(args: Sequence[str]) -> list[str]:
    """Return the ``--params-file PATH`` paths inside the ``--ros-args`` blocks of ``args``."""
    paths = []
    in_ros = False
    items = list(args)
    for i, arg in enumerate(items):
        if arg == '--ros-args':
            in_ros = True
        elif arg == '--':
            in_ros = False
        elif in_ros and arg == '--params-file' and i + 1 < len(items):
            paths.append(items[i + 1])
    return paths


def check_params_files(args: Sequence[str] | None = None) -> None:
    """Refuse a missing, folder, non-UTF-8 or non-YAML ``--params-file`` before rclpy.init.

    ``args`` is what ``rclpy.init`` will get (None: ``sys.argv``, as rclpy does).  Raises
    ParameterError naming the first bad path and what is wrong with it; rcl would raise an
    RCLError traceback from ``rclpy.init`` instead.
    """
    for path in params_file_paths(sys.argv if args is None else args):
        doc = read_params_yaml(path)
        if not isinstance(doc, Mapping):
            raise ParameterError('params file', path, 'a mapping of node names (or /**) to '
                                 'ros__parameters: sections')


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


def validate(current: Params, changes: Iterable[Parameter]) -> tuple[Params | None, str]:
    """Check a batch of parameter changes; return the new Params (or None) and a reason."""
    updates = {}
    for param in changes:
        spec = SPEC_BY_NAME.get(param.name)
        if spec is None:
            continue  # not ours (use_sim_time, qos overrides): rclpy handles those
        if param.type_ == Parameter.Type.NOT_SET:
            return None, f'parameter {param.name!r} cannot be undeclared'
        updates[param.name] = param.value
    try:
        return current.replace(updates), ''
    except ParameterError as exc:
        return None, str(exc)


def result(ok: bool, reason: str = '') -> SetParametersResult:
    return SetParametersResult(successful=ok, reason=reason)
