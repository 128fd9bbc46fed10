"""Predict every ride for a parameter vector: in this process, or on a local process pool.

A fit evaluates all rides at one parameter vector (the residuals) and at several at once
(the finite-difference Jacobian: one vector per fitted parameter), so a pool gets every ride
of every vector of a call as one set of tasks.  The pool is the campaign's kind (fork where
there is one, SIGINT left to the parent: ``slide_sim.campaign.execute``); it is started only
where it pays, when one serial evaluation takes longer than ``POOL_THRESHOLD_S``.
"""

import concurrent.futures as cf
import os
import time

import numpy as np

from slide_sim.calibrate.rides import Ride
from slide_sim.calibrate.trace import DEFAULT_RATE, Query, Trace, predict_batch, simulate
from slide_sim.campaign import execute
from slide_sim.core.warmup import compile_kernels

POOL_THRESHOLD_S = 0.2   # a serial evaluation of every ride slower than this goes to the pool


class Evaluator:
    """Rides and the line, and a way to predict them all for values of the fitted names."""

    def __init__(self, base: dict, rides: list[Ride], names: list[str],
                 rate: float = DEFAULT_RATE, workers: int | None = None, serial: bool = False):
        self.base = dict(base)
        self.rides = rides
        self.names = list(names)
        self.rate = rate
        self.workers = 1 if serial else (workers or execute.default_workers())
        self._pool: cf.ProcessPoolExecutor | None = None
        self.evaluations = 0      # ride simulations run
        self.parallel = False

    @property
    def offset_rides(self) -> list[Ride]:
        """The rides whose release time is fitted: one more entry of x each, after names."""
        return [r for r in self.rides if r.fit_release]

    def values(self, x, ride: Ride, extra: dict | None = None) -> dict:
        p = len(self.names)
        out = {**self.base, **dict(zip(self.names, map(float, x[:p]), strict=True)),
               **ride.set}
        out.update(extra or {})
        return out

    def abscissa(self, x, ride: Ride) -> np.ndarray:
        """Return the ride's points as the model sees them: shifted by its release offset."""
        if not ride.fit_release or len(x) == len(self.names):
            return ride.x
        k = len(self.names) + [r.name for r in self.offset_rides].index(ride.name)
        return ride.x + float(x[k])

    def query(self, x, ride: Ride, extra: dict | None = None) -> Query:
        return Query(ride.name, self.values(x, ride, extra), ride.body, ride.quantity,
                     ride.at, self.abscissa(x, ride), self.rate)

    def predict_many(self, xs: list, extra: dict | None = None) -> list[list[np.ndarray]]:
        """Predicted speeds of every ride at each vector of ``xs``: ``[vector][ride]``."""
        queries = [self.query(x, r, extra) for x in xs for r in self.rides]
        self.evaluations += len(queries)
        if self._pool is None:
            flat = predict_batch(queries)
        else:
            n_tasks = min(len(queries), 2 * self.workers)
            chunks = [queries[i::n_tasks] for i in range(n_tasks)]
            results = list(self._pool.map(predict_batch, chunks))
            flat = [None] * len(queries)
            for i in range(n_tasks):
                flat[i::n_tasks] = results[i]
        n = len(self.rides)
        return [flat[k * n:(k + 1) * n] for k in range(len(xs))]

    def probe(self, x, extra: dict | None = None) -> list[Trace]:
        """Simulate every ride once in this process; start the pool if that was slow."""
        compile_kernels()  # the first ride of a process loads them: not a cost of the rides
        start = time.perf_counter()
        out = self.traces(x, extra)
        seconds = time.perf_counter() - start
        if self.workers > 1 and len(self.rides) > 1 and seconds > POOL_THRESHOLD_S:
            self.start_pool()
        return out

    def start_pool(self) -> None:
        if self._pool is None and self.workers > 1:
            self._pool = cf.ProcessPoolExecutor(max_workers=self.workers,
                                                mp_context=execute._context(),
                                                initializer=execute._worker_start,
                                                initargs=(os.getpid(),))
            self.parallel = True

    def traces(self, x, extra: dict | None = None) -> list[Trace]:
        """Return the whole simulated ride of each ride at ``x`` (for the plots)."""
        self.evaluations += len(self.rides)
        return [simulate(self.query(x, r, extra)) for r in self.rides]

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
