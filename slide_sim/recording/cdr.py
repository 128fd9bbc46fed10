"""Deterministic CDR (XCDR1, little endian) for every message type slide_sim publishes.

Why not ``rclpy.serialization.serialize_message``: it leaves alignment padding uninitialised
(leftover process memory ends up in MarkerArray payloads, so two runs of one scenario differ
in bytes) and it may append bytes beyond the message (8 on ``/parameter_events``), which
rosbags refuses ("CDR message size mismatch").  Here every byte is defined: padding is zero
and a payload ends at its last field.

* The fixed-layout state messages (Clock, PoseStamped, TwistStamped, WrenchStamped,
  AccelStamped, Vector3Stamped, Float64, and a TFMessage
  of a fixed set of frames) are packed with one precompiled :class:`struct.Struct` each: the
  4-byte encapsulation header, then the fields at their CDR alignment (relative to the end of
  the header, as CDR counts), padding written as zeros (``x``).  A frame id is part of the
  layout, so a struct is built once per frame id.  This is also the cheap way to publish
  (``bench/cdr.py``).
* diagnostic_msgs/DiagnosticArray, whose strings vary, is written field by field
  (``_diagnostic_array``): the same bytes as the schema-driven encoder, in a quarter of its
  time.
* Every other type goes through mcap-ros2-support's schema-driven encoder, built from the
  same full ``.msg`` text the file carries (:mod:`slide_sim.recording.message_definitions`);
  it writes zero padding.  It accepts message objects and plain dicts alike, which is how
  tf2_msgs/TFMessage is encoded where tf2_msgs is not installed.

Checked against rclpy's ``deserialize_message`` and rosbags' ``deserialize_cdr`` per type in
``test/test_recording_format.py``.
"""

import operator
import struct
from typing import Any, Callable

from slide_sim.recording.message_definitions import full_definition, type_name

HEADER = b'\x00\x01\x00\x00'  # CDR_LE, options 0
_FORMAT = {'int32': 'i', 'uint32': 'I', 'float64': 'd', 'string': None}


class _Layout:
    """Builds the struct format of a fixed layout, tracking the CDR alignment."""

    def __init__(self):
        self.fmt = ['<4s']
        self.offset = 0  # relative to the end of the encapsulation header

    def _align(self, size: int) -> None:
        pad = -self.offset % size
        if pad:
            self.fmt.append(f'{pad}x')
            self.offset += pad

    def prim(self, code: str, count: int = 1) -> None:
        size = struct.calcsize('<' + code)
        self._align(size)
        self.fmt.append(f'{count}{code}')
        self.offset += size * count

    def string(self, text: str) -> bytes:
        """Add a constant string field; return its bytes (with the NUL) for pack()."""
        data = text.encode('utf-8') + b'\0'
        self.prim('I')
        self.fmt.append(f'{len(data)}s')
        self.offset += len(data)
        return data

    def build(self) -> struct.Struct:
        return struct.Struct(''.join(self.fmt))


def _header_layout(frame_id: str) -> tuple[_Layout, bytes]:
    layout = _Layout()
    layout.prim('i')
    layout.prim('I')
    return layout, layout.string(frame_id)


class _Stamped:
    """Packer of a ``std_msgs/Header`` followed by ``n`` float64 fields (pose, twist)."""

    def __init__(self, n: int, values: Callable[[Any], tuple]):
        self._n = n
        self._values = values
        self._by_frame: dict[str, tuple[Callable, int, bytes]] = {}

    def _compile(self, frame_id: str):
        layout, frame = _header_layout(frame_id)
        layout.prim('d', self._n)
        packer = (layout.build().pack, len(frame), frame)
        self._by_frame[frame_id] = packer
        return packer

    def __call__(self, msg) -> bytes:
        header = msg.header
        pack, n, frame = self._by_frame.get(header.frame_id) or self._compile(header.frame_id)
        stamp = header.stamp
        return pack(HEADER, stamp.sec, stamp.nanosec, n, frame, *self._values(msg))

    def values_packer(self, frame_id: str) -> Callable:
        """Return ``pack(sec, nanosec, values)`` for plain values, the same bytes."""
        pack, n, frame = self._by_frame.get(frame_id) or self._compile(frame_id)

        def pack_values(sec, nanosec, values):
            return pack(HEADER, sec, nanosec, n, frame, *values)
        return pack_values


def _pose_values(msg) -> tuple:
    pose = msg.pose
    p, q = pose.position, pose.orientation
    return p.x, p.y, p.z, q.x, q.y, q.z, q.w


