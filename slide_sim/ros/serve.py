"""What slide_sim's nodes share around rclpy: the executor, serving it, and the signals.

The nodes handle SIGINT and SIGTERM themselves (:class:`StopSignals`, with rclpy initialised
with ``SignalHandlerOptions.NO``): rclpy's own handler invalidates the context at once, so
the simulator could not log its summary or finish its file, and the controller could not
publish its safe force. Here a signal only asks the loop to stop, and further signals during
the shutdown (a terminal's Ctrl-C under ``ros2 launch`` arrives twice) change nothing.
"""

import signal
import time
from typing import Callable

from rclpy.executors import (
    ConditionReachedException,
    ShutdownException,
    SingleThreadedExecutor,
    TimeoutException,
)
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

try:  # rclpy >= 7.1 (Jazzy) ships it as experimental; it dispatches in C++
    from rclpy.experimental import EventsExecutor
except ImportError:  # pragma: no cover - older rclpy
    EventsExecutor = None

EXECUTORS = ('events', 'single_threaded')


class ContextWatch:
    """Whether a node's rclpy context was shut down, for a loop to read at every step.

    ``Context.ok()`` takes a lock and calls into rcl, a noticeable share of a ``max`` step;
    :attr:`down` is a flag, set by the context's shutdown callback and by every
    :meth:`check` (the loop checks at each service of its executor). A context shut down
    from another thread during a step makes the step's publish raise rcl's error:
    :meth:`step` ends the run then instead of a traceback.
    """

    def __init__(self, context):
        self._context = context
        self.down = False
        context.on_shutdown(self._on_shutdown)

    def _on_shutdown(self) -> None:
        self.down = True

    def check(self) -> bool:
        """Ask the context itself; return :attr:`down`."""
        if not self._context.ok():
            self.down = True
        return self.down

    def step(self, advance: Callable[[], None]) -> None:
        """Call ``advance``; an rcl error because the context went down in it ends the run."""
        try:
            advance()
        except _rclpy.RCLError:
            if not self.check():
                raise


def make_executor(context=None, kind: str = 'events'):
    """Return the executor of ``kind`` ('events' falls back to single_threaded if missing).

    rclpy's EventsExecutor takes each ready entity's callback from its C++ event queue, where
    the SingleThreadedExecutor rebuilds a wait set in Python for every callback: in lockstep
    (four callbacks and three waits a step) it is the difference between RTF 5 and 15-20 on
    a loaded two-core machine (bench/RESULTS.md).
    """
    if kind not in EXECUTORS:
        raise ValueError(f'executor {kind!r}: one of {EXECUTORS}')
    if kind == 'events' and EventsExecutor is not None:
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


SERVE_BUDGET = 0.002  # s of wall time one service may spend on callbacks that are ready
ANSWER_WAIT = 0.0005  # s a late step's service waits for one more callback (events executor)


def _noop() -> None:
    """Do nothing: :func:`serve` queues this behind what is ready (events executor)."""


def serve(executor, timeout: float, budget: float = SERVE_BUDGET) -> None:
    """Wait up to ``timeout`` s for work, then run the callbacks that are ready, for ``budget``.

    ``spin_once`` runs one callback per call and rebuilds the executor's wait set whenever
    its timeout changes, so an entity late in the executor's order (a parameter service, a
    second subscription) can starve behind one that is ready at every step.  This runs the
    ready set in order, for at most ``budget`` s of wall time: a flood on one topic that
    refills the set as fast as it is served cannot hold the caller, and what is left runs at
    the next service. When nothing is ready it costs one wait, like ``spin_once``. With the
    events executor and a ``timeout`` it waits for and runs one callback, and callers loop
    until their deadline.
    """
    if not hasattr(executor, 'wait_for_ready_callbacks'):
        # rclpy's EventsExecutor (C++): its spin_once runs one callback, ready or waited for.
        if timeout > 0.0:
            executor.spin_once(timeout_sec=timeout)
            return
        # Its queue is first in, first out, and a task goes into it like an event: spinning
        # until a no-op task queued now has run takes every callback queued before it, and
        # nothing that arrives after; the budget ends it early under a backlog (the marker
        # then runs, harmlessly, at a later service).
        start = time.monotonic()
        marker = executor.create_task(_noop)
        executor.spin_until_future_complete(marker, timeout_sec=budget)
        # Then wait a moment for one callback more: what those callbacks caused, such as a
        # controller's answer to the state it was just given, which DDS delivers a little
        # after (a loop that runs behind schedule would otherwise always be a step ahead of
        # it). One callback, within the budget: a flood cannot hold the caller.
        left = min(ANSWER_WAIT, start + budget - time.monotonic())
        if marker.done() and left > 0.0:
            executor.spin_once(timeout_sec=left)
        return
    end = None
    while True:
        try:
            handler, _, _ = executor.wait_for_ready_callbacks(timeout_sec=timeout)
        except (TimeoutException, ShutdownException, ConditionReachedException):
            return
        handler()
        if handler.exception() is not None:
            raise handler.exception()
        now = time.perf_counter()
        if end is None:
            end = now + budget
        elif now > end:
            return
        timeout = 0.0


class StopSignals:
    """SIGINT/SIGTERM handlers that only note the first signal (and call ``on_stop``).

    Install before ``rclpy.init(..., signal_handler_options=SignalHandlerOptions.NO)``;
    :meth:`ignore` at the very end keeps a late signal from killing a process whose work is
    written (Python's finalisation would put the default handlers back), :meth:`restore`
    puts the previous handlers back for a caller that goes on (tests call ``main``).
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, on_stop: Callable[[], None] | None = None):
        self.received: int | None = None
        self.on_stop = on_stop
        self._previous = {s: signal.signal(s, self._handle) for s in self.SIGNALS}

    def _handle(self, signum, frame) -> None:
        if self.received is None:
            self.received = signum
        if self.on_stop is not None:
            self.on_stop()

    @property
    def name(self) -> str:
        """The signal received (``SIGTERM``), or ``shutdown`` when there was none."""
        return signal.Signals(self.received).name if self.received else 'shutdown'

    def ignore(self) -> None:
        for s in self.SIGNALS:
            signal.signal(s, signal.SIG_IGN)

    def restore(self) -> None:
        for s, handler in self._previous.items():
            signal.signal(s, handler)
