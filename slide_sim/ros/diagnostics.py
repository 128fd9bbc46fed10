"""The simulator's ``/diagnostics``: its status while it runs and its final status.

Published every second of simulated time, every wall second while no simulated time passes
(paused, failed), and once at the end of a run with the stop reason and the summary's
one-line figures (:mod:`slide_sim.summary_text`, in full precision), lockstep timeouts
included, and the criteria's verdict: a run that ended well but failed a criterion ends with
a WARN that names them. Every status is recorded too, with the bytes published.
"""

from typing import Callable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from slide_sim import summary_text
from slide_sim.core.run import FAILED
from slide_sim.core.units import stamp_ns
from slide_sim.recording import cdr

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
PERIOD = 1.0       # s of simulated time between two statuses (every time mode)
IDLE_PERIOD = 1.0  # s of wall time between two statuses while no simulated time passes


class Diagnostics:
    """Builds and publishes the status of one node's run.

    ``run`` (the core's Run), ``pacer`` and ``lockstep`` live as long as the node;
    ``recording()`` returns the run's current RunRecording (None when not recording);
    while ``idle()`` holds (no simulated time passes) a wall-clock timer publishes.
    """

    def __init__(self, node, publisher, run, pacer, lockstep,
                 recording: Callable[[], object], idle: Callable[[], bool]):
        self._node = node
        self._pub = publisher
        self._run = run
        self._pacer = pacer
        self._lockstep = lockstep
        self._recording = recording
        self._idle = idle
        self._next = 0.0
        node.create_timer(IDLE_PERIOD, self.idle_callback)

    def restart(self) -> None:
        """Start a new run: the next state published gets a status."""
        self._next = 0.0

    def stepped(self) -> None:
        """Publish the status if a period of simulated time has passed (after each state)."""
        t = self._run.t
        if t >= self._next:
            self._next = t + PERIOD
            self.publish_status()

    def idle_callback(self) -> None:
        if self._idle():
            self.publish_status()

    def status(self) -> tuple[int, str]:
        """Return the level and message of the run as it is now."""
        run, rec = self._run, self._recording()
        if run.stop_reason == FAILED:
            return ERROR, f'run failed: {run.failure}'
        if rec is not None and rec.error:
            return ERROR, 'recording failed'
        if run.sim.tension == 0.0:
            return WARN, 'cable slack'
        if self._lockstep.timeouts:
            return WARN, 'lockstep timeouts'
        return OK, 'running'

    def publish_status(self) -> None:
        self.publish(*self.status())

    def publish_final(self, summary: dict) -> None:
        """Publish the status of a run that ended, with its summary figures."""
        if not self._node.context.ok():  # shut down from outside: nothing can be published
            return
        level, message = self.status()
        ended = f'run ended: {summary.get("stop_reason") or "stopped"}'
        failed = summary.get('criteria_failed') or []
        if message == 'running':
            message = ended
            # The verdict of the line's criteria (core/criteria.py): the run itself was fine,
            # but a failed criterion (the trolley left the line, a rider limit) is a WARN.
            if failed:
                level = WARN
                message += '; criteria failed: ' + ', '.join(failed)
        else:
            message = f'{ended} ({message})'
        passed = summary.get('passed_support') or {}
        self.publish(level, message, {'stop_reason': str(summary.get('stop_reason')),
                                      **summary_text.values(summary),
                                      'passed_support': str(passed.get('support')),
                                      'criteria_failed': ', '.join(failed)})

    def publish(self, level, message: str, extra: dict | None = None) -> None:
        run = self._run
        s = run.sim
        rec = self._recording()
        p50, p99 = self._pacer.percentiles()
        values = {
            'sim_time_s': f'{run.t:.3f}',
            'time_mode': run.params['sim.time_mode'],
            'real_time_factor': f'{self._pacer.real_time_factor(run.t):.2f}',
            'energy_drift_rel': f'{s.energy_drift()[0]:.3e}',
            'cable_slack': str(s.tension == 0.0),
            'arrived': str(s.arrived),
            'tension_n': f'{s.tension:.1f}',
            'brake_force_n': f'{s.brake_force:.1f}',
            'lockstep_timeouts': str(self._lockstep.timeouts),
            'lockstep_resent_states': str(self._lockstep.resent),
            # Several trolleys: every trolley's refused commands (RidersRun.brakes).
            'rejected_commands': str(sum(b.rejected for b in getattr(run, 'brakes',
                                                                     (run.brake,)))),
            'recording': (rec.error or rec.path) if rec is not None else 'off',
            'step_lateness_p50_ms': f'{p50 * 1e3:.3f}',
            'step_lateness_p99_ms': f'{p99 * 1e3:.3f}',
            **(extra or {}),
        }
        node = self._node
        status = DiagnosticStatus(level=level, name=f'{node.get_name()}: simulation',
                                  message=message, hardware_id=node.get_fully_qualified_name(),
                                  values=[KeyValue(key=k, value=v) for k, v in values.items()])
        array = DiagnosticArray(status=[status])
        ns = stamp_ns(run.t)
        array.header.stamp.sec, array.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        if rec is not None and rec.error is None:
            self._pub.publish(rec.write(rec.diagnostics_channel, ns, array))
        else:
            self._pub.publish(cdr.encode(array))
