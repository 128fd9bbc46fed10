"""The ``zipline_sim`` node: ROS wiring around the core's run loop (:class:`Run`).

It declares the parameters, publishes each step's bytes, takes brake commands and serves
``~/reset``, ``~/pause``, ``~/step`` and the simulation standard (:mod:`.sim_standard`). A run
(stop rules, failure, parameters, stale commands) is the core's :class:`Run`, as headless.
Concerns: the bytes (emitter), :mod:`.schedule`, :mod:`.lockstep`, :mod:`.diagnostics`,
:mod:`.recordings`, :mod:`.outputs`, :mod:`.serve`, :mod:`.usage`. The loop runs in the thread
calling :meth:`ZiplineSim.run` and serves the executor between steps: no callback races it.
"""

import gc
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from std_srvs.srv import SetBool, Trigger

from slide_sim import summary_text
from slide_sim.core.initial_conditions import InitialConditionError
from slide_sim.core.loads import passed_support_warning
from slide_sim.core.pacing import Pacer
from slide_sim.core.params import NODE_NAME, SPEC_BY_NAME, SPECS, ParameterError, Params
from slide_sim.core.run import FAILED
from slide_sim.core.simulator import IntegrationError
from slide_sim.core.units import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, stamp_ns
from slide_sim.core.warmup import compile_kernels
from slide_sim.recording.emitter import StepEmitter, rider_count
from slide_sim.recording.riders_run import make_run
from slide_sim.ros import lockstep, ros_params, usage
from slide_sim.ros.commands import command_topics, subscribe_trolleys
from slide_sim.ros.diagnostics import ERROR, Diagnostics
from slide_sim.ros.outputs import Outputs
from slide_sim.ros.recordings import NodeRecordings
from slide_sim.ros.schedule import Schedule, describe
from slide_sim.ros.serve import ContextWatch, StopSignals, make_executor, serve
from slide_sim.ros.sim_standard import SimStandard
from slide_sim.topic_names import DIAGNOSTICS


