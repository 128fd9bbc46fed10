"""ROS parameter declarations generated from the one table in :mod:`slide_sim.core.params`."""

from typing import Any, Iterable

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.exceptions import InvalidParameterTypeException
from rclpy.node import Node
from rclpy.parameter import Parameter

from slide_sim.core.params import SPEC_BY_NAME, ParameterError, Params, Spec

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


def declare_all(node: Node, specs: Iterable[Spec]) -> dict[str, Any]:
    """Declare every spec on ``node``; return the values in force (overrides applied).

    Raises ParameterError when an override has the wrong type (e.g. ``600`` for a double).
    """
    values = {}
    for spec in specs:
        try:
            param = node.declare_parameter(spec.name, spec.default, descriptor(spec))
        except InvalidParameterTypeException as exc:
            raise ParameterError(spec.name, '(override)', f'{spec.allowed()}; {exc} (write '
                                 '600.0, not 600, for a double)') from None
        values[spec.name] = param.value
    return values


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
