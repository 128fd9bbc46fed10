"""Read slide_sim MCAP files as a stream, tolerating a file whose writer died.

The file is read record by record (no summary needed), so a recording cut short by SIGKILL,
a full disk or a crash yields every message up to its last complete chunk; ``complete`` then
stays False and ``problem`` says what ended the read.  Messages decode with mcap-ros2-support's
pure-Python CDR decoder, so nothing here needs rclpy or DDS.

Topic names: files record the fully qualified names the topics were published on
(``/line2/trolley/pose``); files written before that have the names as the code has them
(``trolley/pose``).  :func:`messages` yields the name as the code has it either way, through
the ``slide_sim.topics`` map of the file's metadata, so every reader asks for ``trolley/pose``.
"""

from dataclasses import dataclass, field
from io import BytesIO
import json
import os
import struct
from typing import Any, Iterator
import zlib

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Message,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.stream_reader import CRCValidationError, breakup_chunk
from mcap_ros2.decoder import DecoderFactory

from slide_sim.core import params_file
from slide_sim.core.units import METADATA, SIM_EPOCH_NS


class BagError(ValueError):
    """The file cannot be read as a slide_sim recording; the message says why."""


@dataclass
class RunFile:
    """What a stream read of one file found; filled in while :func:`messages` runs."""

    path: str
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    schemas: dict[int, Schema] = field(default_factory=dict)
    complete: bool = False
    problem: str | None = None
    good_bytes: int = 0  # where the last complete record ends
    library: str = ''  # the writer, from the MCAP header
    damaged: int = 0  # messages skipped by messages() for a damaged time stamp
    footer: bool = False  # a footer record was read (complete also needs the closing magic)
    size: int = 0  # of the file
    chunks: int = 0  # chunks read, good or bad
    lost_chunks: int = 0  # chunks skipped: CRC mismatch or not decompressible
    unchecked_chunks: int = 0  # chunks written without a CRC (nothing to check them by)
    lost: dict[int, int] = field(default_factory=dict)  # channel id -> messages in lost chunks
    lost_ranges: list[tuple[int, int]] = field(default_factory=list)  # their log times, ns
    lost_reasons: set[str] = field(default_factory=set)
    bad_records: list[str] = field(default_factory=list)  # records that could not be parsed
    crc_mismatch: bool = False  # the data section CRC of the DataEnd record does not match
    summary_problem: str | None = None  # the summary fails its CRC (or its offsets are wrong)
    repaired: list[str] = field(default_factory=list)  # records read by the summary's index
    late: int = 0  # messages skipped by messages(): stamped after the recorded run's end
    late_ns: int = 0  # the latest such stamp
    late_bound_ns: int | None = None  # the end they were judged against
    late_by_channel: dict[int, int] = field(default_factory=dict)
    _local: dict[int, str] = field(default_factory=dict, repr=False)

    @property
    def namespace(self) -> str:
        """The namespace the run was recorded in (``/`` for files that do not say)."""
        return self.metadata.get(METADATA, {}).get('slide_sim.namespace', '/')

    def local_name(self, topic: str) -> str:
        """Return the name the code gives the recorded ``topic`` (``trolley/pose``, ``/clock``).

        New files carry the map; old ones recorded the code's names.  A file without the
        map that has absolute names (``ros2 bag record``) is read as recorded in ``/``.
        """
        meta = self.metadata.get(METADATA, {})
        mapping = meta.get('slide_sim.topics')
        if mapping:
            for local, recorded in json.loads(mapping).items():
                if recorded == topic:
                    return local
        if topic.startswith('/') and '/' in topic[1:]:
            return topic[1:]
        return topic

    def topic_of(self, channel: Channel) -> str:
        """Return the code's name of a channel (cached)."""
        name = self._local.get(channel.id)
        if name is None:
            name = self._local[channel.id] = self.local_name(channel.topic)
        return name

    def topic_list(self) -> str:
        """Return the recorded topics, for messages that say what a file holds."""
        return ', '.join(sorted(c.topic for c in self.channels.values())) or 'no channels'

    def lost_messages(self, topic: str, late: bool = False) -> int:
        """Messages of ``topic`` (the code's name) that were in chunks that failed to read.

        With ``late``, also those skipped for a stamp after the recorded run's end.
        """
        counts = dict(self.lost)
        if late:
            for cid, n in self.late_by_channel.items():
                counts[cid] = counts.get(cid, 0) + n
        return sum(n for cid, n in counts.items()
                   if cid in self.channels and self.topic_of(self.channels[cid]) == topic)

    def lost_text(self) -> str:
        """Say what the chunks that failed held (for ``problem``)."""
        reasons = ', '.join(sorted(self.lost_reasons))
        text = (f'{self.lost_chunks} of {self.chunks} chunks are damaged ({reasons}) and were '
                'skipped')
        if self.lost:
            total = sum(self.lost.values())
            poses = self.lost_messages('trolley/pose')
            text += f': {total} messages lost ({poses} trolley/pose)'
        epoch = self.epoch_ns()
        spans = [f'{(a - epoch) * 1e-9:.3f}-{(b - epoch) * 1e-9:.3f} s'
                 for a, b in self.lost_ranges[:5]]
        if spans:
            text += ', at t = ' + ', '.join(spans) + (' ...' if len(self.lost_ranges) > 5
                                                      else '')
        return text

    def late_text(self) -> str:
        epoch = self.epoch_ns()
        return (f'{self.late} message(s) stamped after the end of the recorded run (the '
                f'latest at t = {(self.late_ns - epoch) * 1e-9:.6g} s, the run ends by t = '
                f'{(self.late_bound_ns - epoch) * 1e-9:.6g} s by its own metadata and the '
                'messages around them) were skipped as damaged')

    def epoch_ns(self) -> int:
        """Log time of simulated t = 0 (``slide_sim.sim_epoch_ns``, else the usual 1 s)."""
        try:
            return int(self.metadata.get(METADATA, {}).get('slide_sim.sim_epoch_ns',
                                                               SIM_EPOCH_NS))
        except ValueError:
            return SIM_EPOCH_NS

    def end_bound_ns(self) -> int | None:
        """Return the latest log time the recorded run can have by its metadata, or None.

        ``sim.duration`` > 0 (plus a step) bounds it; 0 (run until shutdown) does not.
        """
        meta = self.metadata.get(METADATA, {})
        try:
            duration = float(json.loads(meta['sim.duration']))
            rate = float(json.loads(meta.get('sim.rate', '100.0')))
        except (KeyError, ValueError, TypeError):
            return None
        if not (duration > 0.0 and rate > 0.0) or duration > 1e9:
            return None
        return self.epoch_ns() + int(round((duration + 1.0 / rate) * 1e9))

    def parameters(self) -> dict[str, Any]:
        """Return the run's parameter values from the ``slide_sim`` metadata record."""
        meta = self.metadata.get(METADATA)
        if meta is None:
            raise BagError(f'{self.path} has no {METADATA!r} metadata record: it was not written '
                           'by slide_sim, or it was cut before its first flush')
        values = {}
        for key, text in meta.items():
            if key.startswith('slide_sim.'):
                continue
            try:
                values[key] = json.loads(text)
            except ValueError as exc:
                raise BagError(f'{self.path}: the {METADATA!r} metadata record is damaged: '
                               f'{key} = {text!r} is not a JSON value ({exc})') from None
        return values