def _twist_values(msg) -> tuple:
    twist = msg.twist
    v, w = twist.linear, twist.angular
    return v.x, v.y, v.z, w.x, w.y, w.z


def _wrench_values(msg) -> tuple:
    wrench = msg.wrench
    f, t = wrench.force, wrench.torque
    return f.x, f.y, f.z, t.x, t.y, t.z


def _accel_values(msg) -> tuple:
    accel = msg.accel
    v, w = accel.linear, accel.angular
    return v.x, v.y, v.z, w.x, w.y, w.z


def _vector_values(msg) -> tuple:
    v = msg.vector
    return v.x, v.y, v.z


_CLOCK = struct.Struct('<4siI')
_FLOAT64 = struct.Struct('<4sd')


def _clock(msg) -> bytes:
    clock = msg.clock
    return _CLOCK.pack(HEADER, clock.sec, clock.nanosec)


def _float64(msg) -> bytes:
    return _FLOAT64.pack(HEADER, msg.data)


class _JointState:
    """Packer of a sensor_msgs/JointState whose names (and so its layout) stay fixed.

    ``devices/state`` names the enabled devices once per run; the three float64 sequences
    have one value per name or none. A struct is built per (frame id, names, lengths).
    """

    def __init__(self):
        self._by_layout: dict[tuple, Callable] = {}

    def _compile(self, key) -> Callable:
        frame_id, names, lengths = key
        layout, frame = _header_layout(frame_id)
        layout.prim('I')                     # sequence<string> name
        texts = [layout.string(name) for name in names]
        for n in lengths:                    # position, velocity, effort
            layout.prim('I')
            if n:
                layout.prim('d', n)
        pack = layout.build().pack
        self._by_layout[key] = packer = (pack, len(frame), frame, len(names), texts)
        return packer

    def __call__(self, msg) -> bytes:
        header = msg.header
        return self.pack(header.frame_id, header.stamp.sec, header.stamp.nanosec,
                         tuple(msg.name), (msg.position, msg.velocity, msg.effort))

    def pack(self, frame_id, sec, nanosec, names, values) -> bytes:
        """Pack from plain values: ``names`` and the (position, velocity, effort) lists."""
        key = (frame_id, tuple(names), tuple(len(v) for v in values))
        pack, n, frame, count, texts = self._by_layout.get(key) or self._compile(key)
        args = [HEADER, sec, nanosec, n, frame, count]
        for text in texts:
            args += (len(text), text)
        for v in values:
            args.append(len(v))
            args.extend(v)
        return pack(*args)

    def values_packer(self, frame_id: str) -> Callable:
        """Return ``pack(sec, nanosec, (names, position, velocity, effort))``."""
        def pack_values(sec, nanosec, values):
            names, position, velocity, effort = values
            return self.pack(frame_id, sec, nanosec, names, (position, velocity, effort))
        return pack_values


class _Writer:
    """Appends CDR fields to a buffer, aligning each to its size (relative to the header)."""

    __slots__ = ('out',)

    def __init__(self):
        self.out = bytearray(HEADER)

    def u32(self, n: int) -> None:
        out = self.out
        out += b'\0' * (-(len(out) - 4) % 4)
        out += _U32.pack(n)

    def string(self, text: str) -> None:
        data = text.encode('utf-8')
        self.u32(len(data) + 1)
        self.out += data
        self.out += b'\0'


_U32 = struct.Struct('<I')
_STAMP = struct.Struct('<iI')


def _diagnostic_array(msg) -> bytes:
    """diagnostic_msgs/DiagnosticArray, written field by field: its strings vary per status.

    The schema-driven encoder walks the schema for every field of the node's status, which
    goes out every simulated second; this writes the same bytes (checked against it in the
    tests) directly.
    """
    w = _Writer()
    header = msg.header
    w.out += _STAMP.pack(header.stamp.sec, header.stamp.nanosec)  # offset 0: aligned
    w.string(header.frame_id)
    w.u32(len(msg.status))
    for status in msg.status:
        level = status.level
        w.out += level if isinstance(level, bytes) else bytes((level,))  # a byte: no alignment
        w.string(status.name)
        w.string(status.message)
        w.string(status.hardware_id)
        w.u32(len(status.values))
        for kv in status.values:
            w.string(kv.key)
            w.string(kv.value)
    return bytes(w.out)


