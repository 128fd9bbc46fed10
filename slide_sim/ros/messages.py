"""The ROS messages of one simulation state, filled in place from a :class:`Simulator`.

Used by the node (which publishes them) and by the headless recorder (which serialises them),
so that a live run and a headless run carry the same bytes.  No node or DDS is needed here.

Frame: REP 103, z up; x from the upper support toward the lower one, origin at the upper
support, y lateral (0 in the planar model).  Paper coordinates map as x = a, z = -f.

Simulated time t = 0 is stamped ``SIM_EPOCH_NS`` (1 s) of ROS time, because a ROS time of 0
reads as "unset" (tf2, message_filters and ``use_sim_time`` nodes wait for a non-zero clock).
"""

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PoseStamped, TwistStamped
from rosgraph_msgs.msg import Clock
from std_msgs.msg import ColorRGBA, Float64
from visualization_msgs.msg import Marker, MarkerArray

from slide_sim.core import dynamics as dyn

SIM_EPOCH_NS = 1_000_000_000
MARKER_RATE = 10.0  # Hz of simulated time at which markers are published (and recorded)

# Relative names, so a namespace applies; /clock is global by ROS convention.
CLOCK = '/clock'
TROLLEY_POSE = 'trolley/pose'
TROLLEY_TWIST = 'trolley/twist'
PAYLOAD_POSE = 'payload/pose'
PAYLOAD_TWIST = 'payload/twist'
CABLE_TENSION = 'cable/tension'
PENDULUM_ANGLE = 'pendulum/angle'
BRAKE_FORCE = 'brake/force'
BRAKE_COMMAND = 'brake/command'
MARKERS = 'markers'
DIAGNOSTICS = '/diagnostics'

STATE_TOPICS = (
    (CLOCK, Clock), (TROLLEY_POSE, PoseStamped), (TROLLEY_TWIST, TwistStamped),
    (PAYLOAD_POSE, PoseStamped), (PAYLOAD_TWIST, TwistStamped), (CABLE_TENSION, Float64),
    (PENDULUM_ANGLE, Float64), (BRAKE_FORCE, Float64),
)


def stamp_ns(t: float) -> int:
    """Return the ROS time in ns of simulated time ``t`` (s)."""
    return SIM_EPOCH_NS + int(round(t * 1e9))


def sim_time(ns: int) -> float:
    """Return the simulated time (s) of a ROS time in ns."""
    return (ns - SIM_EPOCH_NS) * 1e-9


def _set_pitch(quaternion, angle: float) -> None:
    """Rotation by ``angle`` about +y (x toward -z for a positive angle)."""
    quaternion.x = 0.0
    quaternion.y = math.sin(0.5 * angle)
    quaternion.z = 0.0
    quaternion.w = math.cos(0.5 * angle)


