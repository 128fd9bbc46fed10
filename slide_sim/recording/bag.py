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
import json
import os
from typing import Any, Iterator

from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory

from slide_sim.core.units import METADATA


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

    def parameters(self) -> dict[str, Any]:
        """Return the run's parameter values from the ``slide_sim`` metadata record."""
        meta = self.metadata.get(METADATA)
        if meta is None:
            raise BagError(f'{self.path} has no {METADATA!r} metadata record: it was not written '
                           'by slide_sim, or it was cut before its first flush')
        return {k: json.loads(v) for k, v in meta.items() if not k.startswith('slide_sim.')}


def messages(run: RunFile, topics: set[str] | None = None, recorded: bool = False
             ) -> Iterator[tuple[str, int, bytes, Any]]:
    """Yield ``(topic, log_time_ns, data, decode)`` in file order; ``decode()`` gives the message.

    ``topic`` is the code's name (``trolley/pose``), or with ``recorded`` the name in the
    file.  ``topics`` selects by either name.  Raises BagError for a file that is not MCAP at
    all; a file that breaks off later ends the iteration with ``run.problem`` set.
    """
    factory = DecoderFactory()
    decoders: dict[int, Any] = {}
    for record in records(run):
        if isinstance(record, Message):
            channel = run.channels.get(record.channel_id)
            if channel is None:
                continue
            if record.log_time != record.publish_time and run.library.startswith(METADATA):
                # slide_sim writes both times equal: one of them is damaged, and a corrupt
                # log time would send a player to wait for years.  Skip, and say so.
                run.damaged += 1
                continue
            local = run.topic_of(channel)
            if topics is not None and local not in topics and channel.topic not in topics:
                continue
            yield (channel.topic if recorded else local), record.log_time, record.data, \
                _decoder(run, factory, decoders, channel, record.data)


def records(run: RunFile) -> Iterator[Any]:
    """Yield every record of the file in order (mcap.records), filling in ``run`` as it goes.

    Schemas, channels, metadata, ``complete`` and ``problem`` as in :func:`messages`;
    ``good_bytes`` is where the last complete record ends.
    """
    try:
        stream = open(run.path, 'rb')
        run.size = os.fstat(stream.fileno()).st_size
    except OSError as exc:
        raise BagError(f'cannot open {run.path}: {exc}') from None
    with stream:
        reader = StreamReader(stream, record_size_limit=1 << 30)
        try:
            first = True
            for record in reader.records:
                first = False
                run.good_bytes = stream.tell()
                if isinstance(record, Header):
                    run.library = record.library
                elif isinstance(record, Schema):
                    run.schemas[record.id] = record
                elif isinstance(record, Channel):
                    run.channels[record.id] = record
                elif isinstance(record, Metadata):
                    run.metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Footer):
                    run.complete = run.footer = True
                yield record
        except Exception as exc:  # truncated or corrupt bytes surface as many error types
            if first:
                raise BagError(f'{run.path} is not an MCAP file ({_describe(exc)})') from None
            # A footer without the closing magic is still a broken file.
            run.complete = False
            where = f'after byte {run.good_bytes} of {run.size}'
            kind = 'breaks off' if isinstance(exc, McapError) else 'breaks off or is corrupt'
            run.problem = f'the file {kind} {where}: {_describe(exc)}'
        if not run.complete and run.problem is None:
            run.problem = 'the file has no summary: its writer did not finish'
        if run.damaged:
            note = (f'{run.damaged} message(s) with a damaged time stamp (log time differs '
                    'from publish time) were skipped')
            run.problem = f'{run.problem}; {note}' if run.problem else note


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