# Packers by type name, so that this module needs no message import to be loaded.
_FIXED: dict[str, Callable[[Any], bytes]] = {
    'rosgraph_msgs/msg/Clock': _clock,
    'geometry_msgs/msg/PoseStamped': _Stamped(7, _pose_values),
    'geometry_msgs/msg/TwistStamped': _Stamped(6, _twist_values),
    'geometry_msgs/msg/WrenchStamped': _Stamped(6, _wrench_values),
    'geometry_msgs/msg/AccelStamped': _Stamped(6, _accel_values),
    'geometry_msgs/msg/Vector3Stamped': _Stamped(3, _vector_values),
    'sensor_msgs/msg/JointState': _JointState(),
    'std_msgs/msg/Float64': _float64,
    'diagnostic_msgs/msg/DiagnosticArray': _diagnostic_array,
}
_BY_CLASS: dict[type, Callable[[Any], bytes]] = {}
_DYNAMIC: dict[str, Callable[[Any], bytes]] = {}


def dynamic_encoder(name: str) -> Callable[[Any], bytes]:
    """Return the schema-driven encoder of ``pkg/msg/Type`` (objects or dicts)."""
    fn = _DYNAMIC.get(name)
    if fn is None:
        from mcap_ros2._dynamic import serialize_dynamic
        fn = serialize_dynamic(name, full_definition(name))[name]
        _DYNAMIC[name] = fn
    return fn


def plain(value):
    """Return a message object as nested dicts and lists, ``byte`` fields as ints.

    mcap-ros2-support reads a ``byte`` field as an integer, where rclpy holds a 1-byte
    ``bytes`` (DiagnosticStatus.level); everything else passes through.
    """
    fields = getattr(value, '_fields_and_field_types', None)
    if fields is not None:
        out = {}
        for name, kind in fields.items():
            item = getattr(value, name)
            if kind == 'octet':
                item = item[0]
            elif kind.startswith('sequence<octet') or kind.startswith('octet['):
                item = b''.join(item)
            out[name] = plain(item)
        return out
    if isinstance(value, list):
        return [plain(item) for item in value]
    return value


def _encoder_for(cls) -> Callable[[Any], bytes]:
    name = type_name(cls)
    fn = _FIXED.get(name)
    if fn is None:
        dynamic = dynamic_encoder(name)

        def fn(msg):
            return dynamic(plain(msg))
    _BY_CLASS[cls] = fn
    return fn


def encode(msg) -> bytes:
    """Return the CDR bytes of a ROS message object, deterministic to the last byte."""
    fn = _BY_CLASS.get(type(msg)) or _encoder_for(type(msg))
    return fn(msg)


class StateEncoder:
    """Encode the state messages of one step, in a fixed order, with the packers looked up once.

    ``encode(messages)`` takes the message objects in the order given at construction (the
    node passes ``[msg for _, msg in StateMessages.items]``) and returns their bytes.
    """

    def __init__(self, messages, keys=None):
        self._packers = [_BY_CLASS.get(type(m)) or _encoder_for(type(m)) for m in messages]
        # From plain values (StateMessages.read), keyed by ``keys``: the same bytes.
        self._by_key = []
        for key, msg, packer in zip(keys or (), messages, self._packers, strict=False):
            if packer is _clock:
                def fn(sec, nanosec, values):
                    return _CLOCK.pack(HEADER, *values)
            elif packer is _float64:
                def fn(sec, nanosec, values):
                    return _FLOAT64.pack(HEADER, *values)
            else:
                fn = packer.values_packer(msg.header.frame_id)
            self._by_key.append((key, fn))

    def encode(self, messages) -> list[bytes]:
        return [pack(msg) for pack, msg in zip(self._packers, messages, strict=True)]

    def encode_values(self, values: dict) -> list[bytes]:
        """Encode :meth:`slide_sim.messages.state.StateMessages.read`'s values, in order."""
        sec, nanosec = values[self._by_key[0][0]]  # /clock comes first: the stamp
        return [fn(sec, nanosec, values[key]) for key, fn in self._by_key]


# --- tf2_msgs/TFMessage without the Python type -----------------------------------------
TF_TYPE = 'tf2_msgs/msg/TFMessage'


