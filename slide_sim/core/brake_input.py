"""The brake command as slide_sim applies it: validation, the last valid value, stale policy.

Shared by the node and by the reproduction of a recorded run, so both apply a command stream
the same way.
"""

import math

ALLOWED = 'a finite force >= 0 N (larger than brake.max_force is clamped)'


def valid_command(value: float) -> bool:
    """Tell whether ``value`` is a brake command: a finite force >= 0 N (the one rule)."""
    return math.isfinite(value) and value >= 0.0


class BrakeInput:
    """The last valid brake command (N) and when it came (simulated s)."""

    def __init__(self):
        self.value = 0.0     # released until the first command
        self.time = 0.0
        self.rejected = 0

    def offer(self, value: float, t: float) -> bool:
        """Take ``value`` at simulated time ``t`` if it is finite and >= 0; say if it was."""
        if not valid_command(value):
            self.rejected += 1
            return False
        self.value = value
        self.time = t
        return True

    @staticmethod
    def valid(value: float) -> bool:
        return valid_command(value)

    def effective(self, t: float, params) -> float:
        """Return the command to hold over the step from ``t`` (before clamping)."""
        timeout = params['brake.command_timeout']
        if timeout > 0.0 and t - self.time > timeout:
            policy = params['brake.on_timeout']
            if policy == 'release':
                return 0.0
            if policy == 'full':
                return params['brake.max_force']
        return self.value


class BrakeFault:
    """The commanded brake failing from ``brake.fault_time`` on (failure injection).

    ``stuck_zero``: the actuator releases (its command becomes 0 N; the force decays through
    the actuator lag); ``stuck_last``: the force freezes at the value it had when the fault
    struck; ``lag``: the time constant is multiplied by ``brake.fault_lag_factor`` (with
    ``brake.time_constant = 0`` there is no lag to multiply).  The fault takes effect at the
    first tick that starts at or after the fault time: commands are held per tick.
    """

    def __init__(self, params):
        self.kind = params['brake.fault']
        self.time = params['brake.fault_time']
        self.lag_factor = params['brake.fault_lag_factor']
        self.active = False
        self.frozen = 0.0

    @property
    def inert(self) -> bool:
        """No fault is set: :meth:`apply` returns the command and the time constant as given."""
        return self.kind == 'none'

    def apply(self, t: float, command: float, force_now: float, tau: float
              ) -> tuple[float, float]:
        """Return the ``(command, time constant)`` the actuator follows over the tick from t."""
        if self.inert or t < self.time:
            return command, tau
        if not self.active:
            self.active = True
            self.frozen = force_now
        if self.kind == 'stuck_zero':
            return 0.0, tau
        if self.kind == 'stuck_last':
            return self.frozen, 0.0
        return command, tau * self.lag_factor
