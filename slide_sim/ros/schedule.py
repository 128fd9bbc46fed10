"""When the simulator's next step is due, in each time mode (``sim.time_mode``).

* ``realtime``: one step of ``1/sim.rate`` simulated seconds per ``1/sim.rate`` wall seconds,
  against deadlines ``anchor + k/rate`` from :class:`slide_sim.core.pacing.Pacer`, so jitter
  never accumulates into drift; a step already due (the run fell behind) still first takes
  what is ready (for at most ``serve.SERVE_BUDGET``), so a controller stays in the loop while
  the run catches up and a flood on ``brake/command`` does not hold the step;
* ``accelerated``: the same at ``sim.time_scale`` times real time;
* ``max``: at once; the executor is served every ``SERVE_PERIOD`` of wall time, not every
  step, because one ``spin_once`` costs about 50 steps;
* ``lockstep``: when the controller has answered the state (:mod:`slide_sim.ros.lockstep`).

Between steps the executor is served here, in the thread of the run loop, so no callback
ever races the integrator.
"""

import time
from typing import Callable

from slide_sim.ros import lockstep
from slide_sim.ros.serve import serve

SERVE_PERIOD = 0.005  # s of wall time between executor services in max mode


def describe(run) -> str:
    """Say how ``run`` is paced: ``lockstep at 100 Hz for 60 s; initial tension ...``."""
    p = run.params
    mode = p['sim.time_mode']
    return (f'{mode} at {p["sim.rate"]:g} Hz'
            + (f' x{p["sim.time_scale"]:g}' if mode == 'accelerated' else '')
            + (f' for {p["sim.duration"]:g} s' if p['sim.duration'] > 0 else ' until shutdown')
            + f'; initial tension {run.sim.initial_tension:.1f} N')


class Schedule:
    """Serves the executor until the next step of ``run`` is due.

    ``interrupted()`` is True once the wait must end without a step (a pause, a stop, the
    context gone); ``fail(reason)`` ends the run (the lockstep controller left).
    """

    def __init__(self, run, pacer, steps: lockstep.Lockstep, logger,
                 interrupted: Callable[[], bool], fail: Callable[[str], None]):
        self._run = run
        self._pacer = pacer
        self._lockstep = steps
        self._logger = logger
        self._interrupted = interrupted
        self._fail = fail
        self._reanchor = True
        self._next_serve = 0.0

    def reanchor(self) -> None:
        """Count the realtime deadlines from now on (after a pause, a change of rate)."""
        self._reanchor = True

    def ready(self, executor) -> bool:
        """Serve ``executor`` until the next step is due; False if it must not be taken."""
        mode = self._run.params['sim.time_mode']
        if mode == 'max':
            now = time.perf_counter()
            if now >= self._next_serve:
                serve(executor, 0.0)
                self._next_serve = now + SERVE_PERIOD
                return not self._interrupted()
            return True
        if mode == 'lockstep':
            return self._await_command(executor)
        return self._await_deadline(executor)

    def _await_deadline(self, executor) -> bool:
        pacer, run = self._pacer, self._run
        if self._reanchor:
            pacer.reanchor()
            self._reanchor = False
        p = run.params
        scale = p['sim.time_scale'] if p['sim.time_mode'] == 'accelerated' else 1.0
        deadline = pacer.deadline(run.k, run.dt / scale)
        if deadline <= time.perf_counter():
            # Behind schedule: the step is due now, but what is ready is still taken first (a
            # controller's command, a service call). Without this a run that fell behind took
            # no command and answered no service until it caught up or re-anchored. serve()
            # bounds it (SERVE_BUDGET), so a flood of commands cannot hold the step instead.
            serve(executor, 0.0)
            if self._reanchor or self._interrupted():
                return False
        while (remaining := deadline - time.perf_counter()) > 0.0:
            serve(executor, remaining)
            if self._reanchor or self._interrupted():
                return False
        late = pacer.stepped(deadline)
        if late > pacer.reanchor_late:
            self._logger.warning(f'{late:.3f} s behind schedule: re-anchoring',
                                 throttle_duration_sec=5.0)
        return True

    def _await_command(self, executor) -> bool:
        run = self._run
        timeout = run.params['sim.lockstep_timeout']
        ended = self._lockstep.await_command(executor, timeout)
        if ended == lockstep.GONE:
            self._fail(f'lockstep: the controller that was answering brake/command is gone '
                       f'(no publisher for {timeout:g} s at t = {run.t:.3f} s); ending the run')
            return False
        if ended == lockstep.TIMEOUT:
            command = run.command()  # several trolleys: one each
            held = (f'{command:g} N' if not isinstance(command, tuple) else
                    ', '.join(f'{c:g}' for c in command) + ' N (one per trolley)')
            self._logger.warning(
                f'lockstep: no brake/command within {timeout:g} s at t = {run.t:.3f} s; '
                f'stepping with {held} ({self._lockstep.timeouts} timeouts so '
                'far)', throttle_duration_sec=5.0)
        return ended != lockstep.INTERRUPTED
