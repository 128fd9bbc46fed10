"""The ``zipline_sim`` node: steps the physics core in simulated time and publishes its state.

Time modes (``sim.time_mode``):

* ``realtime``: one step of ``1/sim.rate`` simulated seconds per ``1/sim.rate`` wall seconds,
  scheduled against the wall clock (deadline k = anchor + k * period), so timer jitter does not
  accumulate into drift;
* ``accelerated``: the same at ``sim.time_scale`` times real time;
* ``max``: as fast as the machine allows; the executor is served every ``SERVE_PERIOD`` of wall
  time, not every step, because one ``spin_once`` costs about 50 steps;
* ``lockstep``: publish the state of step k, wait for one ``brake/command`` (or
  ``sim.lockstep_timeout`` wall seconds, with a warning), apply it over [t_k, t_k + dt], repeat.

The loop runs in the thread that calls :meth:`ZiplineSim.run` and serves the executor itself
between steps: while it waits for a deadline (``spin_once(timeout)``), periodically in ``max``,
and while it waits for the command in ``lockstep``.  So callbacks never race the integrator.
"""

from collections import deque
import gc
import os
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import numpy as np
import rclpy
from rclpy.executors import (
    ExternalShutdownException,
    SingleThreadedExecutor,
)
from rclpy.node import Node
from std_msgs.msg import Float64
from std_srvs.srv import SetBool, Trigger

from slide_sim.core.brake_input import BrakeInput
from slide_sim.core.initial_conditions import InitialConditionError
from slide_sim.core.params import (
    LIVE_NAMES,
    NODE_NAME,
    SPEC_BY_NAME,
    SPECS,
    ParameterError,
    Params,
    in_force,
)
from slide_sim.core.simulator import IntegrationError, Simulator
from slide_sim.recording.recorder import RecordingError
from slide_sim.recording.run_recording import RunRecording
from slide_sim.ros import messages as topics
from slide_sim.ros import qos, ros_params
from slide_sim.ros.messages import CableMarkers, StateMessages
from slide_sim.ros.serve import serve

SERVE_PERIOD = 0.005     # s of wall time between executor services in max mode
LOCKSTEP_POLL = 0.05     # s; the lockstep wait checks its timeout this often
CONNECT_SETTLE = 0.3     # s of wall time for a lockstep controller's endpoints to match
REANCHOR_LATE = 0.5      # s behind schedule after which realtime re-anchors instead of bursting
DIAGNOSTICS_PERIOD = 1.0
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


