"""The brake command as slide_sim applies it: validation, the last valid value, stale policy.

Shared by the node and by the reproduction of a recorded run, so both apply a command stream
the same way.
"""

import math


class BrakeInput:
    """The last valid brake command (N) and when it came (simulated s)."""

    def __init__(self):
        self.value = 0.0     # released until the first command
        self.time = 0.0
        self.rejected = 0

    def offer(self, value: float, t: float) -> bool:
        """Take ``value`` at simulated time ``t`` if it is finite and >= 0; say if it was."""
        if not math.isfinite(value) or value < 0.0:
            self.rejected += 1
            return False
        self.value = value
        self.time = t
        return True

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
