"""Record a run to an MCAP file laid out as rosbag2's MCAP storage writes it (Jazzy).

* Header profile ``ros2``; schemas ``pkg/msg/Type`` with encoding ``ros2msg`` and the full
  definition text (:mod:`slide_sim.recording.message_definitions`); messages ``cdr``, the
  deterministic bytes of :mod:`slide_sim.recording.cdr`; log and publish time = simulated
  time in ns.  Topics are recorded under their fully qualified names, as rosbag2 does.
* Channel metadata ``offered_qos_profiles`` in rosbag2's YAML (every field; enums as
  integers, which rosbag2 reads in every bag version) and ``topic_type_hash`` (``RIHS01_...``)
  where the installed type description gives one, as rosbag2_storage_mcap writes them.
* On close, the ``rosbag2`` metadata record that Jazzy's ``MCAPStorage::update_metadata``
  writes: ``serialized_metadata``, the YAML of rosbag2_storage's BagMetadata (version 9:
  topics with message counts and QoS, files, duration, starting time, ros_distro), and
  ``ROS_DISTRO``.  Without it Jazzy warns on every open.
* Chunked (zstd, lz4 or none), with a CRC per chunk and one over the data section; a chunk
  is closed and flushed to the file at least every ``flush_wall`` seconds of wall time and
  every ``flush_interval`` of simulated time, so a killed process leaves a file readable up
  to its last flushed chunk (``slide_sim recover`` makes it whole again). The writer is
  :mod:`slide_sim.recording.mcap_writer`: mcap's ``Writer``'s bytes, a step in one call.
  ``close`` writes the summary and indexes.
* A failed write (disk full, file size limit) ends the recording: the file is cut back to
  the end of the last complete flush, so what was written stays readable, and the error is
  kept in ``error`` for the caller to report.  The simulation is not disturbed.
* An existing file is never overwritten unless ``overwrite`` is set.
"""

import datetime
import os
import signal
import time
from typing import Callable

import yaml

from slide_sim.core.params import RECORD_COMPRESSION
from slide_sim.recording.mcap_writer import StepWriter
from slide_sim.recording.message_definitions import full_definition, type_hash, type_name

COMPRESSION = RECORD_COMPRESSION  # record.compression -> the chunks' compression
ROSBAG2_METADATA = 'rosbag2'  # the metadata record rosbag2_storage_mcap reads
# What Fast DDS reports for "unspecified" durations and liveliness in Jazzy, as rosbag2 records.
_INFINITE = (9223372036, 854775807)
CHUNK_SIZE = 64 * 1024 * 1024  # bytes: a chunk also ends at every flush (below)


def _duration_yaml(duration) -> tuple[int, int]:
    ns = duration.nanoseconds
    return _INFINITE if ns == 0 else divmod(ns, 1_000_000_000)


def qos_yaml(profile) -> str:
    """One-entry ``offered_qos_profiles`` YAML for an rclpy QoSProfile, every field present."""
    deadline = _duration_yaml(profile.deadline)
    lifespan = _duration_yaml(profile.lifespan)
    lease = _duration_yaml(profile.liveliness_lease_duration)
    liveliness = profile.liveliness.value or 1  # SYSTEM_DEFAULT is AUTOMATIC in Fast DDS
    return (f'- history: {profile.history.value}\n'
            f'  depth: {profile.depth}\n'
            f'  reliability: {profile.reliability.value}\n'
            f'  durability: {profile.durability.value}\n'
            f'  deadline:\n    sec: {deadline[0]}\n    nsec: {deadline[1]}\n'
            f'  lifespan:\n    sec: {lifespan[0]}\n    nsec: {lifespan[1]}\n'
            f'  liveliness: {liveliness}\n'
            f'  liveliness_lease_duration:\n    sec: {lease[0]}\n    nsec: {lease[1]}\n'
            f'  avoid_ros_namespace_conventions: '
            f'{"true" if profile.avoid_ros_namespace_conventions else "false"}\n')


# rmw's enum values (rmw/types.h) and their names (rmw/qos_string_conversions.c), lower case
# as BagMetadata version 9 writes them.
_QOS_NAMES = {
    'history': {0: 'system_default', 1: 'keep_last', 2: 'keep_all', 3: 'unknown'},
    'reliability': {0: 'system_default', 1: 'reliable', 2: 'best_effort', 3: 'unknown',
                    4: 'best_available'},
    'durability': {0: 'system_default', 1: 'transient_local', 2: 'volatile', 3: 'unknown',
                   4: 'best_available'},
    'liveliness': {0: 'system_default', 1: 'automatic', 3: 'manual_by_topic', 4: 'unknown',
                   5: 'best_available'},
}


def qos_v9(text: str) -> list[dict]:
    """Return an ``offered_qos_profiles`` YAML (enums as integers) as version 9 nodes."""
    profiles = yaml.safe_load(text) or []
    for profile in profiles:
        for key, names in _QOS_NAMES.items():
            if isinstance(profile.get(key), int):
                profile[key] = names.get(profile[key], 'unknown')
    return profiles


