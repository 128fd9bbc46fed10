"""Rewrite a recording whose writer died (kill -9, power loss) into a complete MCAP file.

A killed recorder leaves a file that streams back up to its last flushed chunk but has no
summary, no indexes and no footer, so indexed readers (Foxglove, ``ros2 bag``, rosbags)
refuse it, and ``ros2 bag reindex`` only takes bag directories.  :func:`recover` reads every
complete record as a stream (:func:`slide_sim.recording.bag.records`) and writes them to a new
file with summary, chunk and message indexes, statistics and the ``rosbag2`` metadata record
Jazzy writes (its counts are those of what was recovered).

What is lost is what never reached the file: the chunk that was being filled when the writer
died (at most ``record.flush_interval`` of simulated time, or a second of wall time).  The
source file is only read; the output is never an existing file.
"""

from dataclasses import dataclass, field
import os

from mcap.records import Attachment, Channel, Header, Message, Metadata, Schema
from mcap.writer import CompressionType, Writer

from slide_sim.core.params import RECORD_COMPRESSION, SPEC_BY_NAME
from slide_sim.core.units import SIM_EPOCH_NS
from slide_sim.recording import bag
from slide_sim.recording.recorder import (
    ROSBAG2_METADATA,
    RecordingError,
    bag_metadata,
    ros_distro,
)


@dataclass
class Recovery:
    """What :func:`recover` found and wrote."""

    source: str
    out: str
    was_complete: bool
    problem: str | None
    kept_bytes: int
    source_bytes: int
    messages: int = 0
    start_ns: int | None = None
    end_ns: int | None = None
    counts: dict[str, int] = field(default_factory=dict)
    had_footer: bool = False
    lost_chunks: int = 0          # chunks of the source that failed their CRC: skipped
    lost_messages: int = 0        # the messages they held (from the message indexes)

    def lines(self) -> list[str]:
        """Return the report, one line each."""
        out = [f'recovered {self.messages} messages from {self.source} into {self.out}']
        if self.start_ns is not None:
            out.append(f'  time range: t = {(self.start_ns - SIM_EPOCH_NS) * 1e-9:.3f} s to '
                       f'{(self.end_ns - SIM_EPOCH_NS) * 1e-9:.3f} s (simulated), log time '
                       f'{self.start_ns} to {self.end_ns} ns')
        for topic, count in sorted(self.counts.items()):
            out.append(f'  {topic:<28} {count:>9} messages')
        if self.was_complete:
            out.append('  the source was complete: nothing was lost (rewritten as is)')
            return out
        out.append(f'  lost: {self.problem}')
        tail = self.source_bytes - self.kept_bytes
        if tail and not self.had_footer:
            out.append(f'  the {tail} bytes after the last complete record were dropped '
                       f'({self.kept_bytes} of {self.source_bytes} bytes kept), and whatever '
                       'the writer still held in memory (its last unflushed chunk)')
        elif tail:
            out.append(f'  the {tail} bytes after the footer were dropped')
        if self.lost_chunks:
            out.append(f'  salvaged around {self.lost_chunks} damaged chunk(s): every other '
                       f'chunk was copied; {self.lost_messages} messages could not be')
        elif self.had_footer and not tail:
            out.append('  every message was copied')
        return out


def default_out(path: str) -> str:
    """``BROKEN.mcap`` -> ``BROKEN.recovered.mcap``, next to it."""
    stem, ext = os.path.splitext(path)
    return stem + '.recovered' + (ext or '.mcap')


def recover(path: str, out: str | None = None) -> Recovery:
    """Copy every complete record of ``path`` into a new, indexed file ``out``.

    Raises BagError when ``path`` is not an MCAP file and RecordingError when ``out`` exists
    or cannot be written (it is then removed again).
    """
    out = os.path.abspath(out or default_out(path))
    run = bag.RunFile(path)
    stream = bag.records(run)
    try:
        first = next(stream)  # a non-MCAP file raises BagError here, before out exists
    except StopIteration:
        raise bag.BagError(f'{path} holds no MCAP records') from None
    if not isinstance(first, Header):
        raise bag.BagError(f'{path} does not start with an MCAP header')
    try:
        target = open(out, 'xb')  # never replace an existing file
    except FileExistsError:
        raise RecordingError(f'{out} exists; refusing to overwrite it (name another '
                             'output file)') from None
    except OSError as exc:
        raise RecordingError(f'cannot create {out}: {exc}') from None
    try:
        with target:
            result = _copy(run, stream, first, target, path, out)
    except OSError as exc:
        os.unlink(out)
        raise RecordingError(f'writing {out} failed: {exc}; nothing was kept') from None
    return result


# A recovered file is written with record.compression's default, in mcap's own terms.
RECOVER_COMPRESSION = CompressionType[
    (RECORD_COMPRESSION[SPEC_BY_NAME['record.compression'].default] or 'none').upper()]


def _copy(run, stream, header, target, path, out) -> Recovery:
    writer = Writer(target, chunk_size=4 * 1024 * 1024, compression=RECOVER_COMPRESSION,
                    enable_data_crcs=True)
    writer.start(profile=header.profile, library=header.library)
    schemas: dict[int, int] = {}
    channels: dict[int, int] = {}
    topics: dict[int, dict] = {}
    result = Recovery(path, out, False, None, 0, 0)
    for record in stream:
        if isinstance(record, Schema) and record.id not in schemas:
            schemas[record.id] = writer.register_schema(record.name, record.encoding,
                                                        record.data)
        elif isinstance(record, Channel) and record.id not in channels:
            channels[record.id] = writer.register_channel(
                record.topic, record.message_encoding, schemas.get(record.schema_id, 0),
                dict(record.metadata))
            schema = run.schemas.get(record.schema_id)
            topics[record.id] = {
                'name': record.topic, 'type': schema.name if schema else '',
                'qos': record.metadata.get('offered_qos_profiles', ''),
                'hash': record.metadata.get('topic_type_hash', ''), 'count': 0}
        elif isinstance(record, Message) and record.channel_id in channels:
            writer.add_message(channels[record.channel_id], record.log_time, record.data,
                               record.publish_time, record.sequence)
            topics[record.channel_id]['count'] += 1
            result.messages += 1
            result.start_ns = (record.log_time if result.start_ns is None
                               else min(result.start_ns, record.log_time))
            result.end_ns = max(result.end_ns or record.log_time, record.log_time)
        elif isinstance(record, Metadata) and record.name != ROSBAG2_METADATA:
            writer.add_metadata(record.name, dict(record.metadata))
        elif isinstance(record, Attachment):
            writer.add_attachment(record.create_time, record.log_time, record.name,
                                  record.media_type, record.data)
        # Summary records of a complete source (indexes, statistics) are written anew.
    start = result.start_ns or 0
    text = bag_metadata(out, list(topics.values()), start, result.end_ns or start,
                        ros_distro())
    writer.add_metadata(ROSBAG2_METADATA, {'serialized_metadata': text,
                                           'ROS_DISTRO': ros_distro()})
    writer.finish()
    result.was_complete = run.complete
    result.had_footer = run.footer
    result.problem = run.problem
    result.kept_bytes = run.good_bytes
    result.source_bytes = run.size
    result.lost_chunks = run.lost_chunks
    result.lost_messages = sum(run.lost.values())
    result.counts = {run.topic_of(run.channels[i]): t['count'] for i, t in topics.items()}
    return result
