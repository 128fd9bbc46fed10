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

from slide_sim.core import dynamics as dyn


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


def path_pitch(a: float, f: float, span: float, h: float) -> float:
    """Pitch of the path tangent at the trolley (rad, about +y, positive nose down).

    The tangent is perpendicular to the cable force (the bisector of the two cable
    directions, the normal of the ellipse the trolley rides), pointing toward the lower
    support; on the straight chord the two unit vectors cancel and the chord gives it.
    """
    l1 = math.hypot(a, f) or 1.0
    l2 = math.hypot(span - a, h - f) or 1.0
    na, nf = -a / l1 + (span - a) / l2, -f / l1 + (h - f) / l2
    if abs(na) + abs(nf) < 1e-12:
        ta, tf = span, h
    else:
        ta, tf = (nf, -na) if nf >= 0.0 else (-nf, na)
    return math.atan2(tf, ta)


def _qmul(q1, q2):
    x1, y1, z1, w1 = q1
    x2, y2, z2, w2 = q2
    return (w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2)


def _world_3d(state: 'State') -> World:
    """Return the 3D model's state in the world frame (docs/model.md, "The line in 3D")."""
    sim = state._sim
    y = sim._y
    P = sim._P
    a, yl, f = float(y[dyn.Y_A]), float(y[dyn.Y_Y]), float(y[dyn.Y_F])
    th, ph = float(y[dyn.Y_TH]), float(y[dyn.Y_PH])
    om, oph = float(y[dyn.Y_OM]), float(y[dyn.Y_OPH])
    lp = float(P[dyn.P_LP])
    n = dyn.hanger(th, ph)
    ub, yb, vb = (float(c) for c in dyn.body_velocity3(y, P))
    # The path tangent: the chord's direction, less its part along the cable force (the
    # normal of the spheroid the trolley rides); yaw then pitch, no roll.
    span, h = sim.span, sim.height_difference
    l1 = math.sqrt(a * a + yl * yl + f * f) or 1.0
    l2 = math.sqrt((span - a) ** 2 + yl * yl + (h - f) ** 2) or 1.0
    nx, ny, nz = -a / l1 + (span - a) / l2, -yl / l1 - yl / l2, f / l1 - (h - f) / l2
    chord = math.hypot(span, h)
    cx, cy, cz = span / chord, 0.0, -h / chord
    norm = math.sqrt(nx * nx + ny * ny + nz * nz)
    if norm > 1e-12:
        nx, ny, nz = nx / norm, ny / norm, nz / norm
        dot = cx * nx + cy * ny + cz * nz
        cx, cy, cz = cx - dot * nx, cy - dot * ny, cz - dot * nz
    yaw = math.atan2(cy, cx)
    pitch = math.atan2(-cz, math.hypot(cx, cy))
    trolley_q = _qmul((0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)),
                      (0.0, math.sin(0.5 * pitch), 0.0, math.cos(0.5 * pitch)))
    # The body: R = R_y(-theta) R_x(phi) in the world frame; its rate (phi' cos theta,
    # -theta', phi' sin theta).
    body_q = _qmul((0.0, math.sin(0.5 * -th), 0.0, math.cos(0.5 * -th)),
                   (math.sin(0.5 * ph), 0.0, 0.0, math.cos(0.5 * ph)))
    return World(state.t, (a, yl, -f),
                 (float(y[dyn.Y_U]), float(y[dyn.Y_UY]), -float(y[dyn.Y_V])), trolley_q,
                 (a + lp * n[0], yl + lp * n[1], -(f + lp * n[2])), (ub, yb, -vb), body_q,
                 (oph * math.cos(th), -om, oph * math.sin(th)), th, ph)


def world_state(state: 'State') -> World:
    """Return ``state`` in the world frame (:class:`World`); see ``State.world``."""
    sim = state._sim
    if sim.lateral:
        return _world_3d(state)
    a, f, th, u, v, om, ba, bf, bu, bv = state.kinematics()
    pitch = path_pitch(a, f, sim.span, sim.height_difference)
    # Rotations about +y by an angle alpha are (0, sin(alpha / 2), 0, cos(alpha / 2)); the
    # body's is by -theta (theta > 0 swings toward +x, i.e. its -z axis toward +x).
    return World(state.t, (a, 0.0, -f), (u, 0.0, -v),
                 (0.0, math.sin(0.5 * pitch), 0.0, math.cos(0.5 * pitch)),
                 (ba, 0.0, -bf), (bu, 0.0, -bv),
                 (0.0, math.sin(0.5 * -th), 0.0, math.cos(0.5 * -th)),
                 (0.0, -om, 0.0), th, 0.0)
