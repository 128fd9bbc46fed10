"""The ROS messages of one simulation state, filled in place from a :class:`Simulator`.

Used by the node (which publishes them) and by the headless recorder (which serialises them),
through :mod:`slide_sim.recording.emitter`, so that a live run and a headless run carry the
same bytes.  No node or DDS is needed here.

Frame: REP 103, z up; x from the upper support toward the lower one, origin at the upper
support, y lateral (0 in the planar model).  Paper coordinates map as x = a, z = -f.

Simulated time t = 0 is stamped ``SIM_EPOCH_NS`` (1 s) of ROS time, because a ROS time of 0
reads as "unset" (tf2, message_filters and ``use_sim_time`` nodes wait for a non-zero clock).
"""


from builtin_interfaces.msg import Time
from geometry_msgs.msg import (
    AccelStamped,
    PoseStamped,
    TwistStamped,
    Vector3Stamped,
    WrenchStamped,
)
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from slide_sim.core import devices as dev
from slide_sim.core import readout as ro
from slide_sim.core.units import stamp_ns
from slide_sim.messages.topics import STATE_TOPICS


def _set_vector(msg, xyz) -> None:
    msg.x, msg.y, msg.z = xyz


def _set_quaternion(msg, xyzw) -> None:
    msg.x, msg.y, msg.z, msg.w = xyzw


class StateMessages:
    """Preallocated state messages, refilled by :meth:`fill` each step.

    * ``trolley/pose``: the attachment point; orientation pitched along the path tangent
      (the normal of the ellipse is the cable force direction), x axis toward the lower support.
    * ``trolley/twist``: its velocity in ``frame_id`` (angular part zero).
    * ``payload/pose``: the body's centre of mass; orientation = the pendulum rotation (its
      -z axis points from the attachment to the centre of mass).
    * ``payload/twist``: the centre of mass velocity; angular = the pendulum's rotation rate
      (world frame; angular.y = -dtheta/dt in the planar model).
    * ``cable/tension`` (N), ``pendulum/angle`` (rad), ``brake/force`` (N, as applied).
    * ``anchors/upper/wrench``, ``anchors/lower/wrench``: the cable's force on each support
      (world frame; torque zero).
    * ``rider/acceleration``: the body's centre of mass acceleration (world frame, m/s^2).
    * ``devices/state`` (sensor_msgs/JointState): one entry per enabled braking device, by
      name; ``position`` = stroke used (m; the end stop: its penetration), ``effort`` = the
      device's force on the trolley along x (N; negative brakes toward the upper support),
      ``velocity`` = the power it dissipates (W).
    * ``wind`` (geometry_msgs/Vector3Stamped): the wind the rider meets now, world frame, m/s.

    ``items`` pairs each topic of ``STATE_TOPICS`` with its message, in the table's order.
    ``rider`` is whose state these messages carry on a line of several riders (0: the first,
    or the only one): :meth:`read` and :meth:`slots` read that rider's read-out.
    """

    def __init__(self, frame_id: str, rider: int = 0):
        self.rider = rider
        self.clock = Clock()
        self.trolley_pose = PoseStamped()
        self.trolley_twist = TwistStamped()
        self.payload_pose = PoseStamped()
        self.payload_twist = TwistStamped()
        self.tension = Float64()
        self.angle = Float64()
        self.brake = Float64()
        self.anchor_upper = WrenchStamped()
        self.anchor_lower = WrenchStamped()
        self.rider_acceleration = AccelStamped()
        self.devices = JointState()
        self.wind = Vector3Stamped()
        self._stamp = Time()
        for msg in (self.trolley_pose, self.trolley_twist, self.payload_pose,
                    self.payload_twist, self.anchor_upper, self.anchor_lower,
                    self.rider_acceleration, self.devices, self.wind):
            msg.header.frame_id = frame_id
        self._device_names: tuple[str, ...] | None = None
        self._slots: dict | None = None
        self.items = tuple((t.name, getattr(self, t.state)) for t in STATE_TOPICS)

    def read(self, sim) -> dict:
        """Return every state message's numbers now, as plain values (no message objects).

        Keyed by the ``StateMessages`` attribute of each topic (``Topic.state``): the float
        fields in message order (a pose's position then orientation, a twist's linear then
        angular, ...); ``clock`` is ``(sec, nanosec)``, ``devices`` ``(names, position,
        velocity, effort)``; plus ``ns``, the stamp.  From the simulator's one read-out
        (:meth:`Simulator.readout`) through :meth:`slots`, which the encoder's template
        (``cdr.Template.of_step``) is built from too, so both carry the same numbers; and
        :meth:`set_values` fills the message objects from these.
        """
        out = sim.readout(self.rider) if self.rider else sim.readout()
        return self.values_from(out, stamp_ns(sim.t), self.slots(sim))

    def slots(self, sim) -> dict:
        """Where each value of :meth:`read` comes from: the read-out slots (``readout.O_*``).

        The same keys and shapes as :meth:`read`'s values (``devices``: ``(names, stroke
        slots, power slots, force slots)``; ``clock`` has none: it is the stamp). Fixed for
        a run: the enabled devices do not change within one.
        """
        if self._slots is not None:
            return self._slots
        if self._device_names is None:
            readings = (sim.device_readings(self.rider) if self.rider
                        else sim.device_readings())
            self._device_names = tuple(n for n, r in readings.items() if r.enabled)
            self.devices.name = list(self._device_names)
        rows = [dev.DEVICE_NAMES.index(n) for n in self._device_names]
        zero3 = (ro.O_ZERO,) * 3
        self._slots = {
            'clock': (),
            'trolley_pose': _run(ro.O_TROLLEY_POS, 3) + _run(ro.O_TROLLEY_Q, 4),
            'trolley_twist': _run(ro.O_TROLLEY_VEL, 3) + zero3,
            'payload_pose': _run(ro.O_BODY_POS, 3) + _run(ro.O_BODY_Q, 4),
            'payload_twist': _run(ro.O_BODY_VEL, 3) + _run(ro.O_BODY_OMEGA, 3),
            'tension': (ro.O_TENSION,),
            'angle': (ro.O_SWING,),
            'brake': (ro.O_BRAKE,),
            'anchor_upper': _run(ro.O_UPPER, 3) + zero3,
            'anchor_lower': _run(ro.O_LOWER, 3) + zero3,
            'rider_acceleration': _run(ro.O_ACCEL, 3) + zero3,
            'devices': (self._device_names,
                        *(tuple(ro.O_DEVICES + 3 * r + c for r in rows) for c in range(3))),
            'wind': _run(ro.O_WIND, 3),
        }
        return self._slots

    @staticmethod
    def values_from(out, ns: int, slots: dict) -> dict:
        """Return :meth:`read`'s values from a read-out array ``out`` stamped ``ns``."""
        x = out.tolist()
        v = {key: tuple(x[i] for i in where) for key, where in slots.items()
             if key not in ('clock', 'devices')}
        names, *columns = slots['devices']
        v['devices'] = (names, *([x[i] for i in where] for where in columns))
        v['ns'] = ns
        v['clock'] = divmod(ns, 1_000_000_000)
        return v

    def set_values(self, v: dict) -> int:
        """Fill the message objects from :meth:`read`'s values; return the stamp in ns."""
        stamp = self._stamp
        stamp.sec, stamp.nanosec = v['clock']
        self.clock.clock = stamp
        for msg, values in ((self.trolley_pose, v['trolley_pose']),
                            (self.payload_pose, v['payload_pose'])):
            msg.header.stamp = stamp
            _set_vector(msg.pose.position, values[:3])
            _set_quaternion(msg.pose.orientation, values[3:])
        for msg, values in ((self.trolley_twist, v['trolley_twist']),
                            (self.payload_twist, v['payload_twist'])):
            msg.header.stamp = stamp
            _set_vector(msg.twist.linear, values[:3])
            _set_vector(msg.twist.angular, values[3:])
        self.tension.data, = v['tension']
        self.angle.data, = v['angle']
        self.brake.data, = v['brake']
        for msg, values in ((self.anchor_upper, v['anchor_upper']),
                            (self.anchor_lower, v['anchor_lower'])):
            msg.header.stamp = stamp
            _set_vector(msg.wrench.force, values[:3])
        accel = self.rider_acceleration
        accel.header.stamp = stamp
        _set_vector(accel.accel.linear, v['rider_acceleration'][:3])
        self.wind.header.stamp = stamp
        _set_vector(self.wind.vector, v['wind'])
        devices = self.devices
        devices.header.stamp = stamp
        names, position, velocity, effort = v['devices']
        if self._device_names is None:  # values read by another instance (the faulted copy)
            self._device_names = tuple(names)
            devices.name = list(names)
        if self._device_names:
            devices.position, devices.velocity, devices.effort = position, velocity, effort
        return v['ns']

    def fill(self, sim) -> int:
        """Fill every message from ``sim``'s current state; return the stamp in ns."""
        return self.set_values(self.read(sim))