class TransformPacker:
    """Pack a TFMessage of a fixed list of (parent, child) frame pairs.

    ``pack(sec, nanosec, values)`` takes one stamp for all transforms and, per transform,
    the 7 floats translation x, y, z and rotation x, y, z, w.
    """

    def __init__(self, frames: list[tuple[str, str]]):
        layout = _Layout()
        layout.prim('I')  # sequence length
        self._frames = []
        for parent, child in frames:
            layout.prim('i')
            layout.prim('I')
            parent_bytes = layout.string(parent)
            child_bytes = layout.string(child)
            layout.prim('d', 7)
            self._frames.append((parent_bytes, child_bytes))
        self._struct = layout.build()
        self._count = len(frames)

    def pack(self, sec: int, nanosec: int, values) -> bytes:
        args = [HEADER, self._count]
        for (parent, child), floats in zip(self._frames, values, strict=True):
            args += (sec, nanosec, len(parent), parent, len(child), child, *floats)
        return self._struct.pack(*args)


# --- templates: a fixed layout encoded once, its numbers patched in place ---------------
_SENTINEL_SEC, _SENTINEL_NANOSEC = 0x5A17C0DE, 0x3C0FFEE1


def _sentinel(k: int) -> float:
    """Return a double no message holds by chance: tiny, negative, tagged in its mantissa."""
    return -(1.0 + k * 2.0 ** -20 + 2.0 ** -45) * 2.0 ** -1000


