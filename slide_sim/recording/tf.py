"""The transforms ``<frame_id> -> trolley -> rider`` of one state, for ``/tf``.

With several riders on the line, each rider's pair: ``<frame_id> -> trolley_<i> -> rider_<i>``.

Foxglove's 3D panel (and RViz) follow a frame, not a pose topic: with these transforms a
viewer can follow the rider down a 600 m line.  ``trolley`` is the attachment point, with
the orientation of ``trolley/pose`` (x along the path tangent); ``rider`` is the body's
centre of mass with the pendulum rotation of ``payload/pose``, expressed relative to the
trolley frame.  Both come from the poses the node has just filled, so the frames agree with
the pose topics to rounding.

The recorder encodes the message without tf2_msgs (:class:`slide_sim.recording.cdr.
TransformPacker`); :meth:`TfState.message` builds the tf2_msgs object for a live publisher
where tf2_msgs is importable (every ROS install).
"""

from slide_sim.core import readout
from slide_sim.topic_names import TF

TROLLEY_FRAME = 'trolley'
RIDER_FRAME = 'rider'
TF_TOPIC = TF  # slide_sim.topic_names


def message_type():
    """Return the tf2_msgs/TFMessage class, or None where tf2_msgs is not installed.

    For a live publisher: ``create_publisher(message_type(), TF_TOPIC, qos.tf_qos())``, then
    publish the bytes of :meth:`TfState.encode_state` (rclpy publishes serialised bytes as
    they are).
    """
    try:
        from tf2_msgs.msg import TFMessage
    except ImportError:
        return None
    return TFMessage


def _pose(pose):
    p, q = pose.position, pose.orientation
    return (p.x, p.y, p.z), (q.x, q.y, q.z, q.w)


def transform_values(trolley_pose, payload_pose) -> tuple[tuple[float, ...], ...]:
    """Return the 7 floats (translation xyz, rotation xyzw) of both transforms.

    ``trolley_pose`` and ``payload_pose`` are geometry_msgs/Pose in the parent frame.
    """
    pt, qt = _pose(trolley_pose)
    pb, qb = _pose(payload_pose)
    return _transforms(pt, qt, pb, qb)


def _transforms(pt, qt, pb, qb):
    return (pt + qt, readout.relative_pose(*pt, *qt, *pb, *qb))


def frame_pairs(frame_id: str, riders: int = 1) -> list[tuple[str, str]]:
    """Return the (parent, child) pairs of /tf: per rider ``frame_id -> trolley -> rider``.

    With several riders each has its own, ``trolley_<i>`` and ``rider_<i>``.
    """
    if riders == 1:
        return [(frame_id, TROLLEY_FRAME), (TROLLEY_FRAME, RIDER_FRAME)]
    pairs = []
    for i in range(riders):
        trolley, rider = f'{TROLLEY_FRAME}_{i}', f'{RIDER_FRAME}_{i}'
        pairs += [(frame_id, trolley), (trolley, rider)]
    return pairs


class TfState:
    """The ``/tf`` message of a state, for a given parent frame (two transforms a rider)."""

    def __init__(self, frame_id: str, riders: int = 1):
        self.frames = frame_pairs(frame_id, riders)
        from slide_sim.recording.cdr import TransformPacker
        self.packer = TransformPacker(self.frames)

    def encode(self, stamp, trolley_pose, payload_pose) -> bytes:
        """CDR bytes of the tf2_msgs/TFMessage (``stamp``: builtin_interfaces/Time)."""
        return self.packer.pack(stamp.sec, stamp.nanosec,
                                 transform_values(trolley_pose, payload_pose))

    def encode_state(self, trolley, payload) -> bytes:
        """Return :meth:`encode`, from the stamped poses (the stamp of ``trolley``)."""
        return self.encode(trolley.header.stamp, trolley.pose, payload.pose)

    def message(self, trolley, payload):
        """Return the tf2_msgs/TFMessage object of the stamped poses (needs tf2_msgs)."""
        from geometry_msgs.msg import TransformStamped
        from tf2_msgs.msg import TFMessage
        msg = TFMessage()
        values = transform_values(trolley.pose, payload.pose)
        for (parent, child), floats in zip(self.frames, values, strict=True):
            t = TransformStamped()
            t.header.stamp = trolley.header.stamp
            t.header.frame_id, t.child_frame_id = parent, child
            tr, rot = t.transform.translation, t.transform.rotation
            tr.x, tr.y, tr.z, rot.x, rot.y, rot.z, rot.w = floats
            msg.transforms.append(t)
        return msg