def _run(first: int, n: int) -> tuple[int, ...]:
    return tuple(range(first, first + n))


# The state topics that carry the motion, first in ``STATE_TOPICS`` (``Topic.state`` names):
# /clock and the trolley's and the body's pose and twist: the emitter hands their bytes on
# first, to a lockstep controller in another process.
MOTION = ('clock', 'trolley_pose', 'trolley_twist', 'payload_pose', 'payload_twist')
if tuple(t.state for t in STATE_TOPICS[:len(MOTION)]) != MOTION:  # pragma: no cover
    raise ImportError('messages.topics: the motion topics must come first in STATE_TOPICS')


# The state fields a controller reads, and their units (which fault noise applies: see
# core.faults.NOISE_BY_UNIT): trolley and body positions and velocities, the swing.
OBSERVED_UNITS = ('m', 'm', 'm/s', 'm/s', 'm', 'm', 'm/s', 'm/s', 'rad', 'rad/s')


def observed_values(state: StateMessages) -> tuple[float, ...]:
    """Return the fields of ``OBSERVED_UNITS`` from filled state messages, in that order."""
    tp, tt = state.trolley_pose.pose.position, state.trolley_twist.twist.linear
    bp, bt = state.payload_pose.pose.position, state.payload_twist.twist
    return (tp.x, tp.z, tt.x, tt.z, bp.x, bp.z, bt.linear.x, bt.linear.z, state.angle.data,
            bt.angular.y)


def set_observed_values(state: StateMessages, values) -> None:
    """Write values in the order of ``OBSERVED_UNITS`` into filled state messages."""
    tp, tt = state.trolley_pose.pose.position, state.trolley_twist.twist.linear
    bp, bt = state.payload_pose.pose.position, state.payload_twist.twist
    (tp.x, tp.z, tt.x, tt.z, bp.x, bp.z, bt.linear.x, bt.linear.z, state.angle.data,
     bt.angular.y) = (float(v) for v in values)
