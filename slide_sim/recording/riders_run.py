"""The run of a line of several riders: :class:`slide_sim.core.run.Run` with a brake per trolley.

Until the core's Run takes one command per trolley (the request in RIDERS_API.md), this is
the node's and the headless recorder's run for ``dispatch.count`` > 1; one rider runs the
core's Run itself. Each trolley has its own :class:`BrakeInput` (validated, counted, latest
wins, its own ``brake.command_timeout``); ``command()`` is every trolley's held command, which
the core's FleetSimulator takes as a sequence. The command faults (``faults.command_*``)
act on rider 0's trolley only. A recorded command for trolley i is replayed as the event
payload ``(i, value)``.
"""

from slide_sim.core.brake_input import BrakeInput
from slide_sim.core.params import Params
from slide_sim.core.run import Run


def make_run(params: Params, controller=None) -> Run:
    """Return the run of ``params``: the core's Run for one rider, a :class:`RidersRun` else."""
    if params.get('dispatch.count', 1) > 1:
        return RidersRun(params, controller)
    return Run(params, controller)


class RidersRun(Run):
    """A :class:`Run` whose trolleys each take their own brake command (module docstring)."""

    def _start(self, params: Params) -> None:
        super()._start(params)
        self.brakes = [self.brake] + [BrakeInput() for _ in range(1, params['dispatch.count'])]

    def offer_command(self, value, rider: int = 0) -> bool:
        """Take trolley ``rider``'s brake command now; False (and counted) if refused.

        ``value`` may be a recorded event's payload ``(rider, value)``.
        """
        if isinstance(value, tuple):
            rider, value = value
        if rider == 0:
            return super().offer_command(value)
        return self.brakes[rider].offer(value, self.sim.t)

    def command(self) -> tuple[float, ...]:
        """Return every trolley's command to hold over the next step."""
        t, p = self.sim.t, self._params
        return tuple(b.effective(t, p) for b in self.brakes)
