"""The MarkerArray of a state: supports, cable, trolley, hanger and body, for RViz and Foxglove."""

from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

MARKER_RATE = 10.0  # Hz of simulated time at which markers are published (and recorded)


class CableMarkers:
    """A MarkerArray of the supports, the cable, and each rider's trolley, hanger and body.

    The cable is the straight segments of a massless cable (from the upper support through
    every trolley, in their order along the line, to the lower one), or, for a cable with
    weight, the catenary of every segment as a polyline (``Simulator.cable_shape``).
    Markers (ns, id): ``supports`` 0, ``cable`` 1, then per rider i ``trolley`` 2 + 3i,
    ``body`` 3 + 3i, ``hanger`` 4 + 3i (one rider: 2, 3, 4).
    """

    SHAPE_POINTS = 24  # per segment, for a cable with weight

    def __init__(self, frame_id: str, sim, riders: int = 1):
        self._sim = sim
        self.riders = riders
        # Steps between two marker arrays (sim.rate applies on reset: fixed for a run).
        self.every = max(1, int(round(sim.params['sim.rate'] / MARKER_RATE)))
        span, h = sim.span, sim.height_difference
        self.array = MarkerArray()
        kinds = [('supports', Marker.SPHERE_LIST, (0.6, 0.6, 0.6), 1.0),
                 ('cable', Marker.LINE_STRIP, (0.9, 0.9, 0.2), 0.05)]
        kinds += [('trolley', Marker.CUBE, (0.2, 0.4, 1.0), 0.4),
                  ('body', Marker.SPHERE, (1.0, 0.3, 0.2), 0.6),
                  ('hanger', Marker.LINE_STRIP, (0.8, 0.8, 0.8), 0.03)] * riders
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
        supports, cable = self.array.markers[:2]
        supports.points = [Point(x=0.0, y=0.0, z=0.0), Point(x=span, y=0.0, z=-h)]
        # The massless cable's bends: the trolley itself (one rider), or one point per
        # trolley, given the trolleys' positions in their order along the line (several).
        self.knots = [Point() for _ in range(riders)] if riders > 1 else []
        cable.points = [Point(x=0.0), *(self.knots or [Point()]), Point(x=span, z=-h)]
        for r in range(riders):
            self.array.markers[4 + 3 * r].points = [Point(), Point()]

    def fill(self, state, knots: bool = True) -> MarkerArray:
        """Move the markers to the state just filled into ``state``.

        ``state`` is the :class:`slide_sim.messages.state.StateMessages` of the one rider, or
        a sequence of them, one per rider. ``knots`` False leaves the massless cable's bends
        of several riders as they are (a template patches them).
        """
        states = [state] if self.riders == 1 and not isinstance(state, (list, tuple)) \
            else list(state)
        stamp = states[0].trolley_pose.header.stamp
        supports, cable = self.array.markers[:2]
        for m in self.array.markers:
            m.header.stamp = stamp
        if self._sim.cable_has_weight:
            cable.points = [Point(x=float(x), y=float(y), z=float(z))
                            for x, y, z in self._sim.cable_shape(self.SHAPE_POINTS)]
        elif self.riders == 1:
            cable.points = [cable.points[0], states[0].trolley_pose.pose.position,
                            cable.points[-1]]
        else:
            if knots:
                along = sorted((s.trolley_pose.pose.position for s in states),
                               key=lambda p: p.x)
                for knot, p in zip(self.knots, along, strict=True):
                    knot.x, knot.y, knot.z = p.x, p.y, p.z
            cable.points = [cable.points[0], *self.knots, cable.points[-1]]
        for r, s in enumerate(states):
            box, ball, hanger = self.array.markers[2 + 3 * r:5 + 3 * r]
            trolley, body = s.trolley_pose.pose, s.payload_pose.pose
            box.pose = trolley
            ball.pose = body
            hanger.points = [trolley.position, body.position]
        return self.array
