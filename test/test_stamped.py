"""The stamped reader against two independent serialisers: rclpy's and rosbags' (big endian).

:func:`slide_sim.messages.stamped.stamped_floats` reads a PoseStamped's or TwistStamped's
stamp and leading floats from CDR bytes (the example controller takes its inputs raw). Any
frame_id (its length moves the floats' alignment), stamp and floats round-trip, in both byte
orders; short or foreign bytes are refused with the reason.
"""

from geometry_msgs.msg import PoseStamped, TwistStamped
from hypothesis import example, given, settings
from hypothesis import strategies as st
import pytest
from rclpy.serialization import serialize_message
from rosbags.typesys import Stores, get_typestore

from slide_sim.messages.stamped import stamped_floats

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
FLOATS = st.floats(allow_nan=False, width=64)
FRAMES = st.text(max_size=20)
SEC = st.integers(-2**31, 2**31 - 1)
NANOSEC = st.integers(0, 999_999_999)


def _pose(frame, sec, nanosec, values):
    msg = PoseStamped()
    msg.header.frame_id, msg.header.stamp.sec, msg.header.stamp.nanosec = frame, sec, nanosec
    p, q = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z, q.x, q.y, q.z, q.w = values
    return msg


def _twist(frame, sec, nanosec, values):
    msg = TwistStamped()
    msg.header.frame_id, msg.header.stamp.sec, msg.header.stamp.nanosec = frame, sec, nanosec
    a, b = msg.twist.linear, msg.twist.angular
    a.x, a.y, a.z, b.x, b.y, b.z = values
    return msg


@settings(max_examples=300, deadline=None)
@given(frame=FRAMES, sec=SEC, nanosec=NANOSEC, values=st.lists(FLOATS, min_size=7, max_size=7))
@example(frame='', sec=0, nanosec=0, values=[0.0] * 7)
@example(frame='world', sec=1, nanosec=5, values=[1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0])
@example(frame='abc', sec=-1, nanosec=999_999_999,
         values=[-0.0, 1e300, -5e-324, 0.0, 0.0, 0.0, 1.0])
def test_pose_and_twist_from_rclpys_bytes(frame, sec, nanosec, values):
    ns = sec * 1_000_000_000 + nanosec
    pose = serialize_message(_pose(frame, sec, nanosec, values))
    assert stamped_floats(pose, 7) == (ns, tuple(values))
    assert stamped_floats(pose, 1) == (ns, (values[0],))
    twist = serialize_message(_twist(frame, sec, nanosec, values[:6]))
    assert stamped_floats(twist, 3) == (ns, tuple(values[:3]))


@settings(max_examples=100, deadline=None)
@given(frame=FRAMES, sec=SEC, nanosec=NANOSEC, values=st.lists(FLOATS, min_size=7, max_size=7))
def test_big_endian_bytes_from_rosbags(frame, sec, nanosec, values):
    Time = TYPESTORE.types['builtin_interfaces/msg/Time']
    Header = TYPESTORE.types['std_msgs/msg/Header']
    Point = TYPESTORE.types['geometry_msgs/msg/Point']
    Quaternion = TYPESTORE.types['geometry_msgs/msg/Quaternion']
    Pose = TYPESTORE.types['geometry_msgs/msg/Pose']
    PoseStampedB = TYPESTORE.types['geometry_msgs/msg/PoseStamped']
    msg = PoseStampedB(header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=frame),
                       pose=Pose(position=Point(*values[:3]), orientation=Quaternion(*values[3:])))
    for little in (True, False):
        data = bytes(TYPESTORE.serialize_cdr(msg, 'geometry_msgs/msg/PoseStamped',
                                             little_endian=little))
        assert data[1] == (1 if little else 0)
        assert stamped_floats(data, 7) == (sec * 1_000_000_000 + nanosec, tuple(values))


def test_bytes_that_are_not_a_stamped_message_are_refused_with_the_reason():
    good = serialize_message(_pose('world', 1, 0, [0.0] * 7))
    with pytest.raises(ValueError, match='encapsulation'):
        stamped_floats(b'\x00\x07' + good[2:], 1)
    with pytest.raises(ValueError, match='encapsulation'):
        stamped_floats(good[:10], 1)
    with pytest.raises(ValueError, match='fewer than 8 float64'):
        stamped_floats(good, 8)
    with pytest.raises(ValueError, match='fewer than 3'):
        stamped_floats(good[:40], 3)
