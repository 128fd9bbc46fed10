"""A damaged summary or a damaged chunk length: read right, and said, by every reader.

The reference readers are mcap's own: its indexed reader (``make_reader``), which reads by the
summary's chunk indexes, and its ``StreamReader``.  Damage is made by hand at the byte
offsets the MCAP specification gives (footer: summary_start, summary_offset_start,
summary_crc; chunk index: chunk_start_offset, chunk_length).
"""

import os
import struct

from conftest import REPO, slide_sim_cli
from mcap.reader import make_reader
import pytest

from slide_sim.recording import bag

CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')
FOOTER = 8 + 29  # the closing magic and the footer record


cli = slide_sim_cli


@pytest.fixture
def recording(short_recording):
    return short_recording  # conftest's: one recording per worker for both file tests


def summary_records(blob: bytes) -> list[tuple[int, int, int]]:
    """(opcode, start, length) of each record of the summary section, by the footer."""
    start = struct.unpack_from('<Q', blob, len(blob) - FOOTER + 9)[0]
    end, out = len(blob) - FOOTER, []
    while start < end:
        opcode, length = struct.unpack_from('<BQ', blob, start)
        out.append((opcode, start, length))
        start += 9 + length
    return out


def all_messages(path) -> int:
    with open(path, 'rb') as stream:
        return sum(1 for _ in make_reader(stream).iter_messages())


def stream_read(path) -> tuple[bag.RunFile, int]:
    run = bag.RunFile(str(path))
    return run, sum(1 for _ in bag.messages(run))


def report_rows(path) -> dict[str, str]:
    out = cli('report', path)
    assert out.returncode == 0 and 'Traceback' not in out.stderr, out.stderr
    rows = {}
    for line in out.stdout.splitlines():
        for key in ('file complete', 'messages lost'):
            if line.startswith(key):
                rows[key] = line.split()[-1]
    return rows


def flip_summary(recording, target):
    """8 bytes flipped: 4 in the summary's first Schema record, 4 in a ChunkIndex record."""
    blob = bytearray(recording.read_bytes())
    records = summary_records(bytes(blob))
    schema = next(r for r in records if r[0] == 0x03)
    index = next(r for r in records if r[0] == 0x08)
    for _, start, _ in (schema, index):
        for k in range(4):
            blob[start + 9 + 20 + k] ^= 0x5A
    target.write_bytes(bytes(blob))
    return target


def test_a_summary_that_fails_its_crc_is_said_and_the_data_is_read_whole(recording, tmp_path):
    path = flip_summary(recording, tmp_path / 'summary.mcap')
    run, count = stream_read(path)
    assert count == all_messages(recording)
    assert not run.complete and 'summary section' in run.problem and 'CRC' in run.problem
    assert report_rows(path)['file complete'] == 'NO'


def test_a_damaged_summary_offset_start_is_said(recording, tmp_path):
    blob = bytearray(recording.read_bytes())
    at = len(blob) - FOOTER + 9 + 8  # summary_offset_start
    struct.pack_into('<Q', blob, at, struct.unpack_from('<Q', blob, at)[0] + 7)
    path = tmp_path / 'offsets.mcap'
    path.write_bytes(bytes(blob))
    run, count = stream_read(path)
    assert count == all_messages(recording)
    assert not run.complete and 'summary section' in run.problem
    assert report_rows(path)['file complete'] == 'NO'


def test_one_damaged_chunk_length_is_read_by_the_intact_index(recording, tmp_path):
    blob = bytearray(recording.read_bytes())
    indexes = [struct.unpack_from('<QQ', blob, start + 9 + 16)
               for opcode, start, _ in summary_records(bytes(blob)) if opcode == 0x08]
    assert len(indexes) >= 5
    chunk_start, chunk_length = sorted(indexes)[2]  # the third chunk
    assert blob[chunk_start] == 0x06 and struct.unpack_from(
        '<Q', blob, chunk_start + 1)[0] == chunk_length - 9
    struct.pack_into('<Q', blob, chunk_start + 1, 4_600_000_000_000_000_000)
    path = tmp_path / 'length.mcap'
    path.write_bytes(bytes(blob))
    whole = all_messages(recording)
    assert all_messages(path) == whole  # mcap's indexed reader reads by the summary
    run, count = stream_read(path)
    assert count == whole, run.problem
    assert not run.complete and 'damaged length' in run.problem and not run.lost_chunks
    rows = report_rows(path)
    assert rows == {'file complete': 'NO', 'messages lost': '0'}, rows
    out = tmp_path / 'recovered.mcap'
    rec = cli('recover', path, out)
    assert rec.returncode == 0 and 'Traceback' not in rec.stderr, rec.stderr
    assert all_messages(out) == whole


def test_a_damaged_length_with_a_damaged_summary_stops_where_the_damage_is(recording,
                                                                          tmp_path):
    """The other way round: the index is not trusted when the summary fails its CRC."""
    path = flip_summary(recording, tmp_path / 'both.mcap')
    blob = bytearray(path.read_bytes())
    indexes = sorted(struct.unpack_from('<Q', recording.read_bytes(), start + 9 + 16)[0]
                     for opcode, start, _ in summary_records(recording.read_bytes())
                     if opcode == 0x08)
    struct.pack_into('<Q', blob, indexes[2] + 1, 4_600_000_000_000_000_000)
    path.write_bytes(bytes(blob))
    run, count = stream_read(path)
    assert 0 < count < all_messages(recording)
    assert not run.complete and 'damaged length' in run.problem
