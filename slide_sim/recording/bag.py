"""Read slide_sim MCAP files as a stream, tolerating a file whose writer died.

The file is read record by record (no summary needed), so a recording cut short by SIGKILL,
a full disk or a crash yields every message up to its last complete chunk; ``complete`` then
stays False and ``problem`` says what ended the read.  Messages decode with mcap-ros2-support's
pure-Python CDR decoder, so nothing here needs rclpy or DDS.
"""

from dataclasses import dataclass, field
import json
from typing import Any, Iterator

from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Message, Metadata, Schema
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

    def parameters(self) -> dict[str, Any]:
        """Return the run's parameter values from the ``slide_sim`` metadata record."""
        meta = self.metadata.get(METADATA)
        if meta is None:
            raise BagError(f'{self.path} has no {METADATA!r} metadata record: it was not written '
                           'by slide_sim, or it was cut before its first flush')
        return {k: json.loads(v) for k, v in meta.items() if not k.startswith('slide_sim.')}


def messages(run: RunFile, topics: set[str] | None = None
             ) -> Iterator[tuple[str, int, bytes, Any]]:
    """Yield ``(topic, log_time_ns, data, decode)`` in file order; ``decode()`` gives the message.

    Raises BagError for a file that is not MCAP at all; a file that breaks off later ends the
    iteration with ``run.problem`` set.
    """
    factory = DecoderFactory()
    decoders: dict[int, Any] = {}
    try:
        stream = open(run.path, 'rb')
    except OSError as exc:
        raise BagError(f'cannot open {run.path}: {exc}') from None
    with stream:
        reader = StreamReader(stream, record_size_limit=1 << 30)
        records = reader.records
        try:
            first = True
            for record in records:
                first = False
                if isinstance(record, Schema):
                    run.schemas[record.id] = record
                elif isinstance(record, Channel):
                    run.channels[record.id] = record
                elif isinstance(record, Metadata):
                    run.metadata[record.name] = dict(record.metadata)
                elif isinstance(record, Message):
                    channel = run.channels.get(record.channel_id)
                    if channel is None or (topics is not None and channel.topic not in topics):
                        continue
                    yield channel.topic, record.log_time, record.data, _decoder(
                        run, factory, decoders, channel, record.data)
                elif isinstance(record, Footer):
                    run.complete = True
        except McapError as exc:
            if first:
                raise BagError(f'{run.path} is not an MCAP file ({exc})') from None
            run.problem = f'the file breaks off: {exc}'
        except Exception as exc:  # truncated or corrupt bytes surface as many error types
            if first:
                raise BagError(f'{run.path} is not an MCAP file ({exc})') from None
            run.problem = f'the file breaks off or is corrupt: {type(exc).__name__}: {exc}'
        if not run.complete and run.problem is None:
            run.problem = 'the file has no summary: its writer did not finish'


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