class ZiplineSim(Node):
    """Zipline simulator node (module docstring, README); ``simulation``: the :class:`Run`.

    Read ``simulation`` (``.state``, ``.summary()``); change it by parameters, topics, services.
    """

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        values = ros_params.declare_all(self, SPECS)  # checked before the kernels compile
        ros_params.refuse_unknown(self, SPECS)  # a typo in a params file is not a default
        params = Params(values)                # raises ParameterError
        compile_kernels(self.get_logger().info)  # before simulated time starts
        self.simulation = make_run(params)     # raises ParameterError, InitialConditionError
        self._accepted = None                  # the batch the on-set callback just validated
        self.exit_code = EXIT_OK
        self._stop_requested = self.paused = False
        self._watch = ContextWatch(self.context)  # a flag, not ok() at every step
        self._pacer = Pacer()
        self._step = None                      # the bytes of the state last published
        self._subscribe_riders()
        self._schedule = Schedule(self.simulation, self._pacer, self.lockstep,
                                  self.get_logger(), self._interrupted, self._fail)
        self._recordings = NodeRecordings(self.get_logger(), self._topic_names, lambda why: (
            self.diagnostics.publish(ERROR, 'recording failed: ' + why)))
        self.diagnostics = Diagnostics(self, self._out.by_topic[DIAGNOSTICS], self.simulation,
                                       self._pacer, self.lockstep,
                                       lambda: self._recordings.current, self._idle)
        self.create_service(Trigger, '~/reset', self.reset_callback)
        self.create_service(SetBool, '~/pause', self.pause_callback)
        self.create_service(Trigger, '~/step', self.step_callback)
        self.add_on_set_parameters_callback(self.validate_parameters_callback)
        self.add_post_set_parameters_callback(self.apply_parameters_callback)
        self.emitter = self._new_emitter(self._recordings.start(self.simulation.params))
        # Last: its step service runs a thread, which a start refused above must not leave.
        self.standard = SimStandard(self, self._schedule.ready, self._watch.step, self._advance)
        self.get_logger().info(f'zipline_sim: {describe(self.simulation)}')

    def _subscribe_riders(self) -> None:
        """Make the publishers, the lockstep, a brake intake per trolley (fixed for life)."""
        self.riders = n = rider_count(self.simulation.sim)
        self._out = Outputs(self, lambda info: self.lockstep.reader_matched(info), riders=n)
        self.lockstep = lockstep.Lockstep(self, self._out.state, self._resend_state,
                                          self._keep_waiting, commands=command_topics(n))
        self.brake_callbacks, self._command_subs = subscribe_trolleys(
            self, self.simulation, lambda: self._recordings.current, self.lockstep, n)
        self.brake_callback, self._command_sub = self.brake_callbacks[0], self._command_subs[0]

    def _topic_names(self) -> dict[str, str]:
        """Each topic as the code names it -> the name it is published on (ns, remaps)."""
        commands = zip(self.brake_callbacks, self._command_subs, strict=True)
        return {**self._out.topic_names(), **{c.topic: s.topic_name for c, s in commands}}

    def _new_emitter(self, recording) -> StepEmitter:
        return StepEmitter(self.simulation, recording, tf=self._out.tf is not None, faults=True)

    # --- parameters and inputs ----------------------------------------------------------
    def validate_parameters_callback(self, changes):
        """Refuse a batch that breaks a range or a joint rule; say why."""
        candidate, reason = ros_params.validate(self.simulation.pending, changes)
        self._accepted = candidate  # rclpy calls the post-set callback next, with this batch
        return ros_params.result(candidate is not None, reason)

    def apply_parameters_callback(self, changes) -> None:
        """Apply an accepted batch: live values now, the rest on the next ~/reset."""
        candidate, self._accepted = self._accepted, None
        deferred = self.simulation.accept(candidate)
        self._schedule.reanchor()
        rec = self._recordings.current
        if rec is not None:
            rec.parameters(stamp_ns(self.simulation.t), self.get_fully_qualified_name(),
                           [c for c in changes if c.name in SPEC_BY_NAME])
        if deferred:
            self.get_logger().info(f'{", ".join(deferred)}: will apply on ~/reset')

    # --- services -----------------------------------------------------------------------
    def reset_callback(self, request, response):
        """Re-solve the initial state with the current parameters and restart time."""
        response.success, response.message = self.restart()
        return response

    def restart(self, start=None) -> tuple[bool, str]:
        """Restart at t = 0 by ``start()`` (default: Run.reset); also the standard's reset."""
        try:
            (start or self.simulation.reset)()
        except (InitialConditionError, ParameterError) as exc:
            return False, f'reset refused: {exc}'
        self.standard.restarted()
        self._recordings.close()
        ok, message = True, (f'reset: t = 0, initial tension '
                             f'{self.simulation.sim.initial_tension:.1f} N')
        try:
            recording = self._recordings.start(self.simulation.params)
        except ParameterError as exc:
            # The run goes on unrecorded rather than the node dying in a service callback.
            self.get_logger().error(f'reset: recording not started: {exc}')
            ok, message = False, f'reset done, but the recording could not start: {exc}'
            recording = None
        self.emitter = self._new_emitter(recording)
        self._pacer.restart()
        self._schedule.reanchor()
        self.diagnostics.restart()
        self.lockstep.restart()
        self._publish_state()
        return ok, message

    def pause_callback(self, request, response):
        self.set_paused(bool(request.data))
        response.success, response.message = True, 'paused' if self.paused else 'running'
        return response

    def set_paused(self, paused: bool) -> None:  # ~/pause, the standard's SetSimulationState
        self.paused = paused
        self._schedule.reanchor()
        self.standard.paused(paused)

    def step_callback(self, request, response):
        if not self.paused:
            response.success, response.message = False, 'not paused: call ~/pause first'
            return response
        self._advance()
        response.success = self.simulation.stop_reason != FAILED
        response.message = f't = {self.simulation.t:.6f} s'
        return response

    # --- the loop -----------------------------------------------------------------------
    @property
    def done(self) -> bool:
        """The run has ended (:attr:`Run.ended`) or a stop was requested."""
        return self._stop_requested or self.simulation.ended

    def request_stop(self) -> None:
        """End the loop after the step in progress (signal handlers and tests call this)."""
        self._stop_requested = True

    def _interrupted(self) -> bool:  # paused, unless steps are asked for (the standard's)
        return self._watch.check() or self.paused and not self.standard.pending or self.done

    def _keep_waiting(self) -> bool:
        return not self._interrupted() and self.simulation.params['sim.time_mode'] == 'lockstep'

    def run(self, executor) -> int:
        """Step until a stop rule holds or :meth:`request_stop`; return the exit code."""
        # Everything alive now out of the collector's sight: a full pass makes a step late.
        gc.collect()
        gc.freeze()
        sim = self.simulation
        if sim.params['sim.time_mode'] == 'lockstep':
            self.lockstep.wait_for_partner(executor, sim.params['sim.lockstep_timeout'])
        self._pacer.restart()  # after any wait for a controller
        self._publish_state()  # state 0: in lockstep, the first one the controller answers
        while not self.done and not self._watch.down:
            if self.paused and sim.stop_reason != FAILED and self.standard.pending:
                self.standard.take_step(executor)  # StepSimulation, SimulateSteps
            elif self.paused or sim.stop_reason == FAILED:
                serve(executor, 0.05)  # raises ExternalShutdownException once shut down
            elif self._schedule.ready(executor):
                self._watch.step(self._advance)
        self.standard.ended(executor, sim.stop_reason, self._watch.down)
        self.diagnostics.publish_final(self.summary())
        return self.exit_code

    def _advance(self) -> None:
        """One step of 1/rate s under the current command, then publish."""
        try:
            self.simulation.step()
        except IntegrationError as exc:
            self._fail(str(exc))
            return
        self._publish_state()

    def _fail(self, reason: str) -> None:
        self.simulation.fail(reason)
        self.get_logger().error(reason)
        self.diagnostics.publish(ERROR, reason)
        if self.simulation.params['sim.duration'] > 0.0:
            self.exit_code = EXIT_FAILED
        else:
            self.get_logger().error('paused after the failure; call ~/reset to recover')

    def _publish_state(self) -> None:
        """Encode (and record) the state and publish the same bytes, the motion first."""
        self.lockstep.before_publish()
        self._step = self.emitter.emit(self.simulation, first=self._out.send_first)
        self._out.send(self._step, start=self._step.handed_on)
        self.diagnostics.stepped()

    def _resend_state(self) -> None:
        """Publish the pending state again, the same bytes (lockstep; not recorded twice)."""
        self._out.send(self._step)

    # --- reporting ----------------------------------------------------------------------
    def _idle(self) -> bool:  # no simulated time passes: /diagnostics goes on by wall time
        return self.paused or self.simulation.stop_reason == FAILED

    @property
    def lateness(self) -> list[float]:
        """Lateness of every paced step of this run (realtime, accelerated), s."""
        return list(self._pacer.lateness)

    def lateness_percentiles(self) -> tuple[float, float]:
        return self._pacer.percentiles()  # median and 99th percentile, s

    def summary(self) -> dict:
        s = self.simulation.summary()
        s['wall_time_s'] = self._pacer.wall_time()  # since the start (or reset) of this run
        s['time_mode'] = self.simulation.params['sim.time_mode']
        s['lockstep_timeouts'] = self.lockstep.timeouts
        s['step_lateness_p50_s'], s['step_lateness_p99_s'] = self._pacer.percentiles()
        return s

    def log_summary(self) -> None:
        s = self.summary()
        self.get_logger().info(summary_text.line(s))
        for i, one in enumerate(s.get('riders') or [s]):  # a trolley left the line: say so
            if warning := passed_support_warning(one):
                self.get_logger().warning(f'rider {i}: {warning}' if 'riders' in s else warning)

    def close(self) -> None:
        """Finish the recording (summary, indexes); safe to call twice."""
        self._recordings.close()
        self.standard.close()