class StateMessages:
    """Preallocated state messages, refilled by :meth:`fill` each step.

    * ``trolley/pose``: the attachment point; orientation pitched along the path tangent
      (the normal of the ellipse is the cable force direction), x axis toward the lower support.
    * ``trolley/twist``: its velocity in ``frame_id`` (angular part zero).
    * ``payload/pose``: the body's centre of mass; orientation = the pendulum rotation (its
      -z axis points from the attachment to the centre of mass).
    * ``payload/twist``: the centre of mass velocity; angular.y = -dtheta/dt.
    * ``cable/tension`` (N), ``pendulum/angle`` (rad), ``brake/force`` (N, as applied).
    """

    def __init__(self, frame_id: str):
        self.clock = Clock()
        self.trolley_pose = PoseStamped()
        self.trolley_twist = TwistStamped()
        self.payload_pose = PoseStamped()
        self.payload_twist = TwistStamped()
        self.tension = Float64()
        self.angle = Float64()
        self.brake = Float64()
        self._stamp = Time()
        for msg in (self.trolley_pose, self.trolley_twist, self.payload_pose,
                    self.payload_twist):
            msg.header.frame_id = frame_id
        self.items = (
            (CLOCK, self.clock), (TROLLEY_POSE, self.trolley_pose),
            (TROLLEY_TWIST, self.trolley_twist), (PAYLOAD_POSE, self.payload_pose),
            (PAYLOAD_TWIST, self.payload_twist),
            (CABLE_TENSION, self.tension), (PENDULUM_ANGLE, self.angle),
            (BRAKE_FORCE, self.brake),
        )

    def fill(self, sim) -> int:
        """Fill every message from ``sim``'s current state; return the stamp in ns."""
        ns = stamp_ns(sim.t)
        stamp = self._stamp
        stamp.sec, stamp.nanosec = divmod(ns, 1_000_000_000)
        y = sim.y
        P = sim.packed
        a, f, th = float(y[dyn.Y_A]), float(y[dyn.Y_F]), float(y[dyn.Y_TH])
        u, v = float(y[dyn.Y_U]), float(y[dyn.Y_V])
        lp = float(P[dyn.P_LP])

        self.clock.clock = stamp
        pose = self.trolley_pose
        pose.header.stamp = stamp
        pose.pose.position.x = a
        pose.pose.position.z = -f
        # Path tangent: perpendicular to the cable force, i.e. to e1 + e2, pointing toward +a.
        span, h = float(P[dyn.P_SPAN]), float(P[dyn.P_H])
        l1 = math.hypot(a, f) or 1.0
        l2 = math.hypot(span - a, h - f) or 1.0
        na, nf = -a / l1 + (span - a) / l2, -f / l1 + (h - f) / l2
        if abs(na) + abs(nf) < 1e-12:
            ta, tf = span, h  # on the straight chord the two unit vectors cancel
        else:
            ta, tf = (nf, -na) if nf >= 0.0 else (-nf, na)
        _set_pitch(pose.pose.orientation, math.atan2(tf, ta))

        twist = self.trolley_twist
        twist.header.stamp = stamp
        twist.twist.linear.x = u
        twist.twist.linear.z = -v

        body = self.payload_pose
        body.header.stamp = stamp
        body.pose.position.x = a + lp * math.sin(th)
        body.pose.position.z = -(f + lp * math.cos(th))
        _set_pitch(body.pose.orientation, -th)

        # Body centre of mass velocity, and the pendulum's rotation rate about +y (-omega):
        # together with the poses this is the whole state, so a recording holds it exactly.
        om = float(y[dyn.Y_W])
        body_twist = self.payload_twist
        body_twist.header.stamp = stamp
        body_twist.twist.linear.x = u + lp * math.cos(th) * om
        body_twist.twist.linear.z = -(v - lp * math.sin(th) * om)
        body_twist.twist.angular.y = -om

        self.tension.data = sim.tension
        self.angle.data = th
        self.brake.data = sim.brake_force
        return ns


class CableMarkers:
    """A MarkerArray of the supports, the two cable segments, the trolley and the body."""

    def __init__(self, frame_id: str, P):
        span, h = float(P[dyn.P_SPAN]), float(P[dyn.P_H])
        self.array = MarkerArray()
        kinds = (('supports', Marker.SPHERE_LIST, (0.6, 0.6, 0.6), 1.0),
                 ('cable', Marker.LINE_STRIP, (0.9, 0.9, 0.2), 0.05),
                 ('trolley', Marker.CUBE, (0.2, 0.4, 1.0), 0.4),
                 ('body', Marker.SPHERE, (1.0, 0.3, 0.2), 0.6),
                 ('hanger', Marker.LINE_STRIP, (0.8, 0.8, 0.8), 0.03))
        for ident, (ns, kind, rgb, size) in enumerate(kinds):
            m = Marker()
            m.header.frame_id = frame_id
            m.ns = ns
            m.id = ident
            m.type = kind
            m.action = Marker.ADD
            m.pose.orientation.w = 1.0
            m.scale.x = m.scale.y = m.scale.z = size
            m.color = ColorRGBA(r=rgb[0], g=rgb[1], b=rgb[2], a=1.0)
            self.array.markers.append(m)
        supports, cable, _, _, hanger = self.array.markers
        supports.points = [Point(x=0.0, y=0.0, z=0.0), Point(x=span, y=0.0, z=-h)]
        cable.points = [Point(x=0.0), Point(), Point(x=span, z=-h)]
        hanger.points = [Point(), Point()]

    def fill(self, state: StateMessages) -> MarkerArray:
        """Move the markers to the state just filled into ``state``."""
        stamp = state.trolley_pose.header.stamp
        trolley = state.trolley_pose.pose
        body = state.payload_pose.pose
        supports, cable, box, ball, hanger = self.array.markers
        for m in self.array.markers:
            m.header.stamp = stamp
        cable.points[1] = trolley.position
        box.pose = trolley
        ball.pose = body
        hanger.points = [trolley.position, body.position]
        return self.array
