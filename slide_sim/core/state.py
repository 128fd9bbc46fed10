"""The simulator's state read by name: the kernel's array layout stays inside the core.

:class:`State` is a live, read-only view over a :class:`slide_sim.core.simulator.Simulator`:
its properties read the packed arrays at the moment they are asked, so holding one costs
nothing per step.  Outside ``slide_sim/core`` nothing indexes ``y``, ``P`` or ``U``.

================  =======  =============================================================
name              unit     meaning (paper coordinates: a along the span, f downward)
================  =======  =============================================================
t                 s        simulated time since the last reset
a, f              m        trolley (attachment point) position
theta             rad      pendulum angle from the downward vertical (+ toward +a)
u, v              m/s      trolley velocity (a', f')
omega             rad/s    pendulum angular velocity
work              J        work done against non-conservative forces since the reset
body_a, body_f    m        body centre of mass position
body_u, body_v    m/s      body centre of mass velocity
speed             m/s      trolley speed |(u, v)|
body_speed        m/s      body centre of mass speed
tension           N        cable tension now
brake_force       N        brake force the actuator applies now (after clamp and lag)
================  =======  =============================================================

The ROS frame (REP 103, z up) is x = a, y = 0, z = -f: ``x``, ``z``, ``vx``, ``vz`` and
``body_x``, ``body_z``, ``body_vx``, ``body_vz`` give it directly.
"""

import math
from typing import NamedTuple

import numpy as np

from slide_sim.core import dynamics as dyn
from slide_sim.core import readout


class State:
    """A named, read-only view of a simulator's current state; see the module docstring."""

    __slots__ = ('_sim',)

    def __init__(self, sim):
        self._sim = sim

    # The arrays are read through the simulator each time, since reset() replaces them.
    @property
    def t(self) -> float:
        return self._sim.t

    @property
    def a(self) -> float:
        return float(self._sim._y[dyn.Y_A])

    @property
    def f(self) -> float:
        return float(self._sim._y[dyn.Y_F])

    @property
    def theta(self) -> float:
        return float(self._sim._y[dyn.Y_TH])

    @property
    def u(self) -> float:
        return float(self._sim._y[dyn.Y_U])

    @property
    def v(self) -> float:
        return float(self._sim._y[dyn.Y_V])

    @property
    def omega(self) -> float:
        return float(self._sim._y[dyn.Y_OM])

    @property
    def work(self) -> float:
        return float(self._sim._y[dyn.Y_WORK])

    @property
    def pendulum_length(self) -> float:
        return float(self._sim._P[dyn.P_LP])

    @property
    def body_a(self) -> float:
        return self.a + self.pendulum_length * math.sin(self.theta)

    @property
    def body_f(self) -> float:
        return self.f + self.pendulum_length * math.cos(self.theta)

    @property
    def body_u(self) -> float:
        return body_velocity(self.u, self.v, self.theta, self.omega, self.pendulum_length)[0]

    @property
    def body_v(self) -> float:
        return body_velocity(self.u, self.v, self.theta, self.omega, self.pendulum_length)[1]

    @property
    def speed(self) -> float:
        return math.hypot(self.u, self.v)

    @property
    def body_speed(self) -> float:
        return math.hypot(*body_velocity(self.u, self.v, self.theta, self.omega,
                                         self.pendulum_length))

    @property
    def tension(self) -> float:
        return self._sim.tension

    @property
    def brake_force(self) -> float:
        return self._sim.brake_force

    # --- the ROS frame (REP 103, z up) -------------------------------------------------
    # Read straight, not through a, u and v: a controller reads these every tick.
    @property
    def x(self) -> float:
        return float(self._sim._y[dyn.Y_A])

    @property
    def z(self) -> float:
        return -float(self._sim._y[dyn.Y_F])

    @property
    def vx(self) -> float:
        return float(self._sim._y[dyn.Y_U])

    @property
    def vz(self) -> float:
        return -float(self._sim._y[dyn.Y_V])

    @property
    def body_x(self) -> float:
        return self.body_a

    @property
    def body_z(self) -> float:
        return -self.body_f

    @property
    def body_vx(self) -> float:
        return self.body_u

    @property
    def body_vz(self) -> float:
        return -self.body_v

    def kinematics(self) -> tuple[float, ...]:
        """Return ``(a, f, theta, u, v, omega, body_a, body_f, body_u, body_v)`` in one read.

        The per-step publishers need all of them; one call costs a fraction of ten property
        reads.
        """
        y = self._sim._y
        lp = float(self._sim._P[dyn.P_LP])
        a, f, th = float(y[dyn.Y_A]), float(y[dyn.Y_F]), float(y[dyn.Y_TH])
        u, v, om = float(y[dyn.Y_U]), float(y[dyn.Y_V]), float(y[dyn.Y_OM])
        bu, bv = body_velocity(u, v, th, om, lp)
        return (a, f, th, u, v, om, a + lp * math.sin(th), f + lp * math.cos(th), bu, bv)

    def world(self) -> 'World':
        """Return the state in the ROS world frame, positions and velocities as 3-vectors.

        The one place outside the kernels that knows the state layout: messages, tf, markers
        and the tools read this (or the named properties above), so that a lateral degree of
        freedom is a change of the core, not of every reader.
        """
        return world_state(self)

    def as_dict(self) -> dict[str, float]:
        """Every named quantity of the table above, as plain floats."""
        return {name: getattr(self, name) for name in NAMES}


NAMES = ('t', 'a', 'f', 'theta', 'u', 'v', 'omega', 'work', 'body_a', 'body_f', 'body_u',
         'body_v', 'speed', 'body_speed', 'tension', 'brake_force')


def body_velocity(u: float, v: float, theta: float, omega: float, lp: float
                  ) -> tuple[float, float]:
    """Velocity (a', f') of the body's centre of mass: the trolley's plus the swing's.

    The one definition outside the jitted kernels (which inline the same two lines).
    """
    return u + lp * math.cos(theta) * omega, v - lp * math.sin(theta) * omega


class World(NamedTuple):
    """The state in the ROS world frame (REP 103: x toward the lower support, z up), by body.

    Vectors are ``(x, y, z)`` tuples, quaternions ``(x, y, z, w)``.  The trolley's orientation
    has its x axis along the path tangent (toward the lower support), the body's rotates its
    -z axis onto the hanger (from the attachment to the centre of mass); the body's angular
    velocity is that rotation's rate, world frame.
    """

    t: float
    trolley_position: tuple[float, float, float]
    trolley_velocity: tuple[float, float, float]
    trolley_orientation: tuple[float, float, float, float]
    body_position: tuple[float, float, float]
    body_velocity: tuple[float, float, float]
    body_orientation: tuple[float, float, float, float]
    body_angular_velocity: tuple[float, float, float]
    swing_angle: float            # theta, rad: along the line (unwrapped)
    lateral_angle: float          # rad: across the line (0 in the planar model)


def world_state(state: 'State') -> World:
    """Return ``state`` in the world frame (:class:`World`); see ``State.world``.

    Computed by :func:`slide_sim.core.readout.world_values`, the one definition the
    per-step messages are read with too.
    """
    sim = state._sim
    out = np.empty(readout.N_WORLD)
    readout.world_values(sim._y, sim._P, out)
    v = out.tolist()
    return World(state.t, *(tuple(v[o:o + n]) for o, n in readout.WORLD_VECTORS),
                 v[readout.O_SWING], v[readout.O_LATERAL])
