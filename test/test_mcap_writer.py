"""slide_sim's MCAP writer writes mcap's Writer's file, byte for byte, and mcap reads it back.

The reference is mcap's own ``Writer`` (mcap-python), given the same calls: the same
header, chunks, message indexes, summary, CRCs. Chunk sizes small enough that chunks end
inside a step exercise the path where a step goes message by message.
"""

import io
import random

from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
import pytest

from slide_sim.recording.mcap_writer import StepWriter

MCAP_COMPRESSION = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                    '': CompressionType.NONE}


def _script(seed: int):
    """Return a recording's calls: schemas, channels, steps, single messages, metadata, flushes."""
    rng = random.Random(seed)
    calls = [('schema', f'pkg/msg/T{i}', b'float64 x\n' * (i + 1)) for i in range(3)]
    calls += [('channel', f'/topic{i}', 1 + i % 3, {'k': str(i)}) for i in range(6)]
    ns = 1_000
    for step in range(300):
        ns += rng.choice((10_000_000, 10_000_000, 0, 7))  # repeated stamps too
        channels = [c for c in range(1, 7) if rng.random() < 0.8] or [1]
        datas = [rng.randbytes(rng.choice((24, 24, 100, 300 + c))) for c in channels]
        calls.append(('step', ns, channels, datas))
        if rng.random() < 0.1:
            calls.append(('message', rng.randint(1, 6), max(0, ns - rng.randint(0, 5_000)),
                          rng.randbytes(rng.randint(0, 64))))
        if rng.random() < 0.05:
            calls.append(('flush',))
        if rng.random() < 0.05:
            calls.append(('step', ns + 1, [], []))  # a step with nothing recorded
        if step == 150:
            calls.append(('channel', '/late', 2, {}))  # a channel first written mid-file
        if step > 150 and rng.random() < 0.3:
            calls.append(('step', ns, [7], [rng.randbytes(40)]))
        if rng.random() < 0.02:
            calls.append(('metadata', f'm{step}', {'a': str(step)}))
    calls.append(('metadata', 'rosbag2', {'serialized_metadata': 'x: 1\n'}))
    return calls


def _write(writer, calls) -> None:
    writer.start(profile='ros2', library='the same library')
    for call in calls:
        kind, *args = call
        if kind == 'schema':
            writer.register_schema(args[0], 'ros2msg', args[1])
        elif kind == 'channel':
            writer.register_channel(args[0], 'cdr', args[1], args[2])
        elif kind == 'message':
            writer.add_message(args[0], args[1], args[2], args[1])
        elif kind == 'step':
            if isinstance(writer, StepWriter):
                writer.add_step(*args)
            else:
                for channel, data in zip(args[1], args[2], strict=True):
                    writer.add_message(channel, args[0], data, args[0])
        elif kind == 'flush':
            writer.flush()
        elif kind == 'metadata':
            writer.add_metadata(*args)
    writer.finish()


@pytest.mark.parametrize('compression', ['zstd', 'lz4', ''])
@pytest.mark.parametrize('chunk_size', [64 * 1024 * 1024, 4096, 700])
def test_the_file_is_mcaps_byte_for_byte(compression, chunk_size):
    for seed in range(3):
        calls = _script(seed)
        ours, theirs = io.BytesIO(), io.BytesIO()
        _write(StepWriter(ours, chunk_size, compression), calls)
        _write(Writer(theirs, chunk_size=chunk_size, compression=MCAP_COMPRESSION[compression],
                      enable_data_crcs=True), calls)
        assert ours.getvalue() == theirs.getvalue(), (seed, compression, chunk_size)


def test_mcap_reads_every_message_back_with_its_counts():
    calls = _script(7)
    out = io.BytesIO()
    writer = StepWriter(out, 4096, 'zstd')
    _write(writer, calls)
    expected = []
    for kind, *args in calls:
        if kind == 'step':
            expected += [(c, args[0], d) for c, d in zip(args[1], args[2], strict=True)]
        elif kind == 'message':
            expected.append((args[0], args[1], args[2]))
    reader = make_reader(io.BytesIO(out.getvalue()), validate_crcs=True)
    got = [(m.channel_id, m.log_time, m.data)
           for _, _, m in reader.iter_messages(log_time_order=False)]
    assert got == expected
    summary = reader.get_summary()
    counts = {}
    for channel, _, _ in expected:
        counts[channel] = counts.get(channel, 0) + 1
    assert summary.statistics.channel_message_counts == counts
    assert writer.message_counts() == counts
    assert summary.statistics.message_count == len(expected)


def test_counts_include_the_open_chunk():
    writer = StepWriter(io.BytesIO(), 1 << 20, 'zstd')
    writer.start()
    schema = writer.register_schema('pkg/msg/T', 'ros2msg', b'float64 x\n')
    a = writer.register_channel('/a', 'cdr', schema)
    b = writer.register_channel('/b', 'cdr', schema)
    writer.add_step(5, [a, b], [b'x' * 8, b'y' * 8])
    writer.flush()
    writer.add_step(6, [a], [b'x' * 8])
    assert writer.message_counts() == {a: 2, b: 1}


def test_an_unknown_compression_is_refused_with_the_allowed_ones():
    with pytest.raises(ValueError, match="'zstd', 'lz4', ''"):
        StepWriter(io.BytesIO(), 1024, 'gzip')


class _FailingStream(io.BytesIO):
    """A stream whose write fails once ``budget`` bytes have been written (a full disk)."""

    def __init__(self, budget):
        super().__init__()
        self.budget = budget

    def write(self, data):
        if self.tell() + len(data) > self.budget:
            raise OSError(28, 'No space left on device')
        return super().write(data)


def test_after_a_failed_write_the_committed_length_ends_on_a_whole_record():
    # The recorder cuts a file whose write failed back to ``committed``: what is kept must
    # read record by record, chunks with their message indexes.
    stream = _FailingStream(6000)
    writer = StepWriter(stream, 1 << 20, 'lz4')
    writer.start()
    schema = writer.register_schema('pkg/msg/T', 'ros2msg', b'float64 x\n')
    channel = writer.register_channel('/a', 'cdr', schema)
    rng = random.Random(1)
    with pytest.raises(OSError, match='No space'):
        for k in range(2000):
            writer.add_step(k, [channel], [rng.randbytes(100)])
            if k % 20 == 19:
                writer.flush()
    assert 0 < writer.committed <= 6000 and len(stream.getvalue()) == writer.committed
    records = []
    with pytest.raises(EndOfFile):  # no footer: the file stops after its last whole record
        for record in StreamReader(io.BytesIO(stream.getvalue()), skip_magic=False,
                                   emit_chunks=True).records:
            records.append(type(record).__name__)
    assert records.count('Chunk') >= 2 and records[-1] == 'MessageIndex'