# A slide_sim file's log times never go back by more than this (they follow simulated time,
# message by message); a message later than the next one by more is damaged.
BACKWARD_NS = 1_000_000_000
PARAMETER_EVENTS = '/parameter_events'


def messages(run: RunFile, topics: set[str] | None = None, recorded: bool = False
             ) -> Iterator[tuple[str, int, bytes, Any]]:
    """Yield ``(topic, log_time_ns, data, decode)`` in file order; ``decode()`` gives the message.

    ``topic`` is the code's name (``trolley/pose``), or with ``recorded`` the name in the
    file.  ``topics`` selects by either name.  Raises BagError for a file that is not MCAP at
    all; a file that breaks off later ends the iteration with ``run.problem`` set.

    A message of a slide_sim file stamped after the end of the recorded run is skipped and
    counted in ``run.late`` (a damaged stamp would send a player or a reproduction to wait
    for years): after ``sim.duration`` (as recorded, and as changed by a recorded parameter
    event) plus a step, or later than the message after it by more than ``BACKWARD_NS``.
    """
    factory = DecoderFactory()
    decoders: dict[int, Any] = {}
    held = None  # one message of look-ahead: its successor tells whether its stamp is sane
    bound = None
    bound_read = False
    for record in records(run):
        if not isinstance(record, Message):
            continue
        channel = run.channels.get(record.channel_id)
        if channel is None:
            continue
        ours = run.library.startswith(METADATA)
        if ours and record.log_time != record.publish_time:
            # slide_sim writes both times equal: one of them is damaged, and a corrupt
            # log time would send a player to wait for years.  Skip, and say so.
            run.damaged += 1
            continue
        if ours:
            if not bound_read:
                bound, bound_read = run.end_bound_ns(), True
            if channel.topic == PARAMETER_EVENTS:
                bound = _duration_change(run, factory, decoders, channel, record, bound)
            if bound is not None and record.log_time > bound:
                _late(run, record, bound)
                continue
            if held is not None and held[1].log_time > record.log_time + BACKWARD_NS:
                _late(run, held[1], record.log_time)
                held = None
        item = _item(run, factory, decoders, channel, record, topics, recorded)
        if not ours:
            if item is not None:
                yield item
            continue
        if held is not None and held[0] is not None:
            yield held[0]
        held = (item, record)
    if held is not None and held[0] is not None:
        yield held[0]


