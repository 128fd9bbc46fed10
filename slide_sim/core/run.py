"""The one run loop of slide_sim: a :class:`Run` owns a simulation from its start to its end.

Every entry point drives this object: the ``zipline_sim`` node in all four time modes,
``slide_sim simulate`` with or without ``--out``, ``--from-recording`` and the test harness.
So a stop rule, a parameter change or a stale command means the same everywhere, and each is
tested once, here, without DDS.

A run holds

* the :class:`Simulator` and the step index ``k`` (tick boundaries are ``k / sim.rate``
  exactly, so no rounding accumulates);
* the parameters in force and those pending for the next :meth:`reset` (live parameters
  apply at once, the others on reset);
* the brake input (validation, last valid value, ``brake.on_timeout`` policy);
* the stop rules, checked after each step:

  ====================  ==================================================================
  rule                  the run ends ...
  ====================  ==================================================================
  ``sim.duration``      after ``round(sim.duration * sim.rate)`` steps (0 = never)
  ``sim.stop_on_arrival`` at the arrival instant itself: the integrator locates ``a = span``
                        inside the step, and that last step ends there
  ``sim.stop_at_position`` after the step in which the trolley passes that position
  ====================  ==================================================================

* the scheduled events of a reproduction (commands and parameter changes at the simulated
  time at which they took effect), applied before the step that starts at their stamp.

An open-loop run to its end (:meth:`Run.run_to_end` with nobody watching the steps: no
controller, no events, no command faults, no position stop) needs no ticks: nothing can change
the command between the instants at which the brake's fault or its command timeout strike, so
it is integrated in one call per stretch between them (at most an hour of simulated time each)
and its step count set to the ticks it stands for.  The run's figures are folded along the
continuous ride from the integrator's dense output (:mod:`slide_sim.core.extremes`), so they
agree with the same run stepped in ticks of any rate to the integrator's accuracy.  A
campaign ride and ``slide_sim simulate`` without ``--out`` take this path; the node and a
recording step ticks.
"""

from dataclasses import dataclass
import math
from typing import Any, Callable, Iterable, Mapping

from slide_sim.core.brake_input import BrakeInput
from slide_sim.core.faults import CommandFaults
from slide_sim.core.params import LIVE_NAMES, ParameterError, Params, in_force, lateral_model
from slide_sim.core.simulator import IntegrationError, Simulator
from slide_sim.core.units import stamp_ns

# Why a run ended (``Run.stop_reason``).
DURATION, ARRIVAL, POSITION, FAILED = 'duration', 'arrival', 'position', 'failed'

Controller = Callable[[float, Simulator], float]


@dataclass(frozen=True)
class Event:
    """A recorded input to replay: ``kind`` 'command' (a float) or 'parameters' (a dict)."""

    ns: int
    kind: str
    payload: Any