def bag_metadata(path: str, topics: list[dict], start_ns: int, end_ns: int,
                 distro: str) -> str:
    """Return the ``serialized_metadata`` YAML of one file (rosbag2_storage yaml.hpp, v9).

    ``topics``: dicts with ``name``, ``type``, ``qos`` (the channel's
    ``offered_qos_profiles`` text, or ''), ``hash`` and ``count``.
    """
    count = sum(t['count'] for t in topics)
    duration = {'nanoseconds': max(0, end_ns - start_ns)}
    starting = {'nanoseconds_since_epoch': start_ns}
    name = os.path.basename(path)
    node = {
        'version': 9,
        'storage_identifier': 'mcap',
        'duration': duration,
        'starting_time': starting,
        'message_count': count,
        'topics_with_message_count': [{
            'topic_metadata': {
                'name': t['name'], 'type': t['type'], 'serialization_format': 'cdr',
                'offered_qos_profiles': qos_v9(t['qos']) if t['qos'] else [],
                'type_description_hash': t['hash'] or ''},
            'message_count': t['count']} for t in topics],
        'compression_format': '',  # chunk compression is the storage's, not rosbag2's
        'compression_mode': '',
        'relative_file_paths': [name],
        # Copies: PyYAML would write a shared dict as an anchor and an alias.
        'files': [{'path': name, 'starting_time': dict(starting), 'duration': dict(duration),
                   'message_count': count}],
        'custom_data': {},
        'ros_distro': distro,
    }
    return yaml.safe_dump(node, sort_keys=False)


def ros_distro() -> str:
    return os.environ.get('ROS_DISTRO') or 'jazzy'


def default_path(stem: str = 'zipline_sim') -> str:
    """``$ROS_HOME/slide_sim/runs/<stem>_<UTC time>.mcap``; ROS_HOME defaults to ~/.ros."""
    home = os.environ.get('ROS_HOME') or os.path.join(os.path.expanduser('~'), '.ros')
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%d-%H%M%S-%f')
    return os.path.join(home, 'slide_sim', 'runs', f'{stem}_{stamp}.mcap')


class _UnbufferedFile:
    """A write-only file without a user-space buffer, so a failed write leaves nothing pending.

    The MCAP writer builds each record in memory and hands it over whole; on a failure the
    file can then be cut back to a record boundary without stale bytes following later.
    """

    def __init__(self, path: str, overwrite: bool):
        flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if overwrite else os.O_EXCL)
        self.fd = os.open(path, flags, 0o644)
        self.position = 0

    def write(self, data) -> int:
        view = memoryview(data)
        while view:
            written = os.write(self.fd, view)
            self.position += written
            view = view[written:]
        return len(data)

    def tell(self) -> int:
        return self.position

    def flush(self) -> None:
        pass

    def truncate(self, size: int) -> None:
        os.ftruncate(self.fd, size)
        os.lseek(self.fd, size, os.SEEK_SET)
        self.position = size

    def close(self) -> None:
        if self.fd >= 0:
            fd, self.fd = self.fd, -1
            os.close(fd)


class RecordingError(RuntimeError):
    """The recording could not be started (bad path, existing file, unknown compression)."""