def _item(run, factory, decoders, channel, record, topics, recorded):
    local = run.topic_of(channel)
    if topics is not None and local not in topics and channel.topic not in topics:
        return None
    return ((channel.topic if recorded else local), record.log_time, record.data,
            _decoder(run, factory, decoders, channel, record.data))


def _late(run: RunFile, record: Message, bound: int) -> None:
    run.late += 1
    run.late_by_channel[record.channel_id] = run.late_by_channel.get(record.channel_id, 0) + 1
    run.late_ns = max(run.late_ns, record.log_time)
    run.late_bound_ns = bound if run.late_bound_ns is None else max(run.late_bound_ns, bound)


def _duration_change(run, factory, decoders, channel, record, bound):
    """Follow a recorded live change of ``sim.duration`` (the run then ends elsewhere)."""
    try:
        event = _decoder(run, factory, decoders, channel, record.data)()
        for p in event.changed_parameters:
            if p.name == 'sim.duration':
                duration = float(p.value.double_value)
                if duration > 0.0 and duration <= 1e9:
                    rate = float(json.loads(run.metadata[METADATA].get('sim.rate', '100.0')))
                    end = run.epoch_ns() + int(round((duration + 1.0 / rate) * 1e9))
                    return max(end, record.log_time + int(round(1e9 / rate)))
                return None
    except Exception:  # a damaged event: judged by the others
        pass
    return bound


def records(run: RunFile) -> Iterator[Any]:
    """Yield every record of the file in order (mcap.records), filling in ``run`` as it goes.

    Schemas, channels, metadata, ``complete`` and ``problem`` as in :func:`messages`;
    ``good_bytes`` is where the last complete record ends.  Every chunk is checked against
    its CRC (as mcap's ``StreamReader(validate_crcs=True)`` does) and the data section against
    the CRC in its DataEnd record.  A chunk that fails is skipped, the read goes on after it,
    and what it held is counted from the message indexes that follow it (``run.lost``).
    """
    stream = open_regular(run.path, 'recording')
    with stream:
        run.size = os.fstat(stream.fileno()).st_size
        reader = _Records(run, stream)
        yield from reader.read()
    if not run.complete and run.problem is None:
        run.problem = 'the file has no summary: its writer did not finish'
    notes = []
    if run.lost_chunks:
        notes.append(run.lost_text())
    if run.bad_records:
        more = f' and {len(run.bad_records) - 3} more' if len(run.bad_records) > 3 else ''
        notes.append(f'{len(run.bad_records)} damaged record(s) were skipped: '
                     + '; '.join(run.bad_records[:3]) + more)
    if run.repaired:
        notes.append('; '.join(run.repaired))
    if run.summary_problem:
        notes.append(run.summary_problem)
    if run.crc_mismatch and not run.lost_chunks and not run.repaired:
        notes.append('the data section fails its CRC check: bytes outside the chunks '
                     '(metadata, channels, indexes) are damaged')
    if run.damaged:
        notes.append(f'{run.damaged} message(s) with a damaged time stamp (log time differs '
                     'from publish time) were skipped')
    if run.late:
        notes.append(run.late_text())
    if notes:
        run.complete = False
        run.problem = '; '.join(([run.problem] if run.problem else []) + notes)


