"""One ride simulated as its measurement saw it: the speed of a body at times or positions.

The ride runs in the core's run loop (:class:`slide_sim.core.run.Run`, the loop ``slide_sim
simulate``, the node and campaigns drive), free (no brake command), sampled at every tick
from the simulator's named state; the speed at a measured time is interpolated linearly
between ticks, and at a measured position from the first passage of the body there.

========== ============================================================================
body       position and speed read
========== ============================================================================
rider      the body's centre of mass: ``body_a``; ``body_speed`` (or ``|body_u|``)
trolley    the attachment point on the cable: ``a``; ``speed`` (or ``|u|``)
========== ============================================================================

``speed`` is along the path (3D: what a radar gun on the line or a speed sensor reads),
``ground_speed`` its horizontal part (what a GPS reports as speed over ground).
"""

from dataclasses import dataclass
import math
from typing import Any

import numpy as np

from slide_sim.control import declared
from slide_sim.core.initial_conditions import InitialConditionError
from slide_sim.core.params import ParameterError, Params
from slide_sim.core.run import Run
from slide_sim.core.simulator import IntegrationError

DEFAULT_RATE = 20.0     # Hz: ticks sampled; linear interpolation between them (docs/model.md)
MAX_RIDE_S = 1200.0     # a ride compared by position that never gets there ends here
POSITION_MARGIN = 2.0   # m run past the furthest measured position
ROLLBACK = 1.0          # m back from the furthest point: the body rolls back, the ride ends


class PredictionError(RuntimeError):
    """A ride could not be simulated with these parameters; the message says why."""


@dataclass(frozen=True)
class Query:
    """What it takes to predict one ride: plain data (a worker process gets it pickled)."""

    name: str
    values: dict[str, Any]   # every parameter set for this ride (line, fitted, the ride's own)
    body: str
    quantity: str
    at: str
    x: np.ndarray
    rate: float = DEFAULT_RATE


@dataclass
class Trace:
    """A simulated ride sampled at every tick: time, position and speed of the chosen body."""

    t: np.ndarray
    position: np.ndarray
    speed: np.ndarray
    rolled_back: bool = False

    def at_times(self, x: np.ndarray) -> np.ndarray:
        return np.interp(x, self.t, self.speed)

    def at_positions(self, x: np.ndarray) -> np.ndarray:
        """Speed at the first passage of each position; 0 where the body never got."""
        pos = self.position
        ahead = np.empty(len(pos), bool)
        ahead[0] = True
        ahead[1:] = pos[1:] > np.maximum.accumulate(pos)[:-1]
        return np.interp(x, pos[ahead], self.speed[ahead], left=0.0, right=0.0)


def simulate(q: Query) -> Trace:
    """Run the ride of ``q`` from the release to its last measured point; sample every tick."""
    rate = q.rate
    last = float(np.max(q.x))
    values = dict(q.values)
    values.update({'sim.rate': rate, 'sim.stop_on_arrival': False,
                   'sim.stop_at_position': 0.0})
    if q.at == 'time':
        values['sim.duration'] = (math.ceil(last * rate) + 1) / rate
    else:
        values['sim.duration'] = MAX_RIDE_S
        span = values.get('cable.span', Params()['cable.span'])
        stop = last + POSITION_MARGIN
        if stop < span:
            values['sim.stop_at_position'] = stop
    try:
        params = Params(values)
        # A line that declares its brake controller is ridden with it, as slide_sim simulate
        # rides it (control.controller: 'none' by default).
        run = Run(params, controller=declared.brake_for(params)[0])
    except (ParameterError, InitialConditionError) as exc:
        raise PredictionError(f'ride {q.name!r}: {exc}') from None
    rider = q.body == 'rider'
    ground = q.quantity == 'ground_speed'
    n_max = int(round(values['sim.duration'] * rate)) + 1
    t = np.empty(n_max)
    pos = np.empty(n_max)
    speed = np.empty(n_max)
    state = run.state
    rolled_back = False
    furthest = -math.inf
    k = 0
    while True:
        w = state.world()
        t[k] = w.t
        (x, _, _), (vx, vy, vz) = ((w.body_position, w.body_velocity) if rider
                                   else (w.trolley_position, w.trolley_velocity))
        pos[k] = x
        # A GPS or a ground radar sees the horizontal speed, a radar along the line the speed.
        speed[k] = math.hypot(vx, vy) if ground else math.hypot(vx, vy, vz)
        k += 1
        if run.done or k >= n_max:
            break
        if q.at == 'position':
            # A rider who stops short and rolls back never reaches the rest: end there.  (Not
            # on a negative velocity: a light trolley runs back and forth under the swing.)
            furthest = max(furthest, pos[k - 1])
            if pos[k - 1] < furthest - ROLLBACK:
                rolled_back = True
                break
        try:
            run.step()
        except IntegrationError as exc:
            raise PredictionError(f'ride {q.name!r}: {exc}') from None
    return Trace(t[:k], pos[:k], speed[:k], rolled_back)


def predict(q: Query) -> np.ndarray:
    """Return the simulated speed at each measured point of the ride, m/s."""
    trace = simulate(q)
    return trace.at_times(q.x) if q.at == 'time' else trace.at_positions(q.x)


def predict_batch(queries: list[Query]) -> list[np.ndarray]:
    """Predict several rides (one task of a process pool)."""
    return [predict(q) for q in queries]
