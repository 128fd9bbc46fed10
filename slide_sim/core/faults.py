"""Faults a brake controller must survive: noisy and late state, late and lost commands.

They sit between the simulation's truth and the controller and never touch the truth: the run
loop records the true state and applies the true (received) command, and only what is
published to, or taken from, the controller passes through these filters.  Both are seeded
from ``faults.seed`` with their own stream, so a lockstep run repeats bit for bit:

>>> state = StateFaults(noise_std=[0.0, 0.1], delay_steps=1, seed=3)
>>> state.observe([1.0, 2.0])[0]  # nothing older yet: the first sample itself (noise 0 here)
1.0
>>> command = CommandFaults(delay_steps=0, drop_rate=0.0, seed=3)
>>> command.receive(120.0)
120.0

Parameters (declaration table, group ``faults``): ``faults.seed``, ``faults.position_noise``
(m), ``faults.velocity_noise`` (m/s), ``faults.angle_noise`` (rad), ``faults.state_delay_steps``,
``faults.command_delay_steps``, ``faults.command_drop_rate``.
"""

from collections import deque
from typing import Any, Mapping, Sequence

import numpy as np

from slide_sim.core.params import SPECS

FAULT_NAMES = tuple(s.name for s in SPECS if s.group == 'faults')
# Which noise parameter applies to a value, by its unit (see StateFaults.from_params).
NOISE_BY_UNIT = {'m': 'faults.position_noise', 'm/s': 'faults.velocity_noise',
                 'rad': 'faults.angle_noise', 'rad/s': 'faults.angle_noise'}
# Sub-streams of the seed, so that the state and the command draw independently.
_STATE_STREAM, _COMMAND_STREAM = 0, 1


def active_faults(params: Mapping[str, Any]) -> dict[str, Any]:
    """Return the fault parameters that differ from their defaults (empty: no faults on).

    The seed is included whenever another fault is on, since it determines the noise.
    """
    by_name = {s.name: s for s in SPECS}
    on = {n: params[n] for n in FAULT_NAMES
          if n != 'faults.seed' and params[n] != by_name[n].default}
    if on:
        on['faults.seed'] = params['faults.seed']
    return on


class StateFaults:
    """The state a controller sees: the truth ``delay_steps`` samples ago plus Gaussian noise.

    ``observe(values)`` takes this step's true values (any sequence of floats, in a fixed
    order) and returns what the controller sees now, a new array; the input is not changed.
    Until ``delay_steps`` samples exist, the oldest one is repeated (a sensor that has just
    started reports its first reading).  ``noise_std`` is one standard deviation per value.
    """

    def __init__(self, noise_std: Sequence[float], delay_steps: int = 0, seed: int = 0):
        self.noise_std = np.asarray(noise_std, dtype=float)
        if self.noise_std.ndim != 1 or np.any(self.noise_std < 0.0) \
                or not np.all(np.isfinite(self.noise_std)):
            raise ValueError(f'noise_std = {noise_std!r}: allowed is a list of finite '
                             'standard deviations >= 0, one per value')
        if delay_steps < 0:
            raise ValueError(f'delay_steps = {delay_steps!r}: allowed is an integer >= 0')
        self.delay_steps = int(delay_steps)
        self._rng = np.random.default_rng([seed, _STATE_STREAM])
        self._queue: deque = deque(maxlen=self.delay_steps + 1)
        self._noisy = bool(np.any(self.noise_std > 0.0))

    @classmethod
    def from_params(cls, params: Mapping[str, Any], units: Sequence[str]) -> 'StateFaults':
        """Build from the ``faults.*`` parameters; ``units[i]`` picks value i's noise.

        A value whose unit is not in ``NOISE_BY_UNIT`` (a force, a time) gets no noise.
        """
        std = [params[NOISE_BY_UNIT[u]] if u in NOISE_BY_UNIT else 0.0 for u in units]
        return cls(std, params['faults.state_delay_steps'], params['faults.seed'])

    @property
    def enabled(self) -> bool:
        """Whether this filter changes anything (False: observe returns the input)."""
        return self._noisy or self.delay_steps > 0

    def observe(self, values: Sequence[float]) -> np.ndarray:
        """Return what the controller sees this step, given this step's true ``values``."""
        now = np.array(values, dtype=float)
        if now.shape != self.noise_std.shape:
            raise ValueError(f'{now.size} values given, {self.noise_std.size} expected (one '
                             'per noise standard deviation)')
        self._queue.append(now)
        seen = self._queue[0].copy()
        if self._noisy:
            seen += self._rng.standard_normal(seen.size) * self.noise_std
        return seen


class CommandFaults:
    """The brake command as it arrives: lost with probability ``drop_rate``, ``delay_steps`` late.

    ``receive(command)`` is called once per step with the command the controller sent this
    step (or None when it sent none) and returns the command that takes effect now, or None
    when none arrives this step (the run loop then keeps the last one, and its stale-command
    policy applies).  A dropped command never arrives.  One random number is drawn per call,
    whatever the rate, so the stream does not depend on how many commands were dropped.
    """

    def __init__(self, delay_steps: int = 0, drop_rate: float = 0.0, seed: int = 0):
        if delay_steps < 0:
            raise ValueError(f'delay_steps = {delay_steps!r}: allowed is an integer >= 0')
        if not 0.0 <= drop_rate <= 1.0:
            raise ValueError(f'drop_rate = {drop_rate!r}: allowed is a probability in [0, 1]')
        self.delay_steps = int(delay_steps)
        self.drop_rate = float(drop_rate)
        self._rng = np.random.default_rng([seed, _COMMAND_STREAM])
        self._queue: deque = deque([None] * self.delay_steps)
        self.dropped = 0

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> 'CommandFaults':
        """Build from the ``faults.*`` parameters."""
        return cls(params['faults.command_delay_steps'], params['faults.command_drop_rate'],
                   params['faults.seed'])

    @property
    def enabled(self) -> bool:
        """Whether this filter changes anything (False: receive returns the input)."""
        return self.delay_steps > 0 or self.drop_rate > 0.0

    def receive(self, command: float | None) -> float | None:
        """Return the command that arrives this step (None: none arrives)."""
        draw = self._rng.random()
        if command is not None and draw < self.drop_rate:
            self.dropped += 1
            command = None
        self._queue.append(command)
        return self._queue.popleft()
