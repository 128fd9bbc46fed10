"""An MCAP writer with a step's messages in one call: mcap's ``Writer`` file, byte for byte.

The recorder writes 14-15 messages a step and, by default, closes a chunk every simulated
second. mcap's :class:`mcap.writer.Writer` does per message in Python (a
``Message`` object, four small writes, a seek to patch the length), and at each chunk end
writes every message index entry with two calls: in a ``max`` run that was as much as the
whole step without recording. :class:`StepWriter` keeps the open chunk in one ``bytearray``
and each channel's message index as one ``array('Q')``; :meth:`StepWriter.add_step` appends a
step's records with one join, and a chunk's indexes are written as one block each.

Everything else (the header, schemas, channels, metadata, chunk records, the summary, the
footer and its CRCs) is written with mcap's own record classes, in the order mcap's
``Writer`` writes them, so that for the same calls the two write the same bytes (the tests
compare them, with a chunk size small enough that chunks end inside a step). Only what the
recorder calls is here: no attachments (their index group is written, empty, as mcap writes
it), always chunked, every index.
"""

from array import array
import struct
import zlib

try:
    import lz4.frame
except ImportError:  # mcap has the same optional imports
    lz4 = None
try:
    import zstandard
except ImportError:
    zstandard = None

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.writer import LIBRARY_IDENTIFIER, MCAP0_MAGIC
import numpy as np

from slide_sim.core.params import RECORD_COMPRESSION

COMPRESSORS = tuple(RECORD_COMPRESSION.values())  # '': none

_MESSAGE_HEAD = struct.Struct('<BQHI')  # opcode, record length, channel, sequence
_TIMES = struct.Struct('<QQ')           # log time, publish time
_MESSAGE_FIXED = 2 + 4 + 8 + 8          # a message record's bytes before its data
_INDEX_HEAD = struct.Struct('<BQHI')    # opcode, record length, channel, entries' length


class _Plan:
    """The record layout of one stamp's messages: their channels and data lengths.

    ``parts`` is the list that ``b''.join`` makes the records of: each message's head
    (opcode, length, channel, sequence), then its times and its data, left empty here;
    ``offsets`` is where each record starts, from the first.
    """

    __slots__ = ('channels', 'parts', 'offsets', 'size')

    def __init__(self, sequence: int, channels: tuple[int, ...], lengths: tuple[int, ...]):
        if len(set(channels)) < len(channels):
            raise ValueError(f'a step has each channel once: {channels} repeats one '
                             '(add_message writes more on one channel at one stamp)')
        self.channels = channels
        self.parts, offsets, at = [], [], 0
        for channel, length in zip(channels, lengths, strict=True):
            self.parts += (_MESSAGE_HEAD.pack(Opcode.MESSAGE, _MESSAGE_FIXED + length, channel,
                                              sequence), b'', b'')
            offsets.append(at)
            at += _MESSAGE_HEAD.size + 16 + length
        self.offsets = np.array(offsets, dtype=np.uint64)
        self.size = at