class ZiplineSim(Node):
    """Zipline simulator node; see the module docstring and the README for the interface."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        values = ros_params.declare_all(self, SPECS)
        self._params = Params(values)          # raises ParameterError with the reason
        self._pending = self._params           # what the next ~/reset will use
        self._accepted = None                  # the batch the on-set callback just validated
        self._sim = Simulator(self._params)    # raises InitialConditionError
        self.exit_code = EXIT_OK
        self.done = False
        self._paused = False
        self._failed = False
        self._k = 0
        self._brake = BrakeInput()
        self._command_fresh = False            # lockstep: a command arrived since the publish
        self._lockstep_timeouts = 0
        self._recording = None
        self._run_index = 0
        self._lateness = deque(maxlen=100_000)  # realtime/accelerated step lateness, s
        self._reanchor = True
        self._wall_start = time.perf_counter()
        self._rtf_mark = (self._wall_start, 0.0)
        self._rtf = 0.0
        self._apply_run_settings()

        state, command = qos.state_qos(), qos.command_qos()
        self._state = StateMessages(self._params['frame_id'])
        self._state_pubs = [self.create_publisher(kind, name, qos.clock_qos() if
                                                  name == topics.CLOCK else state)
                            for name, kind in topics.STATE_TOPICS]
        self._state_msgs = [msg for _, msg in self._state.items]
        self._markers = CableMarkers(self._params['frame_id'], self._sim.packed)
        self._marker_pub = self.create_publisher(type(self._markers.array), topics.MARKERS,
                                                 qos.latched_qos())
        self._diag_pub = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, 10)
        self.create_subscription(Float64, topics.BRAKE_COMMAND, self.brake_callback, command)
        self.create_service(Trigger, '~/reset', self.reset_callback)
        self.create_service(SetBool, '~/pause', self.pause_callback)
        self.create_service(Trigger, '~/step', self.step_callback)
        self.add_on_set_parameters_callback(self.validate_parameters_callback)
        self.add_post_set_parameters_callback(self.apply_parameters_callback)
        self.create_timer(DIAGNOSTICS_PERIOD, self.diagnostics_callback)
        self._start_recording()
        self.get_logger().info(
            f'zipline_sim: {self._mode} at {self._rate:g} Hz'
            + (f' x{self._scale:g}' if self._mode == 'accelerated' else '')
            + (f' for {self._duration:g} s' if self._duration > 0 else ' until shutdown')
            + f'; initial tension {self._sim.initial_tension:.1f} N')

    # --- parameters -------------------------------------------------------------------
    def _apply_run_settings(self) -> None:
        p = self._params
        self._rate = p['sim.rate']
        self._dt = 1.0 / self._rate
        self._mode = p['sim.time_mode']
        self._scale = p['sim.time_scale'] if self._mode == 'accelerated' else 1.0
        self._duration = p['sim.duration']
        self._marker_every = max(1, int(round(self._rate / topics.MARKER_RATE)))
        self._reanchor = True

    def validate_parameters_callback(self, changes):
        """Refuse a batch that breaks a range or a joint rule; say why."""
        candidate, reason = ros_params.validate(self._pending, changes)
        self._accepted = candidate  # rclpy calls the post-set callback next, with this batch
        return ros_params.result(candidate is not None, reason)

    def apply_parameters_callback(self, changes) -> None:
        """Apply an accepted batch: live values now, the rest on the next ~/reset."""
        candidate, self._accepted = self._accepted, None
        self._pending = candidate
        self._params = in_force(self._params, candidate)
        self._sim.update(candidate)
        self._apply_run_settings()
        if self._recording is not None:
            self._recording.parameters(topics.stamp_ns(self._sim.t),
                                       self.get_fully_qualified_name(), changes)
        deferred = [c.name for c in changes if c.name in SPEC_BY_NAME and c.name not in LIVE_NAMES]
        if deferred:
            self.get_logger().info(f'{", ".join(deferred)}: will apply on ~/reset')

    # --- inputs -------------------------------------------------------------------------
    def brake_callback(self, msg: Float64) -> None:
        """Take a brake force (N); refuse NaN, infinities and negatives."""
        value = msg.data
        if self._recording is not None:
            # Stamped with the start of the step it applies to: the current state's time.
            self._recording.write(self._recording.command_channel,
                                  topics.stamp_ns(self._sim.t), msg)
        if not self._brake.offer(value, self._sim.t):
            self.get_logger().warning(
                f'brake/command {value!r} N refused: allowed is a finite force >= 0 N '
                f'(above brake.max_force = {self._params["brake.max_force"]:g} N it is clamped)',
                throttle_duration_sec=1.0)
            return
        self._command_fresh = True

    def _effective_command(self) -> float:
        return self._brake.effective(self._sim.t, self._params)

    def reset_callback(self, request, response):
        """Re-solve the initial state with the current parameters and restart time."""
        pending = self._pending
        try:
            self._sim.reset(pending)
        except (InitialConditionError, ParameterError) as exc:
            response.success, response.message = False, f'reset refused: {exc}'
            return response
        self._params = pending
        self._apply_run_settings()
        self._markers = CableMarkers(self._params['frame_id'], self._sim.packed)
        self._k = 0
        self._brake = BrakeInput()
        self._failed = False
        self.done = False
        self._command_fresh = False
        self._close_recording()
        self._start_recording()
        self._publish_state()
        response.success = True
        response.message = f'reset: t = 0, initial tension {self._sim.initial_tension:.1f} N'
        return response

    def pause_callback(self, request, response):
        self._paused = bool(request.data)
        self._reanchor = True
        response.success = True
        response.message = 'paused' if self._paused else 'running'
        return response

    def step_callback(self, request, response):
        if not self._paused:
            response.success, response.message = False, 'not paused: call ~/pause first'
            return response
        self._advance()
        response.success = not self._failed
        response.message = f't = {self._sim.t:.6f} s'
        return response

    # --- the loop -----------------------------------------------------------------------
    def run(self, executor) -> int:
        """Step until the duration, the arrival (if asked) or shutdown; return the exit code."""
        context = self.context
        # Move everything alive now (modules, numba, rclpy) out of the collector's sight: a
        # full collection over it took 40 ms and made realtime steps that late.
        gc.collect()
        gc.freeze()
        next_serve = time.perf_counter()
        if self._mode == 'lockstep':
            self._wait_for_controller(executor)
        self.loop_started = time.perf_counter()  # after any wait for a controller
        self._command_fresh = False
        self._publish_state()  # state 0: in lockstep, the first one the controller answers
        while not self.done and context.ok():
            if self._paused or self._failed:
                self._serve(executor, 0.05)
                continue
            mode = self._mode
            if mode == 'max':
                now = time.perf_counter()
                if now >= next_serve:
                    self._serve(executor, 0.0)
                    next_serve = now + SERVE_PERIOD
                    if self._paused or not context.ok():
                        continue
                self._advance()
            elif mode == 'lockstep':
                if self._await_command(executor):
                    self._advance()
            else:
                if self._await_deadline(executor):
                    self._advance()
        return self.exit_code

    def _await_deadline(self, executor) -> bool:
        """Serve the executor until the next step is due; False if something changed."""
        if self._reanchor:
            self._anchor = (time.perf_counter(), self._k)
            self._reanchor = False
        period = self._dt / self._scale
        wall0, k0 = self._anchor
        deadline = wall0 + (self._k - k0 + 1) * period
        while True:
            remaining = deadline - time.perf_counter()
            if remaining <= 0.0:
                break
            self._serve(executor, remaining)
            if self._reanchor or self._paused or self.done or not self.context.ok():
                return False
        late = time.perf_counter() - deadline
        if late > REANCHOR_LATE:
            self.get_logger().warning(f'{late:.3f} s behind schedule: re-anchoring',
                                      throttle_duration_sec=5.0)
            self._reanchor = True
        self._lateness.append(late)
        return True

    def _wait_for_controller(self, executor) -> None:
        """In lockstep, give a controller up to sim.lockstep_timeout to connect before step 0.

        Connected means a publisher on brake/command and a subscriber on a state topic; then
        CONNECT_SETTLE more wall seconds let the controller's other subscriptions match too,
        since DDS discovers a participant's endpoints one by one and a controller that
        misses the first half of state 0 (say its pose) could not answer it.
        """
        deadline = time.perf_counter() + self._params['sim.lockstep_timeout']
        while time.perf_counter() < deadline and self.context.ok():
            if (self.count_publishers(topics.BRAKE_COMMAND) > 0
                    and any(p.get_subscription_count() > 0 for p in self._state_pubs[1:])):
                settle = time.perf_counter() + CONNECT_SETTLE
                while time.perf_counter() < settle and self.context.ok():
                    self._serve(executor, 0.01)
                return
            self._serve(executor, 0.01)

    def _await_command(self, executor) -> bool:
        """Serve the executor until a command arrives or the lockstep timeout passes."""
        deadline = time.perf_counter() + self._params['sim.lockstep_timeout']
        while not self._command_fresh:
            remaining = deadline - time.perf_counter()
            if remaining <= 0.0:
                self._lockstep_timeouts += 1
                self.get_logger().warning(
                    f'lockstep: no brake/command within {self._params["sim.lockstep_timeout"]:g}'
                    f' s at t = {self._sim.t:.3f} s; stepping with {self._effective_command():g}'
                    ' N', throttle_duration_sec=5.0)
                break
            # A constant timeout keeps the executor's ready set between calls, so it serves
            # every ready entity in turn without an extra wait per step (see serve).
            executor.spin_once(timeout_sec=LOCKSTEP_POLL)
            if self._paused or self.done or not self.context.ok() or self._mode != 'lockstep':
                return False
        return True

    def _serve(self, executor, timeout: float) -> None:
        serve(executor, timeout)

    def _advance(self) -> None:
        """One step of 1/rate s under the current command, then publish."""
        sim = self._sim
        command = self._effective_command()
        self._command_fresh = False
        try:
            sim.step((self._k + 1) * self._dt - sim.t, command)
        except IntegrationError as exc:
            self._fail(str(exc))
            return
        self._k += 1
        self._publish_state()
        stop_at = self._params['sim.stop_at_position']
        if ((self._duration > 0.0 and sim.t >= self._duration - 0.5 * self._dt)
                or (self._params['sim.stop_on_arrival'] and sim.arrived)
                or (stop_at > 0.0 and sim.y[0] >= stop_at)):
            self.done = True

    def _fail(self, reason: str) -> None:
        self._failed = True
        self.get_logger().error(reason)
        self._publish_diagnostics(DiagnosticStatus.ERROR, reason)
        if self._duration > 0.0:
            self.exit_code = EXIT_FAILED
            self.done = True
        else:
            self.get_logger().error('paused after the failure; call ~/reset to recover')

    def _publish_state(self) -> None:
        ns = self._state.fill(self._sim)
        markers = (self._markers.fill(self._state) if self._k % self._marker_every == 0
                   else None)
        rec = self._recording
        if rec is None:
            for pub, msg in zip(self._state_pubs, self._state_msgs, strict=True):
                pub.publish(msg)
        else:
            # Serialise once: the same bytes go to DDS and to the file.
            datas, markers = rec.step(ns, self._sim.t, self._state_msgs, markers)
            for pub, data in zip(self._state_pubs, datas, strict=True):
                pub.publish(data)
        if markers is not None:
            self._marker_pub.publish(markers)

    # --- recording ----------------------------------------------------------------------
    def _start_recording(self) -> None:
        if not self._params['record.enabled']:
            return
        self._run_index += 1
        path = self._params['record.path']
        if path and self._run_index > 1:
            stem, ext = os.path.splitext(path)
            path = f'{stem}-run{self._run_index}{ext or ".mcap"}'
        try:
            self._recording = RunRecording(self._params, self._mode, 'zipline_sim', path or None,
                                           on_error=self._recording_failed)
        except RecordingError as exc:
            raise ParameterError('record.path', path, str(exc)) from None
        self.get_logger().info(f'recording to {self._recording.path}')

    def _recording_failed(self, reason: str) -> None:
        self.get_logger().error(reason)
        self._publish_diagnostics(DiagnosticStatus.ERROR, 'recording failed: ' + reason)

    def _close_recording(self) -> None:
        rec, self._recording = self._recording, None
        if rec is None:
            return
        if rec.close():
            self.get_logger().info(f'recorded {rec.recorder.messages} messages to {rec.path}')
        else:
            self.get_logger().error(f'recording incomplete: {rec.error}')

    # --- reporting ----------------------------------------------------------------------
    def diagnostics_callback(self) -> None:
        now = time.perf_counter()
        wall0, t0 = self._rtf_mark
        if now > wall0:
            self._rtf = (self._sim.t - t0) / (now - wall0)
        self._rtf_mark = (now, self._sim.t)
        level, message = DiagnosticStatus.OK, 'running'
        if self._failed:
            level, message = DiagnosticStatus.ERROR, 'integration failed; call ~/reset'
        elif self._sim.tension == 0.0:
            level, message = DiagnosticStatus.WARN, 'cable slack'
        elif self._lockstep_timeouts:
            level, message = DiagnosticStatus.WARN, 'lockstep timeouts'
        self._publish_diagnostics(level, message)

    def _publish_diagnostics(self, level, message: str) -> None:
        s = self._sim.summary()
        late = self.lateness_percentiles()
        values = {
            'sim_time_s': f'{self._sim.t:.3f}',
            'time_mode': self._mode,
            'real_time_factor': f'{self._rtf:.2f}',
            'energy_drift_rel': f'{s["energy_drift_rel"]:.3e}',
            'cable_slack': str(self._sim.tension == 0.0),
            'arrived': str(self._sim.arrived),
            'tension_n': f'{self._sim.tension:.1f}',
            'brake_force_n': f'{self._sim.brake_force:.1f}',
            'lockstep_timeouts': str(self._lockstep_timeouts),
            'rejected_commands': str(self._brake.rejected),
            'recording': (self._recording.error or self._recording.path)
            if self._recording is not None else 'off',
            'step_lateness_p50_ms': f'{late[0] * 1e3:.3f}',
            'step_lateness_p99_ms': f'{late[1] * 1e3:.3f}',
        }
        status = DiagnosticStatus(level=level, name=f'{self.get_name()}: simulation',
                                  message=message, hardware_id=self.get_fully_qualified_name(),
                                  values=[KeyValue(key=k, value=v) for k, v in values.items()])
        array = DiagnosticArray(status=[status])
        array.header.stamp = self._state.trolley_pose.header.stamp
        rec = self._recording
        if rec is not None and rec.error is None:
            ns = topics.stamp_ns(self._sim.t)
            self._diag_pub.publish(rec.write(rec.diagnostics_channel, ns, array))
        else:
            self._diag_pub.publish(array)

    def lateness_percentiles(self) -> tuple[float, float]:
        """Median and 99th percentile of step lateness in realtime/accelerated mode, s."""
        if not self._lateness:
            return (0.0, 0.0)
        values = np.fromiter(self._lateness, float)
        return float(np.percentile(values, 50)), float(np.percentile(values, 99))

    def summary(self) -> dict:
        s = self._sim.summary()
        s['wall_time_s'] = time.perf_counter() - self._wall_start
        s['time_mode'] = self._mode
        s['lockstep_timeouts'] = self._lockstep_timeouts
        s['step_lateness_p50_s'], s['step_lateness_p99_s'] = self.lateness_percentiles()
        return s

    def close(self) -> None:
        """Finish the recording (summary and indexes); safe to call twice."""
        self._close_recording()

    def log_summary(self) -> None:
        s = self.summary()
        arrival = ('never' if s['arrival_time_s'] is None else
                   f'{s["arrival_time_s"]:.3f} s at {s["arrival_speed_kmh"]:.2f} km/h')
        theta = max(abs(s['theta_min_rad']), abs(s['theta_max_rad']))
        self.get_logger().info(
            f'summary: t = {s["sim_time_s"]:.3f} s in {s["wall_time_s"]:.3f} s wall; arrival '
            f'{arrival}; max speed {s["max_speed_kmh"]:.2f} km/h; max tension '
            f'{s["max_tension_n"]:.1f} N; max |theta| {theta:.3f} rad; max deceleration '
            f'{s["max_decel_g"]:.3f} g')


def main(args=None) -> int:
    rclpy.init(args=args)
    node = None
    code = EXIT_OK
    try:
        node = ZiplineSim()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        code = node.run(executor)
    except (ParameterError, InitialConditionError) as exc:
        rclpy.logging.get_logger(NODE_NAME).error(str(exc))
        code = EXIT_BAD_INPUT
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.log_summary()
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
