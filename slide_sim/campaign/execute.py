"""Run batches of cases: serially, on a local process pool, or on a Dask cluster.

A case takes milliseconds, so cases travel in batches (one task = one batch) sized from the
probe run's time, to keep the per-task overhead of a pool or a Dask cluster small.  Every case
is computed alone in a fresh simulator, so the results do not depend on the executor, the
worker count or the batching, to the bit.  Dask distributed is the cluster engine: ``local``
starts a LocalCluster of worker processes, ``tcp://host:port`` joins a running scheduler.
"""

import concurrent.futures as cf
from contextlib import contextmanager
import logging
import multiprocessing
import os
import signal
import threading
import traceback

from slide_sim.campaign.cases import case_params
from slide_sim.campaign.ride import CaseError, run_case
from slide_sim.campaign.spec import SpecError, load_controller

BATCH_SECONDS = 0.5   # aim: each task runs about this long
WINDOW = 4            # batches in flight per worker (keeps memory flat for huge campaigns)
_factories: dict = {}


def run_batch(payload: dict, batch: list[tuple[int, str, dict]]) -> list[dict]:
    """Run a batch of ``(index, case_id, varied)``; return one result row per case."""
    name = payload['controller']
    if name is not None and name not in _factories:
        _factories[name] = load_controller(name)
    factory = _factories.get(name)
    rows = []
    for index, case_id, varied in batch:
        row = {'case_id': case_id, 'case_index': index, **varied}
        try:
            params, settings = case_params(payload, varied)
            summary = run_case(params, payload['duration'], payload['stop_on_arrival'],
                               factory, settings)
            row['error'] = ''
        except CaseError as exc:
            summary, row['error'] = {}, str(exc)
        except Exception as exc:  # a user controller's bug: name it in the row, keep going
            summary = {}
            row['error'] = f'{type(exc).__name__}: {exc} ({traceback.format_exc(limit=-1)})'
        row['summary'] = summary
        rows.append(row)
    return rows


def batches(cases, size: int) -> list[list[tuple[int, str, dict]]]:
    items = [(c.index, c.case_id, c.varied) for c in cases]
    return [items[i:i + size] for i in range(0, len(items), size)]