class Run:
    """One run: the simulator, its parameters, its brake input and its stop rules.

    >>> run = Run(Params({'sim.duration': 0.05}))
    >>> while not run.done:
    ...     run.step()
    >>> run.k, run.stop_reason
    (5, 'duration')
    """

    def __init__(self, params: Params, controller: Controller | None = None):
        self._controller = controller
        self.on_event: Callable[[Event], None] | None = None
        self.sim = Simulator(params)  # raises InitialConditionError
        self._start(params)

    def _start(self, params: Params) -> None:
        self._params = self._pending = params
        self.brake = BrakeInput()
        # Transport faults on the command (faults.command_*): what the controller sent in a
        # step reaches the brake input through them, once per step, seeded.
        self.command_faults = CommandFaults.from_params(params)
        self._faults_on = self.command_faults.enabled  # fixed until the next start
        self._sent: float | None = None
        self.k = 0
        self.stop_reason: str | None = None
        self.failure: str | None = None
        self._events: list[Event] = []
        self._next_event = 0
        self._take_tick_values()

    def _take_tick_values(self) -> None:
        # What every tick reads of the parameters in force, read once per change of them.
        p = self._params
        self._dt = 1.0 / p['sim.rate']
        self._stop_on_arrival = p['sim.stop_on_arrival']
        duration = p['sim.duration']
        self._end_tick = round(duration * p['sim.rate']) if duration > 0.0 else None
        self._stop_position = p['sim.stop_at_position']

    # --- parameters ---------------------------------------------------------------------
    @property
    def params(self) -> Params:
        """The parameters in force now."""
        return self._params

    @property
    def pending(self) -> Params:
        """The parameters the next :meth:`reset` will use (every accepted change)."""
        return self._pending

    @property
    def dt(self) -> float:
        return self._dt

    def validate(self, updates: Mapping[str, Any]) -> Params:
        """Return the parameter set ``updates`` would make; raise ParameterError if refused.

        A run that started planar has no lateral degrees of freedom: a live wind across the
        line (or a gust or turbulence) would push nothing, so it is refused until a reset
        with ``model.lateral = on`` has started the 3D model.
        """
        candidate = self._pending.replace(updates)
        if not self.sim.lateral and lateral_model(in_force(self._params, candidate)):
            name = next((n for n in updates if n.startswith('wind.')), next(iter(updates)))
            raise ParameterError(name, updates[name],
                                 'a wind along the line only: this run started planar (no '
                                 'wind across the line, gust or turbulence at its start); set '
                                 'model.lateral = on and reset to change the wind across the '
                                 'line live')
        return candidate

    def accept(self, candidate: Params) -> list[str]:
        """Make a validated ``candidate`` the pending set and apply its live part now.

        Returns the names whose value really changed but waits for the next reset.
        """
        deferred = [n for n in candidate if n not in LIVE_NAMES
                    and candidate[n] != self._pending[n]]
        self._pending = candidate
        self._params = in_force(self._params, candidate)
        self._take_tick_values()
        self.sim.update(candidate)
        if self.stop_reason in (DURATION, POSITION):
            self.stop_reason = None   # a longer duration (or a further position) goes on
            self._check_stop(arrived=False)
        return deferred

    def set_parameters(self, updates: Mapping[str, Any]) -> list[str]:
        """Validate and accept ``updates``; see :meth:`accept`."""
        return self.accept(self.validate(updates))

    # --- input --------------------------------------------------------------------------
    def offer_command(self, value: float) -> bool:
        """Take a brake command at the current time; False (and counted) if refused.

        With command faults on, a valid command is held until the step starts and then
        passes through them (it may arrive later, or never).
        """
        if not self._faults_on:
            return self.brake.offer(value, self.sim.t)
        if not self.brake.valid(value):
            return self.brake.offer(value, self.sim.t)  # refused and counted
        self._sent = value
        return True

    def command(self) -> float:
        """Return the command to hold over the next step (before the actuator's clamp)."""
        return self.brake.effective(self.sim.t, self._params)

    def schedule(self, events: Iterable[Event]) -> None:
        """Replay ``events`` (time-ordered) before the steps that start at their stamps."""
        self._events = sorted(events, key=lambda e: e.ns)  # stable: file order within a step
        self._next_event = 0

    def _apply_due_events(self) -> None:
        now = stamp_ns(self.sim.t)
        events = self._events
        while self._next_event < len(events) and events[self._next_event].ns <= now:
            event = events[self._next_event]
            self._next_event += 1
            if event.kind == 'command':
                self.offer_command(event.payload)
            else:
                self.set_parameters(event.payload)
            if self.on_event is not None:
                self.on_event(event)

    # --- stepping -------------------------------------------------------------------------
    @property
    def done(self) -> bool:
        return self.stop_reason is not None

    @property
    def ended(self) -> bool:
        """The run is over for good: a stop rule held, or it failed with a duration set.

        A failed run of unbounded duration (``sim.duration`` = 0) is not ended: a node
        holds it paused until a :meth:`reset`.
        """
        if self.stop_reason == FAILED:
            return self._params['sim.duration'] > 0.0
        return self.stop_reason is not None

    def fail(self, reason: str) -> None:
        """Mark the run failed with ``reason`` (the first failure is the one kept)."""
        if self.stop_reason != FAILED:
            self.stop_reason, self.failure = FAILED, reason

    @property
    def t(self) -> float:
        return self.sim.t

    @property
    def state(self):
        """The named state (:class:`slide_sim.core.state.State`)."""
        return self.sim.state

    def step(self) -> bool:
        """Advance one tick of ``1 / sim.rate`` s under the current command; return ``done``.

        Raises :class:`IntegrationError` when the tick cannot be completed; the state stays
        at the start of the tick and the run is marked failed.
        """
        if self._events:
            self._apply_due_events()
        if self._controller is not None:
            self.offer_command(self._controller(self.sim.t, self.sim))
        if self._faults_on:
            arrived = self.command_faults.receive(self._sent)
            self._sent = None
            if arrived is not None:
                self.brake.offer(arrived, self.sim.t)
        try:
            arrived = self.sim.step_to((self.k + 1) * self._dt, self.command(),
                                       stop_at_arrival=self._stop_on_arrival)
        except IntegrationError as exc:
            self.fail(str(exc))
            raise
        self.k += 1
        self._check_stop(arrived)
        return self.done

    def _check_stop(self, arrived: bool) -> None:
        position = self._stop_position
        if arrived:
            self.stop_reason = ARRIVAL
        elif self._end_tick is not None and self.k >= self._end_tick:
            self.stop_reason = DURATION
        elif position > 0.0 and self.sim.state.a >= position:
            self.stop_reason = POSITION

    def run_to_end(self, on_step: Callable[['Run'], None] | None = None,
                   ticks: bool = False) -> 'Run':
        """Step until a stop rule ends the run; ``on_step`` sees the start and every step.

        An open-loop run nobody watches is integrated in stretches instead of ticks (see the
        module's docstring) unless ``ticks`` asks for the node's tick-by-tick stepping.
        """
        if not (self._params['sim.duration'] > 0.0 or self._params['sim.stop_on_arrival']
                or self._params['sim.stop_at_position'] > 0.0):
            raise ValueError('a run to the end needs sim.duration > 0, sim.stop_on_arrival or '
                             'sim.stop_at_position > 0; otherwise it never ends')
        if on_step is None and not ticks and self._open_loop():
            while not self.done:
                self._stretch()
            return self
        if on_step is not None:
            on_step(self)
        while not self.done:
            self.step()
            if on_step is not None:
                on_step(self)
        return self

    # Most ticks one open-loop call stands for, in simulated seconds: a campaign's ride is one
    # call (a call cannot be interrupted: an hour of a ride is about a second of CPU).
    STRETCH_S = 3600.0

    def _open_loop(self) -> bool:
        """Tell whether nothing but the clock changes the command: no ticks are needed."""
        p = self._params
        return (self._controller is None and not self._events and self.on_event is None
                and not self.command_faults.enabled and p['sim.stop_at_position'] == 0.0)

    def _first_tick_from(self, t: float, strict: bool) -> int:
        """Return the first tick index k with k * dt >= t (> t when ``strict``), as ticks do."""
        dt = self.dt
        k = max(self.k, math.floor(t / dt))
        while (k * dt <= t) if strict else (k * dt < t):
            k += 1
        return k

    def _stretch(self) -> None:
        """Integrate the open-loop run from tick k to the next instant its command may change.

        Those instants are where :meth:`step` would see something new: the tick at which the
        brake fault strikes (:class:`slide_sim.core.faults.BrakeFault`, the first tick that
        starts at or after ``brake.fault_time``) and the one at which the command times out
        (:meth:`BrakeInput.effective`); the run's end bounds the stretch too.
        """
        p = self._params
        rate = p['sim.rate']
        ends = [self.k + max(1, round(self.STRETCH_S * rate))]
        if p['sim.duration'] > 0.0:
            ends.append(round(p['sim.duration'] * rate))
        if p['brake.fault'] != 'none':
            ends.append(self._first_tick_from(p['brake.fault_time'], strict=False))
        if p['brake.command_timeout'] > 0.0:
            ends.append(self._first_tick_from(self.brake.time + p['brake.command_timeout'],
                                              strict=True))
        k_end = min(k for k in ends if k > self.k)
        try:
            arrived = self.sim.step_to(k_end * self.dt, self.command(),
                                       stop_at_arrival=p['sim.stop_on_arrival'],
                                       ticks=k_end - self.k)
        except IntegrationError as exc:
            self.fail(str(exc))
            raise
        # The ticks the stretch stands for: stopped at the arrival, the tick that holds it.
        self.k = min(k_end, self._first_tick_from(self.sim.t, strict=False)) if arrived \
            else k_end
        self._check_stop(arrived)

    def reset(self) -> None:
        """Start again at t = 0 with the pending parameters (raises before anything changes)."""
        pending = self._pending
        self.sim.reset(pending)
        self._start(pending)

    def summary(self) -> dict:
        """Return the simulator's summary, with the steps taken and why the run ended."""
        s = self.sim.summary()
        s['steps'] = self.k
        s['stop_reason'] = self.stop_reason
        return s


def run(params: Params, duration: float, rate: float, stop_on_arrival: bool = False,
        brake: Controller | None = None, on_sample: Callable[[Simulator], None] | None = None,
        ticks: bool = False) -> Simulator:
    """Run headless for ``duration`` s at ``rate`` ticks per second; return the simulator.

    A convenience over :class:`Run` for scripts and tests: ``brake(t, sim)`` gives the
    command for each tick (default 0 N); ``on_sample(sim)`` sees the start and every tick;
    ``ticks`` steps tick by tick even when neither is given (:meth:`Run.run_to_end`).
    """
    params = params.replace({'sim.duration': duration, 'sim.rate': rate,
                             'sim.stop_on_arrival': stop_on_arrival,
                             'sim.stop_at_position': 0.0})
    r = Run(params, controller=brake)
    r.run_to_end(None if on_sample is None else lambda r: on_sample(r.sim), ticks=ticks)
    return r.sim