def open_regular(path: str, what: str = 'recording'):
    """Open ``path`` for reading; a FIFO, a folder or a device is refused (BagError) at once."""
    try:
        return params_file.open_regular(path)
    except params_file.NotRegularFile as exc:
        raise BagError(f'{path} is {exc.kind}: a {what} is read from a regular file') from None
    except OSError as exc:
        raise BagError(f'cannot open {path}: {exc.strerror or exc}') from None


MAGIC = b'\x89MCAP0\r\n'
RECORD_SIZE_LIMIT = 1 << 30  # a record (or a chunk's contents) larger than this is damage
_READERS = {
    Opcode.ATTACHMENT: Attachment.read, Opcode.ATTACHMENT_INDEX: AttachmentIndex.read,
    Opcode.CHANNEL: Channel.read, Opcode.CHUNK: Chunk.read, Opcode.CHUNK_INDEX: ChunkIndex.read,
    Opcode.DATA_END: DataEnd.read, Opcode.FOOTER: Footer.read, Opcode.HEADER: Header.read,
    Opcode.MESSAGE_INDEX: MessageIndex.read, Opcode.METADATA: Metadata.read,
    Opcode.METADATA_INDEX: MetadataIndex.read, Opcode.SCHEMA: Schema.read,
    Opcode.STATISTICS: Statistics.read, Opcode.SUMMARY_OFFSET: SummaryOffset.read,
}