def batch_size(n_cases: int, workers: int, seconds_per_case: float) -> int:
    """Cases per task: about BATCH_SECONDS of work, yet >= 4 tasks per worker to balance."""
    by_time = max(1, int(BATCH_SECONDS / max(seconds_per_case, 1e-5)))
    by_balance = max(1, -(-n_cases // (4 * max(workers, 1))))
    return max(1, min(by_time, by_balance, 2000))


def default_workers() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, 'sched_getaffinity') else os.cpu_count()


WORKERS_PER_CORE = 4  # the most workers a local pool or LocalCluster starts per core


def check_workers(n, error: type[ValueError] = ValueError) -> None:
    """Refuse a worker count that is not 1 to ``WORKERS_PER_CORE`` times the cores here.

    Each worker is a process, and a pool that forks starts them all at once: ``--workers
    100000`` forked 100 000 processes.  More workers than cores only compete for them.
    Raises ``error`` (the caller's kind of bad input) with the reason.
    """
    cores = default_workers()
    limit = WORKERS_PER_CORE * cores
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= limit:
        raise error(f'--workers {n!r}: allowed is an integer from 1 to {limit} '
                         f'({WORKERS_PER_CORE} x the {cores} cores here: each worker is a '
                         'process, and more of them than cores only compete for the cores)')


def serial(payload, work, sink) -> None:
    for batch in work:
        sink(run_batch(payload, batch))


PR_SET_PDEATHSIG = 1  # linux/prctl.h
CONNECT_SECONDS = 10  # how long to wait for a Dask scheduler before saying it is not there


def _worker_start(parent: int) -> None:
    """Start a pool worker: Ctrl-C is the parent's, and the worker dies with the parent.

    Ctrl-C reaches the whole process group: the parent alone handles it, so that the pool's
    workers are not killed mid-batch before the parent has saved what is finished.  A parent
    killed with SIGKILL cannot end its workers; the kernel does (PR_SET_PDEATHSIG), so that no
    orphan keeps a core busy.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: the pool's own checks end them later
        pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


def _context():
    # fork where there is one: the workers start with this process's modules and compiled
    # kernels (the probe ride loaded them), instead of 1-2 s of imports each.  The caller
    # starts the pool before any thread of its own (the progress bar's comes later).
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context('fork' if 'fork' in methods else 'spawn')


def _needed(workers: int, work: list) -> int:
    """Return how many worker processes to start: no more than there are batches to run."""
    return max(1, min(workers, len(work)))


def pool(payload, work, sink, workers: int, started=None) -> None:
    """Run on a local process pool; results are sunk as batches finish, in any order."""
    workers = _needed(workers, work)
    ctx = _context()
    ex = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_start,
                                initargs=(os.getpid(),))
    pending = set()
    todo = iter(work)
    try:
        for batch in todo:
            pending.add(ex.submit(run_batch, payload, batch))
            if started is not None:  # the first submit forked the workers: threads may start
                started()
                started = None
            if len(pending) >= WINDOW * workers:
                done, pending = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
                for f in done:
                    sink(f.result())
        for f in cf.as_completed(pending):
            sink(f.result())
        pending = set()
    finally:
        for f in pending:
            f.cancel()
        ex.shutdown(wait=True, cancel_futures=True)


# The LocalCluster's housekeeping, where it only served a dashboard this cluster does not
# serve (dashboard_address=None).  By default every worker's statistical profiler samples the
# stacks of its threads every 10 ms, and every server (the scheduler, the nannies, the
# workers, the client) checks its event loop every 20 ms and the machine every 0.5 s: on two
# cores that is CPU taken from the rides (this process's CPU during 3 000 rides halved, 1.2 ->
# 0.6 s; bench/RESULTS.md).  The memory monitor, which enforces the workers' memory limit, is
# left as it is.  A cluster of one's own (--dask tcp://...) keeps its own configuration.
LOCAL_CLUSTER_CONFIG = {'distributed.worker.profile.enabled': False,
                        'distributed.admin.tick.interval': '1s',
                        'distributed.admin.system-monitor.interval': '5s'}


# The loggers that print a traceback when a connection closes under them (see the end of dask).
NOISY_LOGGERS = ('distributed', 'tornado', 'asyncio')


def _quiet_worker_logs():
    """Return a plugin that keeps our own LocalCluster's workers from logging below CRITICAL.

    They are this command's own processes.  Whatever fails in them reaches the client: a case's
    error in its row, a task's exception or a lost worker (KilledWorker) from its future, so
    their logs add nothing.  And while the cluster closes, a worker's heartbeat can meet the
    scheduler's closed connection; it logs that as an error with two tracebacks, on this
    command's stderr (docs/RELIABILITY.md).
    """
    from distributed import WorkerPlugin

    class QuietLogs(WorkerPlugin):
        def setup(self, worker):
            for name in NOISY_LOGGERS:
                logging.getLogger(name).setLevel(logging.CRITICAL)

    return QuietLogs()


class _SafePoints:
    """Ctrl-C during a Dask run takes effect only where the main thread waits for a batch.

    distributed's blocking calls (``future.result()``, ``scatter``...) are its ``sync()``: a
    KeyboardInterrupt raised inside one, before its coroutine has started, makes the event
    loop's thread log ``NameError: cannot access free variable 'future'`` with a traceback
    (distributed 2026.11.0, ``utils.sync.cancel``; 1 of 10 Ctrl-C's).  So a press is held
    and handed to the handler this one replaced (``previous``: the command line's, which
    raises at the first press and holds the later ones while the results are written) at the
    next wait on ``as_completed``, a plain threading wait.  Later presses are held until the
    cluster is closed.
    """

    def __init__(self, previous):
        self.previous = previous
        self.pending = False
        self.waiting = False

    def handler(self, signum, frame):
        if self.waiting:
            self.waiting = False
            self._hand_on(signum, frame)
        else:
            self.pending = True

    def _hand_on(self, signum, frame):
        if callable(self.previous):
            self.previous(signum, frame)   # the command line's, or Python's: raises
        elif self.previous != signal.SIG_IGN:
            raise KeyboardInterrupt

    def next(self, iterator):
        """Return ``next(iterator, None)``; a press, now or held, is handed on first."""
        self.waiting = True
        try:
            if self.pending:
                self.pending = False
                self.waiting = False
                self._hand_on(signal.SIGINT, None)
            return next(iterator, None)
        finally:
            self.waiting = False


@contextmanager
def _held_ctrl_c():
    """Make a :class:`_SafePoints` this block's SIGINT handler, where that can be done.

    Not in a thread other than the main one, nor where the handler in place was not set from
    Python (``getsignal`` gives None: it could not be put back).  There the points are not
    installed: nothing is ever held, and their ``next`` is plain ``next``.
    """
    previous = signal.getsignal(signal.SIGINT)
    points = _SafePoints(previous)
    if threading.current_thread() is not threading.main_thread() or previous is None:
        yield points
        return
    signal.signal(signal.SIGINT, points.handler)
    try:
        yield points
    finally:
        signal.signal(signal.SIGINT, points.previous)


def _close_quietly(client, cluster) -> None:
    # Closing (after Ctrl-C above all) makes distributed's and tornado's callbacks log the
    # cancelled connections as errors with a traceback: noise, not a fault of the run.
    quiet = [logging.getLogger(n) for n in NOISY_LOGGERS]
    levels = [log.level for log in quiet]
    for log in quiet:
        log.setLevel(logging.CRITICAL)
    try:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    finally:
        for log, level in zip(quiet, levels, strict=True):
            log.setLevel(level)


def dask(payload, work, sink, address: str, workers: int, started=None) -> None:
    """Run on Dask: ``local`` (a LocalCluster of worker processes) or a scheduler address."""
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError as exc:
        raise RuntimeError(f'--dask needs dask distributed ({exc}); pip install '
                           '"dask[distributed]"') from None
    cluster = None
    if address == 'local':
        import dask
        # Started with SIGINT ignored, the worker processes inherit that: Ctrl-C (sent to the
        # whole process group) reaches this process only, which stops the cluster in order.
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            with dask.config.set(LOCAL_CLUSTER_CONFIG):  # the nannies hand it to the workers
                cluster = LocalCluster(n_workers=_needed(workers, work), threads_per_worker=1,
                                       processes=True, dashboard_address=None, silence_logs=40)
                client = Client(cluster)
        except BaseException:
            _close_quietly(None, cluster)
            raise
        finally:
            signal.signal(signal.SIGINT, previous)
    else:
        try:
            client = Client(address, timeout=f'{CONNECT_SECONDS}s')
        except (OSError, TimeoutError) as exc:
            raise SpecError(f'--dask {address}: no Dask scheduler answered there within '
                            f'{CONNECT_SECONDS} s ({type(exc).__name__}: {exc}); start one '
                            '(dask scheduler) or use --dask local') from None
    with _held_ctrl_c() as points:
        try:
            if cluster is not None:
                client.register_plugin(_quiet_worker_logs(), name='slide_sim-quiet-logs')
            n_workers = max(1, len(client.scheduler_info().get('workers', {})) or workers)
            if started is not None:
                started()
            remote = client.scatter(payload, broadcast=True)
            todo = iter(work)
            running = as_completed()
            for batch in todo:
                running.add(client.submit(run_batch, remote, batch, pure=False))
                if running.count() >= WINDOW * n_workers:
                    break
            done = iter(running)
            while True:
                future = points.next(done)
                if future is None:
                    break
                sink(future.result())
                future.release()
                batch = next(todo, None)
                if batch is not None:
                    running.add(client.submit(run_batch, remote, batch, pure=False))
        finally:
            _close_quietly(client, cluster)
