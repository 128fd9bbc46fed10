"""The one table of slide_sim's topics: name, message type, QoS and per-step message.

The node's publishers, the recorder's channels and the readers all take them from here.
The names alone, for layers that load no message types, are :mod:`slide_sim.topic_names`.
"""

from dataclasses import dataclass
from typing import Callable

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import (
    AccelStamped,
    PoseStamped,
    TwistStamped,
    Vector3Stamped,
    WrenchStamped,
)
from rcl_interfaces.msg import ParameterEvent
from rclpy.qos import QoSProfile
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from visualization_msgs.msg import MarkerArray

from slide_sim.messages import qos
from slide_sim.topic_names import (
    ANCHOR_LOWER,
    ANCHOR_UPPER,
    BRAKE_COMMAND,
    BRAKE_FORCE,
    CABLE_TENSION,
    CLOCK,
    DEVICES,
    DIAGNOSTICS,
    MARKERS,
    PARAMETER_EVENTS,
    PAYLOAD_POSE,
    PAYLOAD_TWIST,
    PENDULUM_ANGLE,
    PER_RIDER,
    RIDER_ACCELERATION,
    TF,
    TROLLEY_POSE,
    TROLLEY_TWIST,
    WIND,
    rider_name,
)


@dataclass(frozen=True)
class Topic:
    """One topic of slide_sim: its name, type and QoS, and (per-step state) its message.

    ``state`` names the attribute of :class:`slide_sim.messages.state.StateMessages` that
    holds the message filled each step; topics without one are published (or received) at
    other moments.
    """

    name: str
    kind: type
    qos: Callable[[], QoSProfile]
    state: str | None = None


TOPICS: tuple[Topic, ...] = (
    Topic(CLOCK, Clock, qos.clock_qos, 'clock'),
    Topic(TROLLEY_POSE, PoseStamped, qos.state_qos, 'trolley_pose'),
    Topic(TROLLEY_TWIST, TwistStamped, qos.state_qos, 'trolley_twist'),
    Topic(PAYLOAD_POSE, PoseStamped, qos.state_qos, 'payload_pose'),
    Topic(PAYLOAD_TWIST, TwistStamped, qos.state_qos, 'payload_twist'),
    Topic(CABLE_TENSION, Float64, qos.state_qos, 'tension'),
    Topic(PENDULUM_ANGLE, Float64, qos.state_qos, 'angle'),
    Topic(BRAKE_FORCE, Float64, qos.state_qos, 'brake'),
    Topic(ANCHOR_UPPER, WrenchStamped, qos.state_qos, 'anchor_upper'),
    Topic(ANCHOR_LOWER, WrenchStamped, qos.state_qos, 'anchor_lower'),
    Topic(RIDER_ACCELERATION, AccelStamped, qos.state_qos, 'rider_acceleration'),
    Topic(DEVICES, JointState, qos.state_qos, 'devices'),
    Topic(WIND, Vector3Stamped, qos.state_qos, 'wind'),
    Topic(MARKERS, MarkerArray, qos.latched_qos),
    Topic(BRAKE_COMMAND, Float64, qos.command_qos),
    Topic(DIAGNOSTICS, DiagnosticArray, qos.diagnostics_qos),
    Topic(PARAMETER_EVENTS, ParameterEvent, qos.parameter_events_qos),
)
TOPIC_BY_NAME: dict[str, Topic] = {t.name: t for t in TOPICS}
STATE_TOPICS: tuple[Topic, ...] = tuple(t for t in TOPICS if t.state is not None)


def qos_of(name: str) -> QoSProfile:
    """Return the QoS profile of topic ``name`` (``/tf`` included, which has no message here)."""
    if name == TF:
        return qos.tf_qos()
    return TOPIC_BY_NAME[name].qos()


@dataclass(frozen=True)
class StepTopic:
    """One state message of a step on a line of ``riders``: its name, its row, whose it is.

    ``rider`` is the rider whose read-out fills it (0 for the line's topics, which every
    rider's read-out carries alike).
    """

    name: str
    topic: Topic
    rider: int


def step_topics(riders: int) -> tuple[StepTopic, ...]:
    """Return the state messages of a step with ``riders`` riders, in publishing order.

    One rider: :data:`STATE_TOPICS` as they are. Several: ``/clock`` and every rider's
    motion (its trolley's and body's pose and twist, rider by rider) first, as
    :data:`slide_sim.messages.state.MOTION` is for one, then the other rows of the table in
    its order, a per-rider row once per rider (``rider_<i>/...``), a line's row once.
    """
    if riders == 1:
        return tuple(StepTopic(t.name, t, 0) for t in STATE_TOPICS)
    motion = (TROLLEY_POSE, TROLLEY_TWIST, PAYLOAD_POSE, PAYLOAD_TWIST)
    rows = STATE_TOPICS

    def of(t, i):
        return StepTopic(rider_name(t.name, i, riders), t, i)
    first = [of(rows[0], 0)] + [of(t, i) for i in range(riders) for t in rows
                                if t.name in motion]
    rest = [of(t, i) for t in rows[1:] if t.name not in motion
            for i in (range(riders) if t.name in PER_RIDER else (0,))]
    return tuple(first + rest)


def motion_count(riders: int) -> int:
    """Return how many of :func:`step_topics` carry the motion (/clock and the poses, twists)."""
    return 1 + 4 * riders
