"""Launch arguments, checked before any node starts (the launch files call these first).

A launch argument is text. Read late, by a node's parameter, a bad one failed only after
the other nodes had started: ``closed_loop.launch.py rider_mass:=abc`` left ``zipline_sim``
running, orphaned in lockstep. Each launch file therefore checks all of its
arguments in an ``OpaqueFunction`` and creates the nodes only when every one is valid.
"""

import math

from slide_sim.control.braking_curve import SPEC_BY_NAME_CONTROLLER
from slide_sim.core.params import ParameterError
from slide_sim.ros import ros_params


def params_file(path: str) -> str:
    """Return ``path`` if it is a readable params file; else raise ParameterError."""
    if not path:
        raise ParameterError('params_file', path, 'the path of a zipline_sim params file')
    ros_params.check_params_files(['launch', '--ros-args', '--params-file', path])
    return path


def double(name: str, text: str, spec_name: str) -> float:
    """Return launch argument ``name`` as the double parameter ``spec_name`` takes it.

    ``90`` reads as 90.0 (launch_ros would pass the integer 90, which rclpy refuses for a
    double); ``abc``, ``nan`` or a value outside the parameter's range are refused.
    """
    spec = SPEC_BY_NAME_CONTROLLER[spec_name]
    try:
        value = float(text)
    except ValueError:
        raise ParameterError(name, text, spec.allowed()) from None
    if not math.isfinite(value):
        raise ParameterError(name, text, spec.allowed())
    try:
        return spec.coerce(value)
    except ParameterError as exc:
        raise ParameterError(name, text, exc.allowed) from None


def closed_loop(values: dict[str, str]) -> dict:
    """Check the arguments of ``closed_loop.launch.py``; return them typed."""
    return {'params_file': params_file(values['params_file']),
            'rider_mass': double('rider_mass', values['rider_mass'], 'rider.mass')}