class _Records:
    """The record loop of :func:`records`: framing, CRCs, and the accounting of losses."""

    def __init__(self, run: RunFile, stream):
        self.run = run
        self.stream = stream
        self.pos = 0
        self.crc = 0
        self.bad_chunk = False  # the last chunk failed: the message indexes after it count it
        self.summary_at: int | None = None  # where the summary section starts (after DataEnd)
        self.offsets_at: int | None = None  # where its first SummaryOffset record starts
        self.scrc = 0  # CRC of the summary section so far
        self._index: dict[int, int] | None = None  # chunk start -> chunk record length

    def _take(self, n: int) -> bytes:
        data = self.stream.read(n)
        self.pos += len(data)
        self.crc = zlib.crc32(data, self.crc)
        if self.summary_at is not None:
            self.scrc = zlib.crc32(data, self.scrc)
        return data

    def _chunk_index(self) -> dict[int, int]:
        """Return the chunk lengths of the summary's chunk indexes, if the summary is intact.

        Read from the footer at the end of the file; used only when the summary passes its CRC
        (an index that cannot be checked is not trusted): ``{chunk start: record length}``.
        """
        if self._index is not None:
            return self._index
        self._index = {}
        try:
            index = chunk_index(self.stream, self.run.size)
        except (OSError, ValueError, struct.error):
            index = None
        if index is not None:
            self._index = index
        return self._index

    def _repair_length(self, start: int, length: int) -> int | None:
        """Return the true length of the chunk at ``start`` by the summary's index, or None."""
        true = self._chunk_index().get(start)
        self.stream.seek(start + 9)  # back where the read was, whatever the index said
        self.pos = start + 9
        if true is None or true - 9 == length or true < 9:
            return None
        self.run.repaired.append(f'the chunk at byte {start} claims {length} bytes (a damaged '
                                 f"length); it was read by the summary's chunk index "
                                 f'({true - 9} bytes)')
        return true - 9

    def read(self) -> Iterator[Any]:
        run = self.run
        magic = self._take(len(MAGIC))
        if magic != MAGIC:
            raise BagError(f'{run.path} is not an MCAP file (it does not start with the MCAP '
                           'magic bytes)')
        run.good_bytes = self.pos
        first = True
        while True:
            crc_before, scrc_before = self.crc, self.scrc
            start = self.pos
            head = self._take(9)
            if not head:
                return  # no footer: the caller says so
            if len(head) < 9:
                return self._broken('it ends in the middle of a record (EndOfFile)')
            opcode, length = struct.unpack('<BQ', head)
            if opcode == Opcode.CHUNK and (length > RECORD_SIZE_LIMIT
                                           or start + 9 + length > run.size):
                # A chunk's length is damaged: the summary's chunk index, when it passes its
                # CRC, knows where the chunk ends (mcap's indexed reader reads by it).
                length = self._repair_length(start, length) or length
            if length > RECORD_SIZE_LIMIT:
                return self._broken(f'a record claims {length} bytes (damaged length)')
            body = self._take(length)
            if len(body) < length:
                return self._broken('it ends in the middle of a record (EndOfFile)')
            try:
                record = self._parse(opcode, body, length)
            except Exception as exc:  # damaged bytes surface as many error types
                if first:
                    raise BagError(f'{run.path} is not an MCAP file ({_describe(exc)})'
                                   ) from None
                # Its frame (opcode, length) was read whole: skip it and read on; a damaged
                # length shows as a broken frame next, or in the data section CRC.
                run.bad_records.append(f'{_name(opcode)} at byte {self.pos - length - 9} '
                                       f'({_describe(exc)})')
                run.good_bytes = self.pos
                continue
            if first and not isinstance(record, Header):
                raise BagError(f'{run.path} does not start with an MCAP header')
            first = False
            run.good_bytes = self.pos
            if record is None:  # an unknown record type: skipped, as MCAP readers must
                if run.library.startswith(METADATA):  # ... but slide_sim writes none
                    run.bad_records.append(f'an unknown record (opcode {opcode:#x}) at byte '
                                           f'{self.pos - length - 9}')
                continue
            if isinstance(record, Chunk):
                yield from self._chunk(record)
                continue
            if isinstance(record, MessageIndex):
                if self.bad_chunk:
                    run.lost[record.channel_id] = (run.lost.get(record.channel_id, 0)
                                                   + len(record.records))
            else:
                self.bad_chunk = False
            if self.summary_at is None or not isinstance(record, (Schema, Channel)):
                self._note(record)
            elif record.id not in (run.schemas if isinstance(record, Schema) else run.channels):
                self._note(record)  # the summary's copy is taken only where the data has none
            if isinstance(record, DataEnd):
                if record.data_section_crc not in (0, crc_before):
                    run.crc_mismatch = True
                self.summary_at, self.scrc = self.pos, 0
            elif isinstance(record, SummaryOffset) and self.offsets_at is None:
                self.offsets_at = start
            elif isinstance(record, Footer):
                self._check_summary(record, scrc_before, head + body[:16])
                if self._take(len(MAGIC)) != MAGIC:
                    return self._broken('the closing magic bytes after the footer are missing')
                run.good_bytes = self.pos
                run.complete = run.footer = True
                yield record
                return
            yield record

    def _check_summary(self, footer: Footer, scrc: int, head: bytes) -> None:
        """Check the footer's summary CRC and offsets against the summary just read.

        A reader that trusts the summary (an indexed reader: rosbags, mcap's) reads a damaged
        one wrongly; this reader read the data section itself, so a damaged summary costs
        nothing but is said (the file is then not complete).
        """
        run = self.run
        if self.summary_at is None:
            return
        summary_len = self.pos - len(head) - 4 - self.summary_at
        faults = []
        if footer.summary_crc and zlib.crc32(head, scrc) != footer.summary_crc:
            faults.append('fails its CRC check')
        expected_start = self.summary_at if summary_len > 0 else 0
        if footer.summary_start != expected_start:
            faults.append(f'is placed at byte {footer.summary_start} by the footer (it starts '
                          f'at byte {expected_start})')
        if footer.summary_offset_start not in (0, self.offsets_at or 0):
            faults.append(f'has its offsets placed at byte {footer.summary_offset_start} by '
                          f'the footer (they start at byte {self.offsets_at})')
        if faults:
            run.summary_problem = ('the summary section (indexes, statistics) ' + ' and '
                                   .join(faults) + ': it is damaged; the messages were read '
                                   'from the data section, not through it')

    def _parse(self, opcode: int, body: bytes, length: int):
        data = ReadDataStream(BytesIO(body))
        if opcode == Opcode.MESSAGE:
            return Message.read(data, length)
        reader = _READERS.get(opcode)
        return reader(data) if reader is not None else None

    def _chunk(self, chunk: Chunk) -> Iterator[Any]:
        run = self.run
        run.chunks += 1
        try:
            if chunk.uncompressed_size > RECORD_SIZE_LIMIT:
                raise ValueError(f'it claims {chunk.uncompressed_size} bytes uncompressed')
            if chunk.uncompressed_crc == 0:
                run.unchecked_chunks += 1
            inner = breakup_chunk(chunk, validate_crc=True)
        except Exception as exc:  # a CRC mismatch, or bytes zstd/lz4 cannot decompress
            self.bad_chunk = True
            run.lost_chunks += 1
            start, end = chunk.message_start_time, chunk.message_end_time
            if start <= end:
                run.lost_ranges.append((start, end))
            run.lost_reasons.add(_chunk_reason(exc))
            return
        self.bad_chunk = False
        for record in inner:
            self._note(record)
            yield record

    def _note(self, record) -> None:
        run = self.run
        if isinstance(record, Header):
            run.library = record.library
        elif isinstance(record, Schema):
            run.schemas[record.id] = record
        elif isinstance(record, Channel):
            run.channels[record.id] = record
        elif isinstance(record, Metadata):
            run.metadata[record.name] = dict(record.metadata)

    def _broken(self, reason: str, corrupt: bool = False) -> None:
        run = self.run
        run.complete = False
        where = f'after byte {run.good_bytes} of {run.size}'
        kind = 'breaks off or is corrupt' if corrupt else 'breaks off'
        run.problem = f'the file {kind} {where}: {reason}'


