"""Launch arguments, checked before any node starts (the launch files call these first).

A launch argument is text. Read late, by a node's parameter, a bad one failed only after
the other nodes had started: ``closed_loop.launch.py rider_mass:=abc`` left ``zipline_sim``
running, orphaned in lockstep. Each launch file therefore checks all of its
arguments in an ``OpaqueFunction`` and creates the nodes only when every one is valid.
"""

import math

from slide_sim.control.braking_curve import SPEC_BY_NAME_CONTROLLER
from slide_sim.core.params import ParameterError, Params
from slide_sim.core.params_file import load_params_file
from slide_sim.ros import ros_params


def params_file(path: str) -> str:
    """Return ``path`` if it is a readable params file zipline_sim takes; else ParameterError.

    Its names and values are checked as the node will check them (a typo ``body.mas``,
    with the closest names), so that a bad file starts no node at all.
    """
    if not path:
        raise ParameterError('params_file', path, 'the path of a zipline_sim params file')
    ros_params.check_params_files(['launch', '--ros-args', '--params-file', path])
    Params(load_params_file(path))
    return path


def simulator_failed(name: str, returncode: int | None) -> str | None:
    """Say why the launch must fail when node ``name`` exited with ``returncode``, or None.

    The launch files end the launch when the simulator ends; a simulator that failed (exit
    status 2 for bad input, 1 for a failed run, a signal) must make ``ros2 launch`` fail too,
    so that a script sees it: the launch files raise this text, which launch reports as
    "Caught exception in launch" and exits 1.
    """
    if returncode == 0 or returncode is None:
        return None
    how = (f'was killed by signal {-returncode}' if returncode < 0
           else f'exited with status {returncode}')
    return f'{name} {how}; see its log above'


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