class Template:
    """CDR bytes of messages whose layout is fixed, their numbers patched in place.

    Built by encoding the message(s) once with a unique sentinel in each float64 field and in
    the stamp, through the schema-driven encoder, and finding where the sentinels landed;
    :meth:`pack` then writes the numbers into a copy of those bytes in one numpy assignment.
    The result equals the encoder's bytes for the same numbers, byte for byte (the tests
    check).  Two ways to build one:

    ``Template(msg, fields, stamps=(), fill=None)``: one message. ``fields`` are (object,
    attribute) pairs of float64 fields inside ``msg``, ``stamps`` the builtin_interfaces/Time
    objects inside it (an object that the message holds in several places, such as one stamp
    in every header, is patched at each); the original values are put back.  ``fill()``, if
    given, is called with the sentinels in place, to let objects that the message takes from
    elsewhere (a pose it copies) pick them up.  ``pack(values, sec, nanosec)`` takes one value
    per field, in order, and returns the message's bytes.

    ``Template.of_step(encoder, slots, tf=None)``: every state message of a step, from one
    read-out array.  ``encoder`` is a :class:`StateEncoder`, ``slots``
    (:meth:`slide_sim.messages.state.StateMessages.slots`) the read-out slot of each float
    field, per topic; each message starts 8-aligned in one buffer, so that every float64 of
    every message is one element of one array view.  ``tf``, if given, is ``(packer,
    where)``: a :class:`TransformPacker` and the read-out slots of its transforms' floats
    (7 each: two per rider); its /tf message comes last.  A key of ``slots`` is a
    ``Topic.state`` name, or with several riders ``(name, rider)``.  ``pack(out, sec,
    nanosec)`` takes the read-out array and returns each message's bytes, in order.
    """

    def __init__(self, msg, fields, stamps=(), fill=None):
        saved = [getattr(obj, name) for obj, name in fields]
        saved_stamps = [(s.sec, s.nanosec) for s in stamps]
        for k, (obj, name) in enumerate(fields):
            setattr(obj, name, _sentinel(k))
        for stamp in stamps:
            stamp.sec, stamp.nanosec = _SENTINEL_SEC, _SENTINEL_NANOSEC
        if fill is not None:
            fill()
        data = encode(msg)
        for (obj, name), value in zip(fields, saved, strict=True):
            setattr(obj, name, value)
        for stamp, (sec, nanosec) in zip(stamps, saved_stamps, strict=True):
            stamp.sec, stamp.nanosec = sec, nanosec
        if fill is not None:
            fill()
        self._build([data], list(range(len(fields))), whole=True,
                    names=[name for _, name in fields])
        if stamps and not len(self._sec):
            raise ValueError('template: no stamp of the message was found')

    @classmethod
    def of_step(cls, encoder: StateEncoder, slots: dict, tf=None) -> 'Template':
        """Build the template of a step's state messages (see the class docstring)."""
        values, source, k = {}, [], 0

        def sentinels(where):
            nonlocal k
            out = [_sentinel(k + j) for j in range(len(where))]
            source.extend(where)
            k += len(where)
            return out
        for key, where in slots.items():
            kind = key[0] if isinstance(key, tuple) else key  # (kind, rider): several riders
            if kind == 'clock':
                values[key] = (_SENTINEL_SEC, _SENTINEL_NANOSEC)
            elif kind == 'devices':
                names, *columns = where
                values[key] = (names, *(sentinels(c) for c in columns))
            else:
                values[key] = tuple(sentinels(where))
        parts = encoder.encode_values(values)
        if tf is not None:  # /tf after the state: (a TransformPacker, the slots of its floats)
            packer, where = tf
            floats = sentinels(where)
            parts.append(packer.pack(_SENTINEL_SEC, _SENTINEL_NANOSEC,
                                     [floats[j:j + 7] for j in range(0, len(floats), 7)]))
        self = cls.__new__(cls)
        self._build(parts, source, whole=False, names=None)
        return self

    def _build(self, parts: list[bytes], inputs: list[int], whole: bool, names) -> None:
        """Lay ``parts`` out 8-aligned and find sentinel k (taken from ``inputs[k]``)."""
        import numpy as np
        self._np = np
        spans, at = [], 0
        for part in parts:
            at += -at % 8
            spans.append((at, at + len(part)))
            at += len(part)
        # One message is its own bytes; several get padding, so that the views cover them all.
        buffer = bytearray(parts[0]) if whole else bytearray(at + -at % 8 + 8)
        for (start, end), part in zip(spans, parts, strict=True):
            buffer[start:end] = part
        self._buffer = buffer
        # A message's float64 fields sit 8-aligned after its 4-byte header: at start + 4 + 8j.
        self._doubles = np.frombuffer(buffer, dtype='<f8', offset=4,
                                      count=(len(buffer) - 4) // 8)
        self._words = np.frombuffer(buffer, dtype='<u4', count=len(buffer) // 4)
        index, source, stamps = [], [], []
        for k in range(len(inputs)):
            found = [i for (start, _), part in zip(spans, parts, strict=True)
                     for i in _doubles_at(part, k, start)]
            if not found:
                what = f' ({names[k]})' if names else ''
                raise ValueError(f'template: field {k}{what} is not in the '
                                 + ('message' if whole else 'bytes'))
            if len(found) > 1 and not whole:
                raise ValueError(f'step template: field {k} is in the bytes twice')
            index += found
            source += [inputs[k]] * len(found)
        for (start, _), part in zip(spans, parts, strict=True):
            stamps += _stamps_at(part, start)
        self._index = np.array(index, dtype=np.intp)
        self._source = np.array(source, dtype=np.intp)
        self._sec = np.array(stamps, dtype=np.intp)
        self._nanosec = self._sec + 1
        self._spans = spans
        self.size = len(parts[0]) if whole else at
        # The messages cut out of the buffer's copy in one C call
        self._cut = operator.itemgetter(*(slice(a, b) for a, b in spans))
        # No test per call on the hot path: the pack of this kind is bound once.
        self.pack = self._pack_message if whole else self._pack_step

    def pack(self, values, sec: int = 0, nanosec: int = 0):
        """Return the bytes for ``values`` and the stamp (see the class docstring)."""
        raise NotImplementedError  # replaced per instance in _build

    def _pack_message(self, values, sec: int = 0, nanosec: int = 0) -> bytes:
        self._doubles[self._index] = self._np.asarray(values, dtype='<f8')[self._source]
        if len(self._sec):
            self._words[self._sec] = sec
            self._words[self._nanosec] = nanosec
        return bytes(self._buffer)

    def _pack_step(self, out, sec: int, nanosec: int) -> list[bytes]:
        self._doubles[self._index] = out[self._source]
        words = self._words
        words[self._sec] = sec
        words[self._nanosec] = nanosec
        cut = self._cut(bytes(self._buffer))
        return list(cut) if len(self._spans) > 1 else [cut]


def _doubles_at(data: bytes, k: int, start: int = 0) -> list[int]:
    """Return where sentinel ``k`` is in ``data``, as indices of a float64 view.

    The view is of a buffer that holds ``data`` at byte ``start`` (8-aligned), and begins after
    the 4-byte header.
    """
    return [(start + at - 4) // 8 for at in _find(data, struct.pack('<d', _sentinel(k)), 8, 4)]


def _stamps_at(data: bytes, start: int = 0) -> list[int]:
    """Return where the sentinel stamp is in ``data``: its seconds' index in a uint32 view."""
    return [(start + at) // 4 for at in _find(
        data, struct.pack('<II', _SENTINEL_SEC, _SENTINEL_NANOSEC), 4, 0)]


def _find(data: bytes, pattern: bytes, align: int, base: int) -> list[int]:
    """Every offset of ``pattern`` in ``data`` at the given alignment (relative to base)."""
    found, at = [], data.find(pattern)
    while at >= 0:
        if (at - base) % align == 0:
            found.append(at)
        at = data.find(pattern, at + 1)
    return found
