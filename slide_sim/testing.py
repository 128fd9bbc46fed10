"""A closed-loop harness: zipline_sim in lockstep against the brake controller under test.

    from slide_sim.testing import closed_loop

    with closed_loop({'body.mass': 80.0}) as loop:
        controller = MyController(context=loop.context)        # a Node in the same executor
        result = loop.run(controller, until='arrival', time_limit=90.0)
    # or: loop.run(['./my_controller', '--ros-args', ...])   # a command: a separate process

    result.summary['arrival_speed_kmh'], result.t, result.x, result.speed, result.brake_force

Several riders (``{'dispatch.count': 2, ...}``): the simulator waits each step for one command
per trolley (``rider_<i>/brake/command``), from one controller node for all or one node per
trolley (``loop.run([node_0, node_1])``); ``result.rider(i)`` is rider i's trajectory and
summary, ``result.summary`` the line's (``riders``: every rider's). Several riders end by
time only (``until='time'``): the core refuses the arrival and position stops for them.

The simulator runs in this process in ``lockstep`` mode, with its own rclpy Context; a node
controller shares its executor, a command controller is started as a process (any language)
with ``use_sim_time:=true`` appended when it is a ROS executable.  The run is recorded to
MCAP (kept when ``keep_mcap`` names a file, else in a temporary folder) and loaded with
:mod:`slide_sim.analysis`: the arrays and the summary come from the same file that
``slide_sim report`` would read.  Same inputs, same trajectory, to the bit.
"""

from contextlib import contextmanager
from dataclasses import dataclass
import os
import shutil
import subprocess
import tempfile

import numpy as np
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from slide_sim import analysis
from slide_sim.core import scenarios
from slide_sim.core.params import SPEC_BY_NAME, ParameterError
from slide_sim.ros import ros_params
from slide_sim.ros.serve import make_executor
from slide_sim.ros.zipline_sim import ZiplineSim

UNTIL = ('arrival', 'position', 'time')


@dataclass
class ClosedLoopResult:
    """The trajectory (on the state time base) and the analysis of one closed-loop run."""

    run: analysis.RecordedRun
    mcap: str | None

    @property
    def summary(self) -> dict:
        return self.run.summary

    @property
    def riders(self) -> int:
        """How many riders the line carried."""
        return max(1, len(self.run.riders))

    def rider(self, i: int) -> 'ClosedLoopResult':
        """Return rider ``i``'s trajectory and summary (several riders; 0 of one is all)."""
        if not self.run.riders:
            if i != 0:
                raise IndexError(f'rider {i}: this run carried one rider (rider 0)')
            return self
        return ClosedLoopResult(self.run.riders[i], self.mcap)

    def __getattr__(self, name: str) -> np.ndarray:
        derived = self.__dict__['run'].derived
        if name == 'x':
            return derived['a']
        if name in derived:
            return derived[name]
        raise AttributeError(name)


class ClosedLoop:
    """One harness session; use it through :func:`closed_loop`."""

    def __init__(self, overrides: dict, params_file: str | None, keep_mcap: str | None,
                 lockstep_timeout: float):
        args = ['slide_sim_testing', '--ros-args']
        if params_file:
            # A shipped scenario by name ('zipline_controlled'), as `slide_sim simulate`
            # takes it; a path is read by the one params reader (rcl would raise RCLError).
            try:
                path = scenarios.resolve(params_file)
            except FileNotFoundError as exc:
                raise ParameterError('params_file', params_file, str(exc)) from None
            args += ['--params-file', path]
            ros_params.check_params_files(args)
        self.context = Context()
        rclpy.init(context=self.context, args=args)
        self._overrides = dict(overrides)
        self._keep = keep_mcap
        self._tmp = tempfile.mkdtemp(prefix='slide_sim_closed_loop_')
        self._timeout = lockstep_timeout
        self._runs = 0

    def run(self, controller, until: str = 'arrival', time_limit: float = 120.0,
            position: float = 0.0, env: dict | None = None) -> ClosedLoopResult:
        """Run until ``until`` holds, or for ``time_limit`` simulated seconds at most.

        ``until``: 'arrival' (the lower support), 'position' (the trolley passes
        ``position`` m, e.g. the end of a braking zone) or 'time'. ``controller``: an rclpy
        Node, a list of Nodes (one per trolley, say), or a command (a list of strings).
        """
        if until not in UNTIL:
            raise ValueError(f'until = {until!r}: one of {UNTIL}')
        if until == 'position' and not position > 0.0:
            raise ValueError('until = "position" needs position > 0 (m along the span)')
        self._runs += 1
        path = self._keep or os.path.join(self._tmp, f'run{self._runs}.mcap')
        values = {**self._overrides, 'sim.time_mode': 'lockstep', 'sim.duration': time_limit,
                  'sim.stop_on_arrival': until == 'arrival',
                  'sim.stop_at_position': position if until == 'position' else 0.0,
                  'sim.lockstep_timeout':
                  self._timeout, 'record.enabled': True, 'record.path': path,
                  'record.overwrite': True}
        # Coerce to the declared types (80 -> 80.0), and refuse a bad value with its reason.
        values = {k: SPEC_BY_NAME[k].coerce(v) if k in SPEC_BY_NAME else v
                  for k, v in values.items()}
        sim = ZiplineSim(context=self.context,
                         parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
        executor = make_executor(self.context, sim.simulation.params['sim.executor'])
        executor.add_node(sim)
        process = None
        nodes = _nodes(controller)
        try:
            if not nodes:
                command = list(controller)
                if '--ros-args' in command:
                    command += ['-p', 'use_sim_time:=true']
                process = subprocess.Popen(command, env={**os.environ, **(env or {})})
            else:
                for node in nodes:
                    executor.add_node(node)
            code = sim.run(executor)
            if code != 0:
                raise RuntimeError(f'zipline_sim ended with status {code}')
        finally:
            sim.close()
            if process is not None:
                process.terminate()
                try:
                    process.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    process.kill()
            for node in nodes:
                executor.remove_node(node)
            executor.shutdown()
            sim.destroy_node()
        return ClosedLoopResult(analysis.load(path), path if self._keep else None)

    def close(self) -> None:
        rclpy.try_shutdown(context=self.context)
        shutil.rmtree(self._tmp, ignore_errors=True)


def _nodes(controller) -> list:
    """Return the controller node(s) to spin with the simulator; [] for a command to start."""
    if isinstance(controller, Node):
        return [controller]
    if (isinstance(controller, (list, tuple)) and controller
            and all(isinstance(c, Node) for c in controller)):
        return list(controller)
    return []


@contextmanager
def closed_loop(overrides: dict | None = None, params_file: str | None = None,
                keep_mcap: str | None = None, lockstep_timeout: float = 10.0):
    """Yield a :class:`ClosedLoop` for simulator parameter ``overrides`` (dotted names).

    They apply on top of ``params_file``: a params file, or a shipped scenario by name
    (``'zipline_controlled'``, as ``slide_sim simulate`` takes it; ``slide_sim scenarios``
    lists them). A missing or bad file raises ParameterError naming it, before ROS starts.
    ``keep_mcap`` keeps the recording at that path.
    """
    loop = ClosedLoop(overrides or {}, params_file, keep_mcap, lockstep_timeout)
    try:
        yield loop
    finally:
        loop.close()
