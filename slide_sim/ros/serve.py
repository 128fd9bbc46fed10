"""The executor slide_sim's nodes spin, and how the run loop serves it between steps."""

import time

from rclpy.executors import (
    ConditionReachedException,
    ShutdownException,
    SingleThreadedExecutor,
    TimeoutException,
)

try:  # rclpy >= 7.1 (Jazzy) ships it as experimental; it dispatches in C++
    from rclpy.experimental import EventsExecutor
except ImportError:  # pragma: no cover - older rclpy
    EventsExecutor = None

EXECUTORS = ('events', 'single_threaded')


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


def serve(executor, timeout: float, budget: float = SERVE_BUDGET) -> None:
    """Wait up to ``timeout`` s for work, then run every callback that is ready.

    ``spin_once`` runs one callback per call and rebuilds the executor's wait set whenever
    its timeout changes, so an entity late in the executor's order (a parameter service, a
    second subscription) can starve behind one that is ready at every step.  This runs the
    whole ready set (within ``budget``); when nothing is ready it costs one wait, like
    ``spin_once``.
    """
    if not hasattr(executor, 'wait_for_ready_callbacks'):
        # rclpy's EventsExecutor (C++) serves whatever is ready in spin_once itself.
        executor.spin_once(timeout_sec=timeout)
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
