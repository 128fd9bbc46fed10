"""Read the stamp and the leading numbers of a ``*Stamped`` message from its CDR bytes.

A controller that needs three numbers of a ``geometry_msgs/PoseStamped`` or ``TwistStamped``
can take the serialised message (``create_subscription(..., raw=True)``) and read them here:
rclpy's deserialisation builds the whole message tree in Python, where this reads a few
numbers at fixed offsets. In lockstep that is on every step's critical path
(bench/RESULTS.md, "Lockstep").

Layout (OMG CDR, XCDR1, as ROS 2 serialises these types): a 4-byte encapsulation header
(``00 01`` little endian, ``00 00`` big endian), then ``std_msgs/Header``: ``int32 sec``,
``uint32 nanosec``, ``string frame_id`` (a ``uint32`` length that counts the terminating
NUL, then the bytes), then the message's float64 fields, each aligned to 8 bytes from the
start of the body.
"""

import struct

_HEADER = {1: struct.Struct('<iII'), 0: struct.Struct('>iII')}
_FLOATS: dict[tuple[int, int], struct.Struct] = {}


def stamped_floats(data: bytes, count: int) -> tuple[int, tuple[float, ...]]:
    """Return the stamp (ns) and the first ``count`` float64 fields after the header.

    For a PoseStamped the fields are position x, y, z, orientation x, y, z, w; for a
    TwistStamped linear x, y, z, angular x, y, z. Raises ``ValueError`` for bytes that are
    not a CDR-encoded stamped message with that many fields.
    """
    if len(data) < 16 or data[0] != 0 or data[1] not in _HEADER:
        raise ValueError(f'not a CDR (XCDR1) stamped message: {bytes(data[:4]).hex()} '
                         f'({len(data)} bytes); allowed: the encapsulation 0001 or 0000')
    sec, nanosec, length = _HEADER[data[1]].unpack_from(data, 4)
    offset = 12 + length  # from the start of the body, after the frame_id's bytes
    offset += -offset % 8
    floats = _FLOATS.get((data[1], count))
    if floats is None:
        floats = _FLOATS[data[1], count] = struct.Struct(('<' if data[1] else '>') +
                                                         'd' * count)
    if 4 + offset + floats.size > len(data):
        raise ValueError(f'a stamped message of {len(data)} bytes with a {length}-byte '
                         f'frame_id holds fewer than {count} float64 fields')
    return sec * 1_000_000_000 + nanosec, floats.unpack_from(data, 4 + offset)