FOOTER_BYTES = 9 + 20  # opcode, length, summary_start, summary_offset_start, summary_crc


def chunk_index(stream, size: int) -> dict[int, int] | None:
    """Read the chunk indexes of an MCAP file's summary: ``{chunk start: chunk length}``.

    None unless the file ends in a footer whose summary passes its CRC (a non-zero one):
    an index that cannot be checked is not used to read past damage.
    """
    if size < len(MAGIC) * 2 + FOOTER_BYTES:
        return None
    stream.seek(size - len(MAGIC) - FOOTER_BYTES)
    tail = stream.read(FOOTER_BYTES + len(MAGIC))
    if tail[-len(MAGIC):] != MAGIC:
        return None
    opcode, length, start, _offsets, crc = struct.unpack('<BQQQI', tail[:FOOTER_BYTES])
    end = size - len(MAGIC) - FOOTER_BYTES
    if opcode != Opcode.FOOTER or length != 20 or crc == 0 or not 0 < start <= end:
        return None
    if end - start > RECORD_SIZE_LIMIT:
        return None
    stream.seek(start)
    summary = stream.read(end - start)
    if zlib.crc32(tail[:FOOTER_BYTES - 4], zlib.crc32(summary)) != crc:
        return None
    out = {}
    at = 0
    while at + 9 <= len(summary):
        op, n = struct.unpack_from('<BQ', summary, at)
        if at + 9 + n > len(summary):
            return None
        if op == Opcode.CHUNK_INDEX:
            index = ChunkIndex.read(ReadDataStream(BytesIO(summary[at + 9:at + 9 + n])))
            out[index.chunk_start_offset] = index.chunk_length
        at += 9 + n
    return out


def _name(opcode: int) -> str:
    try:
        return f'a {Opcode(opcode).name.lower()} record'
    except ValueError:
        return f'a record of opcode {opcode:#x}'


def _chunk_reason(exc: Exception) -> str:
    if isinstance(exc, CRCValidationError):
        return 'CRC mismatch'
    return _describe(exc)


def _describe(exc: Exception) -> str:
    """Name an exception, also one without a message (mcap's EndOfFile has none)."""
    text = str(exc)
    name = type(exc).__name__
    if name == 'EndOfFile':
        return 'it ends in the middle of a record (EndOfFile)'
    return f'{name}: {text}' if text else name


def _decoder(run, factory, cache, channel, data):
    def decode():
        fn = cache.get(channel.id)
        if fn is None:
            schema = run.schemas.get(channel.schema_id)
            fn = factory.decoder_for(channel.message_encoding, schema)
            if fn is None:
                raise BagError(f'{run.path}: channel {channel.topic} has no ros2msg schema')
            cache[channel.id] = fn
        return fn(data)
    return decode
