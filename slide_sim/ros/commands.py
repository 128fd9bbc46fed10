"""The simulator's ``brake/command`` intake: take, record, refuse with a counted warning.

"Latest wins": each valid command replaces the one held (:meth:`slide_sim.core.run.Run.
offer_command`), and a step holds the newest taken before it. A refusal costs a comparison
and a count; it is logged at most once every ``REFUSAL_LOG_PERIOD`` s, with how many were
refused since, so that a flood of bad values costs what a flood of good ones does. (rclpy's
own throttled logger inspects the caller's frame on every call, logged or not: under a flood
that alone held the realtime steps back.)
"""

import time
from typing import Callable

from std_msgs.msg import Float64

from slide_sim.core.brake_input import ALLOWED
from slide_sim.core.units import stamp_ns

REFUSAL_LOG_PERIOD = 1.0  # s of wall time between warnings about refused commands


class CommandIntake:
    """The brake callback of ``zipline_sim``: ``intake(msg)`` for each brake/command.

    ``run`` is the core's :class:`Run`, ``recording()`` the current recording (or None),
    ``answered()`` tells the lockstep a valid command came, ``logger`` is the node's;
    ``rider`` is the trolley whose brake it commands, on the topic named ``topic``.
    """

    def __init__(self, run, recording: Callable, answered: Callable[[], None], logger,
                 rider: int = 0, topic: str = 'brake/command'):
        self._run = run
        self._rider = rider   # whose trolley's brake (several riders: rider_<i>/brake/command)
        self._topic = topic
        self._recording = recording
        self._answered = answered
        self._logger = logger
        self._unlogged = 0                        # refused, not yet in a warning
        self._logged_at = -REFUSAL_LOG_PERIOD     # wall time of the last warning

    def __call__(self, msg: Float64) -> None:
        """Take a brake force (N); refuse NaN, infinities and negatives."""
        run = self._run
        rec = self._recording()
        if rec is not None:  # stamped with the start of the step it applies to
            rec.write(rec.command_channels[self._rider], stamp_ns(run.t), msg)
        if (run.offer_command(msg.data, self._rider) if self._rider
                else run.offer_command(msg.data)):
            self._answered()
            return
        self._unlogged += 1
        now = time.monotonic()
        if now < self._logged_at + REFUSAL_LOG_PERIOD:
            return
        self._logged_at = now
        count, self._unlogged = self._unlogged, 0
        self._logger.warning(
            f'{self._topic} {msg.data!r} N refused'
            + (f' (and {count - 1} more since the last such warning)' if count > 1 else '')
            + f': allowed is {ALLOWED} (brake.max_force = {run.params["brake.max_force"]:g} N)')