class Recorder:
    """An MCAP file being written; see the module docstring for the layout and guarantees."""

    def __init__(self, path: str | None, compression: str = 'zstd', overwrite: bool = False,
                 flush_interval: float = 1.0, flush_wall: float = 1.0,
                 library: str = 'slide_sim',
                 on_error: Callable[[str], None] | None = None):
        if compression not in COMPRESSION:
            raise RecordingError(f'record.compression = {compression!r} is not allowed: one of '
                                 + ', '.join(repr(c) for c in COMPRESSION))
        self.path = os.path.abspath(os.path.expanduser(path or default_path()))
        self.error: str | None = None
        self._on_error = on_error
        self._flush_interval = flush_interval
        self._flush_wall = flush_wall
        folder = os.path.dirname(self.path)
        try:
            if not path:
                os.makedirs(folder, exist_ok=True)  # the default runs folder, made on first use
            elif not os.path.isdir(folder):
                # A path given with a typo in its folder would create that folder tree.
                raise RecordingError(f'record.path {self.path}: {folder} is not an existing '
                                     'folder (create it first, or choose another path)')
            self._file = _UnbufferedFile(self.path, overwrite)
        except FileExistsError:
            raise RecordingError(f'record.path {self.path} exists; refusing to overwrite it '
                                 '(set record.overwrite:=true, or choose another path)') from None
        except OSError as exc:
            raise RecordingError(f'cannot create record.path {self.path}: {exc}') from None
        try:
            # With RLIMIT_FSIZE the kernel would kill us with SIGXFSZ; let write() fail instead.
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        except (ValueError, AttributeError):  # not the main thread, or no SIGXFSZ here
            pass
        # A CRC over the data section too (mcap's default covers the chunks only): damage to
        # the metadata or the indexes is then found on reading (recording/bag.py).
        self._writer = StepWriter(self._file, CHUNK_SIZE, COMPRESSION[compression],
                                  data_crc=True)
        self._schemas: dict[str, int] = {}
        self._last_flush_sim = None
        self._last_flush_wall = time.monotonic()
        self._closed = False
        self._guard(lambda: self._writer.start(profile='ros2', library=library))
        self._topics: dict[int, dict] = {}  # channel id -> what serialized_metadata lists

    # --- set-up ---------------------------------------------------------------------
    def add_channel(self, topic: str, msg_class, qos_profile) -> int:
        """Register ``topic`` with its type and offered QoS; return the channel id.

        The type is a message class or a ``pkg/msg/Type`` name.
        """
        name = msg_class if isinstance(msg_class, str) else type_name(msg_class)
        if name not in self._schemas:
            text = full_definition(name).encode('utf-8')
            self._schemas[name] = self._writer.register_schema(name, 'ros2msg', text)
        metadata = {'offered_qos_profiles': qos_yaml(qos_profile)} if qos_profile else {}
        digest = type_hash(name)
        if digest:
            metadata['topic_type_hash'] = digest
        channel = self._writer.register_channel(topic, 'cdr', self._schemas[name], metadata)
        self._topics[channel] = {'name': topic, 'type': name,
                                 'qos': metadata.get('offered_qos_profiles', ''),
                                 'hash': digest}
        return channel

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self._guard(lambda: self._writer.add_metadata(name, data))

    # --- writing --------------------------------------------------------------------
    def write(self, channel: int, log_time_ns: int, data: bytes) -> None:
        """Add one message (dropped silently once the recording has failed)."""
        if self.error is not None:
            return
        try:
            self._writer.add_message(channel, log_time_ns, data, log_time_ns)
        except (OSError, ValueError) as exc:
            self._fail(exc)

    def write_step(self, log_time_ns: int, channels, datas) -> None:
        """Add the messages ``datas[i]`` on ``channels[i]`` of one step, all at ``log_time_ns``.

        The same file, byte for byte, as :meth:`write` of each in turn, in one append to the
        open chunk (:meth:`slide_sim.recording.mcap_writer.StepWriter.add_step`).
        """
        if self.error is not None:
            return
        try:
            self._writer.add_step(log_time_ns, channels, datas)
        except (OSError, ValueError) as exc:
            self._fail(exc)

    @property
    def messages(self) -> int:
        """Messages recorded so far."""
        return sum(self._writer.message_counts().values())

    def tick(self, sim_time: float) -> None:
        """Flush a chunk if flush_interval of simulated or flush_wall of wall time passed."""
        if self._last_flush_sim is None:
            self._last_flush_sim = sim_time
        now = time.monotonic()
        if (sim_time - self._last_flush_sim >= self._flush_interval
                or now - self._last_flush_wall >= self._flush_wall):
            self.flush()
            self._last_flush_sim = sim_time

    def flush(self) -> None:
        """Close the chunk in progress and push everything to the file."""
        self._last_flush_wall = time.monotonic()
        self._guard(self._writer.flush)

    def close(self) -> bool:
        """Write the summary and indexes and close the file; False if the recording failed."""
        if self._closed:
            return self.error is None
        self._closed = True
        if self.error is None:
            counts = self._writer.message_counts()
            topics = [{**topic, 'count': counts.get(channel, 0)}
                      for channel, topic in self._topics.items()]
            start, end = self._writer.time_range()
            text = bag_metadata(self.path, topics, start, end, ros_distro())
            self._guard(lambda: self._writer.add_metadata(
                ROSBAG2_METADATA, {'serialized_metadata': text, 'ROS_DISTRO': ros_distro()}))
            self._guard(self._writer.finish)
        try:
            self._file.close()
        except OSError as exc:
            if self.error is None:
                self._fail(exc)
        return self.error is None

    # --- failure --------------------------------------------------------------------
    def _guard(self, action) -> None:
        if self.error is not None:
            return
        try:
            action()
        except (OSError, ValueError) as exc:
            self._fail(exc)

    def _fail(self, exc: Exception) -> None:
        good = self._writer.committed  # the end of the last record written whole
        self.error = (f'recording to {self.path} failed: {exc}; the file is cut back to its '
                      f'last complete chunk ({good} bytes) and recording stopped, '
                      'the simulation goes on')
        try:
            # Drop a half-written record, so the file ends on a record boundary.
            self._file.truncate(good)
        except OSError:
            pass
        try:
            self._file.close()
        except OSError:
            pass
        self._closed = True
        if self._on_error is not None:
            self._on_error(self.error)
