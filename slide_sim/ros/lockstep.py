"""The simulator's side of the lockstep handshake with a brake controller.

Protocol (README, "Lockstep protocol"): publish the state of step k, wait for one valid
``brake/command`` (or ``sim.lockstep_timeout`` wall seconds), apply it over
[t_k, t_k + 1/rate], repeat. With several riders, one valid command per trolley
(``rider_<i>/brake/command``, from one controller for all or one controller per trolley)
before the step; a trolley not answered in time holds its last command, as one does today.

Discovery must not cost a step. DDS matches a controller's endpoints one by one, and a
state published before a reader matched is lost to that reader (volatile). So while it waits
for an answer the simulator sends the pending state again, the same bytes with the same
stamp, when a state topic gained a reader since the publish and every ``RESEND_PERIOD`` s
without an answer. A new reader is told by the publishers' matched events
(:meth:`Lockstep.reader_matched`, served by the executor during the wait), not by counting
every state topic's readers at every step: that polling cost 13 calls a step, and in-process
13 more at every pass of the wait, about a sixth of an in-process step (bench/RESULTS.md).
A controller answers each stamp once (the example controller and
``slide_sim.testing``'s harness do), so a copy it already answered is not answered twice
and the one-to-one pairing of states and commands holds.
"""

import time
from typing import Callable

from slide_sim.ros.serve import serve
from slide_sim.topic_names import BRAKE_COMMAND

LOCKSTEP_POLL = 0.05    # s; the wait checks its timeout and the readers this often
CONNECT_SETTLE = 0.3    # s of wall time for a controller's endpoints to match
RESEND_PERIOD = 0.5     # s of wall time without an answer before the state is sent again

# What a wait for a command ended with.
ANSWERED, TIMEOUT, GONE, INTERRUPTED = 'answered', 'timeout', 'gone', 'interrupted'


class Lockstep:
    """Partner detection, the wait for each answer, re-sends and the timeout count.

    ``state_publishers`` are the state topics' publishers (``/clock`` first); ``resend``
    publishes the pending state again; ``keep_going()`` is False once the loop must stop
    waiting (a stop request, a pause, a change of time mode).
    """

    def __init__(self, node, state_publishers, resend: Callable[[], None],
                 keep_going: Callable[[], bool], commands: tuple[str, ...] = (BRAKE_COMMAND,)):
        self._node = node
        self._commands = tuple(commands)  # each trolley's brake command topic
        self._waiting: set[int] = set()   # several trolleys: those not answered yet
        self._pubs = list(state_publishers)
        self._resend = resend
        self._keep_going = keep_going
        self.fresh = False          # a valid command arrived since the state was published
        self.timeouts = 0
        self.resent = 0
        self.partner_seen = False
        self._joined = False        # a state topic gained a reader since the state went out

    def restart(self) -> None:
        """Start a new run (its start or a reset): no answer pending, no timeouts counted."""
        self.fresh = False
        self.timeouts = 0
        self.resent = 0

    def _readers(self) -> list[int]:
        return [p.get_subscription_count() for p in self._pubs]

    def before_publish(self) -> None:
        """Note that a state goes out: no answer to it yet, no reader joined since."""
        self.fresh = False
        self._joined = False
        if len(self._commands) > 1:
            self._waiting = set(range(len(self._commands)))

    def reader_matched(self, info) -> None:
        """Note that a state topic matched or lost a reader (its publisher's matched event).

        ``info`` is rclpy's ``QoSPublisherMatchedInfo``. A reader that matched after the
        state went out has missed it (volatile): the wait sends it again. One whose event is
        served just after the publish although it matched just before gets a second copy,
        which a controller that answers each stamp once ignores.
        """
        if info.current_count_change > 0:
            self._joined = True

    def answered(self, rider: int = 0) -> None:
        """Note that a valid command arrived for ``rider``'s trolley (the brake callback's).

        With several trolleys the state is answered once every trolley's command came.
        """
        if len(self._commands) == 1:
            self.fresh = True
            return
        self._waiting.discard(rider)
        if not self._waiting:
            self.fresh = True

    def _controller_present(self) -> bool:
        """Every trolley's brake command topic has a publisher (one controller or several)."""
        return all(self._node.count_publishers(c) > 0 for c in self._commands)

    def connected(self) -> bool:
        """Return whether each brake command has a publisher and a state topic a reader.

        A state topic other than /clock; every trolley's ``brake/command`` (several riders:
        ``rider_<i>/brake/command``), by one controller for all or one per trolley.
        """
        return (self._controller_present()
                and any(p.get_subscription_count() > 0 for p in self._pubs[1:]))

    def wait_for_partner(self, executor, timeout: float) -> None:
        """Give a controller up to ``timeout`` s to connect, then its endpoints time to match.

        Connected means :meth:`connected`; then the wait goes on until the state topics'
        matched readers have not changed for ``CONNECT_SETTLE`` s (a loaded machine takes
        longer than an idle one). A state lost all the same is sent again (module doc).
        """
        deadline = time.perf_counter() + timeout
        while time.perf_counter() < deadline and self._keep_going():
            if self.connected():
                self.partner_seen = True
                break
            serve(executor, 0.01)
        if not self.partner_seen:
            return
        matched, stable_since = None, time.perf_counter()
        while self._keep_going():
            now = time.perf_counter()
            counts = self._readers()
            if counts != matched:
                matched, stable_since = counts, now
            elif now - stable_since >= CONNECT_SETTLE or now >= deadline:
                return
            serve(executor, 0.01)

    def await_command(self, executor, timeout: float) -> str:
        """Serve ``executor`` until a command arrives; return how the wait ended.

        ``TIMEOUT`` (counted) when ``timeout`` wall seconds pass, ``GONE`` (counted) when
        they pass after the controller that was answering has left, ``INTERRUPTED`` when
        ``keep_going()`` turned False, else ``ANSWERED``.
        """
        start = time.perf_counter()
        deadline, resend_at = start + timeout, start + RESEND_PERIOD
        waited = False  # a re-send is considered from the second pass on
        while not self.fresh:
            now = time.perf_counter()
            if now >= deadline:
                self.timeouts += 1
                if self.partner_seen and not self._controller_present():
                    return GONE
                return TIMEOUT
            if waited and (self._joined or now >= resend_at):
                self._joined = False
                self._resend()
                self.resent += 1
                resend_at = now + RESEND_PERIOD
            waited = True
            # A constant timeout keeps the executor's ready set between calls, so it serves
            # every ready entity in turn without an extra wait per step (see serve).
            executor.spin_once(timeout_sec=LOCKSTEP_POLL)
            # One callback a spin: a stop or a pause is seen in the pass that served it, so
            # the pass that brought the answer need not ask again.
            if not self.fresh and not self._keep_going():
                return INTERRUPTED
        if not self.partner_seen and self._controller_present():
            self.partner_seen = True
        return ANSWERED
