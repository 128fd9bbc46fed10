"""Serve an rclpy executor between simulation steps, fairly and cheaply."""

import time

from rclpy.executors import ConditionReachedException, ShutdownException, TimeoutException

SERVE_BUDGET = 0.002  # s of wall time one service may spend on callbacks that are ready


def serve(executor, timeout: float, budget: float = SERVE_BUDGET) -> None:
    """Wait up to ``timeout`` s for work, then run every callback that is ready.

    ``spin_once`` runs one callback per call and rebuilds the executor's wait set whenever
    its timeout changes, so an entity late in the executor's order (a parameter service, a
    second subscription) can starve behind one that is ready at every step.  This runs the
    whole ready set (within ``budget``); when nothing is ready it costs one wait, like
    ``spin_once``.
    """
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
