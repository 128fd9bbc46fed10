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
from slide_sim.messages.topics import TOPIC_BY_NAME
from slide_sim.topic_names import BRAKE_COMMAND, rider_name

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
        self.topic = topic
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
            f'{self.topic} {msg.data!r} N refused'
            + (f' (and {count - 1} more since the last such warning)' if count > 1 else '')
            + f': allowed is {ALLOWED} (brake.max_force = {run.params["brake.max_force"]:g} N)')


def command_topics(riders: int) -> tuple[str, ...]:
    """Return each trolley's brake command topic (one rider: ``brake/command``)."""
    return tuple(rider_name(BRAKE_COMMAND, i, riders) for i in range(riders))


def subscribe_trolleys(node, run, recording: Callable, lockstep, riders: int):
    """Subscribe ``node`` to every trolley's brake command; return (intakes, subscriptions).

    Trolley i's intake offers its commands to trolley i and tells ``lockstep`` that i
    answered (one rider: the lockstep's ``answered`` itself, as ever).
    """
    command = TOPIC_BY_NAME[BRAKE_COMMAND]
    intakes = [CommandIntake(run, recording, (lambda i=i: lockstep.answered(i)) if riders > 1
                             else lockstep.answered, node.get_logger(), rider=i, topic=name)
               for i, name in enumerate(command_topics(riders))]
    subscriptions = [node.create_subscription(command.kind, intake.topic, intake,
                                              command.qos()) for intake in intakes]
    return intakes, subscriptions