class StepWriter:
    """Writes an MCAP file to ``stream`` (``write``, ``tell``, ``flush``), chunked.

    The calls and their meaning are those of :class:`mcap.writer.Writer` (chunked, all
    indexes, CRCs): :meth:`start`, :meth:`register_schema`, :meth:`register_channel`,
    :meth:`add_message`, :meth:`add_metadata`, :meth:`flush`, :meth:`finish`; and
    :meth:`add_step`, several messages with one stamp.  ``compression`` is ``'zstd'``,
    ``'lz4'`` or ``''``; ``data_crc`` adds the CRC over the data section (``DataEnd``).
    """

    def __init__(self, stream, chunk_size: int, compression: str = 'zstd',
                 data_crc: bool = True):
        if compression not in COMPRESSORS:
            raise ValueError(f'compression {compression!r}: one of {COMPRESSORS}')
        if (compression == 'zstd' and zstandard is None) or (compression == 'lz4'
                                                             and lz4 is None):
            raise ValueError(f'compression {compression!r}: its Python module is missing')
        self._stream = stream
        self.committed = 0  # the stream's length after the last whole record written
        self._chunk_size = chunk_size
        self._compression = compression
        self._data_crc_on = data_crc
        self._data_crc = 0
        self._records = RecordBuilder()    # records outside chunks, flushed to the stream
        self._schemas: dict[int, Schema] = {}
        self._channels: dict[int, Channel] = {}
        self._metadata_indexes: list[MetadataIndex] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._counts: dict[int, int] = {}  # channel -> messages in closed chunks
        self._message_count = 0
        self._start_time = 0
        self._end_time = 0
        self._metadata_count = 0
        self._chunk_count = 0
        # The open chunk: its records, times, message count and per-channel index entries
        # (log time, offset in the chunk), in the order of each channel's first message.
        self._chunk = bytearray()
        self._chunk_start = 0
        self._chunk_end = 0
        self._chunk_messages = 0
        # Where each stamp's records start in the chunk, per layout (array of log time,
        # offset pairs): the message indexes are made from these when the chunk ends.
        self._steps: dict[_Plan, array] = {}
        self._plans: dict[tuple, _Plan] = {}  # (sequence, channels, data lengths) -> layout

    # --- the data section -------------------------------------------------------------
    def start(self, profile: str = '', library: str = LIBRARY_IDENTIFIER) -> None:
        self._stream.write(MCAP0_MAGIC)
        if self._data_crc_on:
            self._data_crc = zlib.crc32(MCAP0_MAGIC, self._data_crc)
        Header(profile, library).write(self._records)
        self._flush()

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        schema = Schema(id=len(self._schemas) + 1, data=data, encoding=encoding, name=name)
        self._schemas[schema.id] = schema
        self._chunk_record(schema)
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int,
                         metadata: dict[str, str] | None = None) -> int:
        channel = Channel(id=len(self._channels) + 1, topic=topic,
                          message_encoding=message_encoding, schema_id=schema_id,
                          metadata=dict(metadata or {}))
        self._channels[channel.id] = channel
        self._chunk_record(channel)
        return channel.id

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self._flush()
        offset = self._stream.tell()
        self._metadata_count += 1
        Metadata(name=name, metadata=data).write(self._records)
        self._metadata_indexes.append(MetadataIndex(offset=offset,
                                                    length=self._records.count, name=name))
        self._flush()

    def add_message(self, channel_id: int, log_time: int, data: bytes,
                    publish_time: int, sequence: int = 0) -> None:
        """One message, as ``Writer.add_message`` (the chunk ends once past its size)."""
        self._append(self._plan(sequence, (channel_id,), (data,)), log_time, publish_time,
                     (data,))
        if len(self._chunk) > self._chunk_size:
            self._finalize_chunk()

    def add_step(self, ns: int, channels, datas) -> None:
        """Messages ``datas[i]`` on ``channels[i]``, all logged and published at ``ns``.

        The same bytes as ``add_message(channels[i], ns, datas[i], ns)`` for each in turn,
        in one append to the open chunk (message by message where the chunk would end
        inside the step).
        """
        if not len(channels):  # nothing recorded this step (record.topics left none of it)
            return
        plan = self._plan(0, channels, datas)
        if len(self._chunk) + plan.size > self._chunk_size:
            for channel, data in zip(channels, datas, strict=True):
                self.add_message(channel, ns, data, ns)
            return
        self._append(plan, ns, ns, datas)

    def flush(self) -> None:
        """End the open chunk (if it has a message) and push everything to the stream."""
        self._finalize_chunk()
        self._flush()
        self._stream.flush()

    # --- the summary --------------------------------------------------------------------
    def finish(self) -> None:
        """Write the last chunk, the summary and the footer (``Writer.finish``)."""
        self._finalize_chunk()
        DataEnd(self._data_crc).write(self._records)
        self._flush()
        summary_start = self._stream.tell()
        summary = RecordBuilder()
        offsets = []

        def group(opcode, records):
            start = summary.count
            for record in records:
                record.write(summary)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + start,
                                         group_length=summary.count - start))
        group(Opcode.SCHEMA, self._schemas.values())
        group(Opcode.CHANNEL, self._channels.values())
        group(Opcode.STATISTICS, [Statistics(
            attachment_count=0, channel_count=len(self._channels),
            channel_message_counts=self._counts, chunk_count=self._chunk_count,
            message_count=self._message_count, metadata_count=self._metadata_count,
            message_start_time=self._start_time, message_end_time=self._end_time,
            schema_count=len(self._schemas))])
        group(Opcode.CHUNK_INDEX, self._chunk_indexes)
        group(Opcode.ATTACHMENT_INDEX, [])
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        offset_start = summary_start + summary.count
        for offset in offsets:
            offset.write(summary)
        data = summary.end()
        crc = zlib.crc32(struct.pack('<BQQQ', Opcode.FOOTER, 8 + 8 + 4,
                                     summary_start if data else 0, offset_start),
                         zlib.crc32(data))
        self._stream.write(data)
        Footer(summary_start=summary_start if data else 0, summary_offset_start=offset_start,
               summary_crc=crc).write(self._records)
        self._flush()
        self._stream.write(MCAP0_MAGIC)

    def message_counts(self) -> dict[int, int]:
        """Messages written so far on each channel (those of the open chunk too)."""
        counts = dict(self._counts)
        for plan, steps in self._steps.items():
            for channel in plan.channels:
                counts[channel] = counts.get(channel, 0) + len(steps) // 2
        return counts

    def time_range(self) -> tuple[int, int]:
        """Return the first and last log time written so far, ns (0, 0 before any message)."""
        return self._start_time, self._end_time

    # --- inside ---------------------------------------------------------------------------
    def _times(self, ns: int) -> None:
        if self._message_count == 0 and not self._chunk_messages:
            self._start_time = ns
        elif ns < self._start_time:
            self._start_time = ns
        if ns > self._end_time:
            self._end_time = ns
        if not self._chunk_messages:
            self._chunk_start = self._chunk_end = ns
        else:
            if ns < self._chunk_start:
                self._chunk_start = ns
            if ns > self._chunk_end:
                self._chunk_end = ns

    def _plan(self, sequence: int, channels, datas) -> '_Plan':
        key = (sequence, tuple(channels), tuple(map(len, datas)))
        plan = self._plans.get(key)
        if plan is None:
            plan = self._plans[key] = _Plan(sequence, key[1], key[2])
        return plan

    def _append(self, plan: _Plan, log_time: int, publish_time: int, datas) -> None:
        """Append the records of ``plan`` to the open chunk; note where they start."""
        self._times(log_time)
        steps = self._steps.get(plan)
        if steps is None:
            steps = self._steps[plan] = array('Q')
        steps.append(log_time)
        steps.append(len(self._chunk))
        parts = plan.parts[:]
        parts[1::3] = (_TIMES.pack(log_time, publish_time),) * len(plan.channels)
        parts[2::3] = datas
        self._chunk += b''.join(parts)
        self._chunk_messages += len(plan.channels)

    def _indexes(self):
        """Return the open chunk's message index entries, per channel in mcap's order.

        mcap keeps them per channel in the order of the messages, the channels in the
        order of their first message in the chunk: ``(channel, entries)``, the entries
        ``(log time, offset in the chunk)`` as little-endian uint64 pairs.
        """
        plans = list(self._steps)
        ids = sorted({channel for plan in plans for channel in plan.channels})
        column = {channel: j for j, channel in enumerate(ids)}
        # Each layout's offset of each channel's record from the stamp's first, or -1.
        table = np.full((len(plans), len(ids)), -1, dtype=np.int64)
        for i, plan in enumerate(plans):
            table[i, [column[c] for c in plan.channels]] = plan.offsets
        rows = [np.frombuffer(self._steps[plan], dtype=np.uint64).reshape(-1, 2)
                for plan in plans]
        layout = np.repeat(np.arange(len(plans)), [len(r) for r in rows])
        rows = np.concatenate(rows).astype(np.int64)
        order = np.argsort(rows[:, 1])  # the stamps in file order
        rows, relative = rows[order], table[layout[order]]
        present = relative >= 0                     # stamp x channel
        offsets = rows[:, 1:] + relative
        first = np.where(present, offsets, np.iinfo(np.int64).max).min(axis=0)
        by_first = np.argsort(first)                # the channels in mcap's order
        present, offsets = present.T[by_first], offsets.T[by_first]
        entries = np.empty((int(present.sum()), 2), dtype='<u8')
        entries[:, 0] = np.broadcast_to(rows[:, 0], offsets.shape)[present]
        entries[:, 1] = offsets[present]
        data = memoryview(entries.tobytes())
        ends = (16 * np.cumsum(present.sum(axis=1))).tolist()
        return [(ids[k], data[start:end]) for k, start, end in
                zip(by_first.tolist(), [0, *ends[:-1]], ends, strict=True)]

    def _chunk_record(self, record) -> None:
        """Put a schema or channel record into the open chunk, where mcap's writer puts it."""
        builder = RecordBuilder()
        record.write(builder)
        self._chunk += builder.end()
        if len(self._chunk) > self._chunk_size:
            self._finalize_chunk()

    def _flush(self) -> None:
        data = self._records.end()
        if self._data_crc_on:
            self._data_crc = zlib.crc32(data, self._data_crc)
        self._stream.write(data)
        self.committed = self._stream.tell()

    def _finalize_chunk(self) -> None:
        """End the open chunk: compress it, write it and its message indexes.

        (Compressing in a background thread was tried: the node's recorded run and a
        headless one took the same wall time with it as without, so it is not done.)
        """
        if not self._chunk_messages:
            return
        self._chunk_count += 1
        indexes = self._indexes()
        for channel, body in indexes:
            self._counts[channel] = self._counts.get(channel, 0) + len(body) // 16
        self._message_count += self._chunk_messages
        data, start, end = self._chunk, self._chunk_start, self._chunk_end
        self._chunk = bytearray()
        self._chunk_messages = 0
        self._steps = {}
        self._write_chunk(data, start, end, indexes)

    def _write_chunk(self, data: bytearray, start: int, end: int, indexes) -> None:
        """Compress and write one chunk and its message indexes (``Writer``'s order)."""
        if self._compression == 'zstd':
            packed = zstandard.compress(data)
        elif self._compression == 'lz4':
            packed = lz4.frame.compress(data)
        else:
            packed = data
        chunk = Chunk(compression=self._compression, data=packed, message_start_time=start,
                      message_end_time=end, uncompressed_crc=zlib.crc32(data),
                      uncompressed_size=len(data))
        self._flush()
        chunk_start = self._stream.tell()
        chunk.write(self._records)
        chunk_length = self._records.count
        self._flush()
        index_start = self._stream.tell()
        offsets, blocks, at = {}, [], 0
        for channel, body in indexes:
            offsets[channel] = index_start + at
            blocks += (_INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 2 + 4 + len(body), channel,
                                        len(body)), body)  # one block per channel
            at += _INDEX_HEAD.size + len(body)
        self._records.write(b''.join(blocks))
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=start, message_end_time=end, chunk_start_offset=chunk_start,
            chunk_length=chunk_length, message_index_offsets=offsets,
            message_index_length=at, compression=self._compression,
            compressed_size=len(packed), uncompressed_size=len(data)))
        self._flush()
