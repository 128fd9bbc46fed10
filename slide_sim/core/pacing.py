"""Wall-clock pacing of a run and the figures of it (no ROS): deadlines, lateness, RTF.

:class:`Pacer` schedules step k of a realtime or accelerated run at ``anchor + (k - k0 + 1)
* period`` on a monotonic clock, so timer jitter never accumulates into drift.  After a pause,
a change of mode or scale, or when it falls more than ``reanchor_late`` behind, it re-anchors
instead of bursting to catch up.  It keeps every step's lateness for the percentiles, and the
real-time factor over the whole run.
"""

from collections import deque
import time
from typing import Callable

import numpy as np

REANCHOR_LATE = 0.5  # s behind schedule after which the schedule re-anchors


class Pacer:
    """Deadlines for the steps of a paced run; see the module docstring."""

    def __init__(self, clock: Callable[[], float] = time.perf_counter,
                 reanchor_late: float = REANCHOR_LATE, keep: int = 100_000):
        self._clock = clock
        self.reanchor_late = reanchor_late
        self._anchor: tuple[float, int] | None = None
        self.lateness = deque(maxlen=keep)
        self.reanchors = 0
        self.restart()

    def restart(self) -> None:
        """Start the figures afresh (a new run, or a reset)."""
        self._anchor = None
        self.lateness.clear()
        self.started = self._clock()

    def reanchor(self) -> None:
        """Count the next deadline from now (after a pause or a change of period)."""
        self._anchor = None

    def deadline(self, k: int, period: float) -> float:
        """Wall time at which step ``k`` (the step from t_k to t_k+1) is due."""
        if self._anchor is None:
            self._anchor = (self._clock(), k)
        wall0, k0 = self._anchor
        return wall0 + (k - k0 + 1) * period

    def stepped(self, deadline: float) -> float:
        """Record that the step due at ``deadline`` is taken now; return its lateness (s).

        A step later than ``reanchor_late`` re-anchors the schedule: the run then goes on at
        its pace from here, instead of taking the missed steps in a burst.
        """
        late = self._clock() - deadline
        self.lateness.append(late)
        if late > self.reanchor_late:
            self.reanchors += 1
            self._anchor = None
        return late

    def percentiles(self) -> tuple[float, float]:
        """Median and 99th percentile of step lateness, s (0, 0 before any paced step)."""
        if not self.lateness:
            return (0.0, 0.0)
        values = np.fromiter(self.lateness, float)
        return float(np.percentile(values, 50)), float(np.percentile(values, 99))

    def wall_time(self) -> float:
        """Wall seconds since :meth:`restart`."""
        return self._clock() - self.started

    def real_time_factor(self, sim_time: float) -> float:
        """Return simulated seconds per wall second since :meth:`restart`."""
        wall = self.wall_time()
        return sim_time / wall if wall > 0.0 else 0.0