def main(args=None) -> int:
    argv = sys.argv if args is None else args
    if usage.wants_help(argv):
        return usage.print_usage('zipline_sim', 'The zipline simulator node: realtime, '
                                 'accelerated, max or lockstep time.', SPECS, 'README.md, '
                                 '"The zipline_sim node" and "Parameters"',
                                 '-p sim.time_mode:=lockstep')
    node = None
    code = EXIT_OK
    signals = StopSignals(on_stop=lambda: node is not None and node.request_stop())
    try:
        ros_params.check_params_files(argv)  # rclpy would answer a bad file with a traceback
        ros_params.init(argv, signal_handler_options=SignalHandlerOptions.NO)
        node = ros_params.create(ZiplineSim)
        if signals.received:
            node.request_stop()
        executor = make_executor(kind=node.simulation.params['sim.executor'])
        executor.add_node(node)
        code = node.run(executor)
    except (ParameterError, InitialConditionError) as exc:
        rclpy.logging.get_logger(NODE_NAME).error(str(exc))
        code = EXIT_BAD_INPUT
    except ExternalShutdownException:
        pass
    finally:
        if node is not None:
            node.log_summary()  # while the context is still valid
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()
        signals.ignore()  # everything is written: a late second Ctrl-C changes nothing
    return code


if __name__ == '__main__':
    sys.exit(main())
