"""Data integrity of files: damaged chunks, inputs never overwritten, hostile recordings.

Every reader of a recording goes through :mod:`slide_sim.recording.bag`, which checks each
chunk's CRC (mcap's own ``StreamReader(validate_crcs=True)`` is the reference that the
damage is real) and counts what a damaged chunk held.  Each case runs the installed tools
as a user does, with a subprocess timeout, and checks the exit status and the words.
"""

import io
import json
import os
import struct
import subprocess

from conftest import REPO, bin_dir, slide_sim_cli
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
import pytest

from slide_sim import analysis
from slide_sim.recording import bag

BIN = bin_dir()
CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')


cli = slide_sim_cli


def no_traceback(out):
    assert 'Traceback' not in out.stdout + out.stderr, out.stderr


def last_json(out):
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.fixture
def recording(short_recording):
    return short_recording  # conftest's: one recording per worker for both file tests


def chunk_data_offsets(blob: bytes) -> list[tuple[int, int]]:
    """(start, length) of the compressed data of every chunk record, by walking the records."""
    pos, found = 8, []
    while pos + 9 <= len(blob):
        opcode, length = struct.unpack_from('<BQ', blob, pos)
        if opcode == 0x06:
            body = pos + 9
            name = struct.unpack_from('<I', blob, body + 28)[0]
            size = struct.unpack_from('<Q', blob, body + 32 + name)[0]
            found.append((body + 40 + name, size))
        pos += 9 + length
    return found


def damaged(source, target, how: str, which: int = 3):
    blob = bytearray(source.read_bytes())
    start, size = chunk_data_offsets(bytes(blob))[which]
    middle = start + size // 3
    if how == 'zeroed':
        blob[middle:middle + 4096] = bytes(min(4096, size - size // 3))
    else:  # 8 bits flipped, one in each of 8 bytes
        for bit in range(8):
            blob[middle + 31 * bit] ^= 1 << bit
    target.write_bytes(bytes(blob))
    return target


@pytest.mark.parametrize('how', ['zeroed', 'flipped'])
def test_damage_inside_a_chunk_is_found_counted_and_never_called_complete(recording, tmp_path,
                                                                         how):
    path = damaged(recording, tmp_path / f'{how}.mcap', how)
    # The reference reader agrees that the file is damaged (a CRC or a zstd error).
    with pytest.raises(Exception) as info:
        for _ in StreamReader(io.BytesIO(path.read_bytes()), validate_crcs=True).records:
            pass
    assert info.type.__name__ in ('CRCValidationError', 'ZstdError'), info.value
    whole = analysis.load(str(recording))
    run = analysis.load(str(path))
    lost = len(whole['trolley/pose']['t']) - len(run['trolley/pose']['t'])
    assert lost > 0 and not run.complete
    assert 'damaged' in run.problem and f'{lost} trolley/pose' in run.problem
    assert run.summary['complete'] is False and run.summary['lost_messages'] >= lost
    # Every pose that was read is one the writer wrote (no garbage from the bad chunk).
    good = set(whole['trolley/pose']['t'])
    assert set(run['trolley/pose']['t']) <= good

    report = cli('report', path)
    no_traceback(report)
    assert report.returncode == 0
    row = next(line for line in report.stdout.splitlines() if line.startswith('file complete'))
    assert row.split()[-1] == 'NO'
    assert 'chunks are damaged' in report.stderr

    redo = cli('simulate', '--from-recording', path, '--json')
    no_traceback(redo)
    summary = last_json(redo)
    assert summary['matches_recording'] is False
    assert any('lost' in why for why in summary['mismatch'])

    out = tmp_path / f'{how}.recovered.mcap'
    rec = cli('recover', path, out)
    assert rec.returncode == 0, rec.stderr
    assert 'nothing was lost' not in rec.stdout and 'salvaged around 1 damaged chunk' in rec.stdout
    # The salvaged file passes the reference reader's CRC checks and holds every good pose.
    with open(out, 'rb') as stream:
        poses = sum(1 for _, channel, _ in make_reader(stream).iter_messages()
                    if channel.topic.endswith('trolley/pose'))
    for _ in StreamReader(io.BytesIO(out.read_bytes()), validate_crcs=True).records:
        pass
    assert poses == len(run['trolley/pose']['t'])


def test_an_undamaged_file_passes_every_crc_and_is_complete(recording):
    run = bag.RunFile(str(recording))
    count = sum(1 for _ in bag.messages(run))
    assert run.complete and run.problem is None and run.chunks >= 10 and not run.lost_chunks
    with open(recording, 'rb') as stream:
        assert count == sum(1 for _ in make_reader(stream).iter_messages())


def test_a_damaged_byte_outside_the_chunks_fails_the_data_section_crc(recording, tmp_path):
    blob = bytearray(recording.read_bytes())
    i = blob.index(b'slide_sim simulate')  # a value in the metadata record, outside the chunks
    blob[i + 3] ^= 0x01
    path = tmp_path / 'meta.mcap'
    path.write_bytes(bytes(blob))
    run = bag.RunFile(str(path))
    for _ in bag.messages(run):
        pass
    assert run.crc_mismatch and not run.complete and 'outside the chunks' in run.problem


def test_a_damaged_metadata_json_is_refused_with_the_key(recording, tmp_path):
    blob = bytearray(recording.read_bytes())
    key = b'body.mass'
    i = blob.index(key)
    # The value follows its 4-byte length: make its first character a JSON syntax error.
    blob[i + len(key) + 4] = ord('{')
    path = tmp_path / 'json.mcap'
    path.write_bytes(bytes(blob))
    for args in (['simulate', '--from-recording', path], ['report', path]):
        out = cli(*args)
        no_traceback(out)
        assert out.returncode == 2 and 'body.mass' in out.stderr and 'JSON' in out.stderr


def test_a_reproduction_that_runs_past_or_short_of_the_recording_does_not_match():
    from slide_sim.recording.headless import HeadlessResult
    short = HeadlessResult(None, states=21, recorded=41, compared=21, identical=21)
    past = HeadlessResult(None, states=41, recorded=21, compared=21, identical=21)
    same = HeadlessResult(None, states=21, recorded=21, compared=21, identical=21)
    assert not short.matches and 'short of' in short.mismatch()[0]
    assert not past.matches and 'past' in past.mismatch()[0]
    assert same.matches and same.mismatch() == []


def test_a_stop_on_arrival_recording_is_reproduced_to_its_last_state(tmp_path):
    path = tmp_path / 'arrival.mcap'
    made = cli('simulate', 'paper_short_mass', '--stop-on-arrival', '--out', path, '--json')
    assert made.returncode == 0, made.stderr
    recorded = last_json(made)
    assert recorded['stop_reason'] == 'arrival'
    redo = last_json(cli('simulate', '--from-recording', path, '--json'))
    # It ends where the recording ends: inside the last step, at the arrival.
    assert redo['reproduced_steps'] == recorded['steps']
    assert redo['recorded_states'] == recorded['steps'] + 1
    assert redo['sim_time_s'] == recorded['sim_time_s']
    assert redo['matches_recording'] is True and redo['mismatch'] == []


def rewrite(source, target, change_message=None, change_meta=None, change_channel=None):
    """Copy a recording record by record (mcap's Writer), changing what the callbacks say."""
    from mcap.records import Channel, Message, Metadata, Schema
    from mcap.writer import Writer
    run = bag.RunFile(str(source))
    with open(target, 'wb') as stream:
        writer = Writer(stream)
        writer.start(profile='ros2', library=next(iter([run.library])) or 'slide_sim')
        schemas, channels, index = {}, {}, {}
        for record in bag.records(run):
            if isinstance(record, Schema):
                schemas[record.id] = writer.register_schema(record.name, record.encoding,
                                                            record.data)
            elif isinstance(record, Channel) and record.id not in channels:
                schema_id = schemas[record.schema_id]
                if change_channel:
                    schema_id = change_channel(writer, record, schema_id)
                channels[record.id] = writer.register_channel(
                    record.topic, record.message_encoding, schema_id, dict(record.metadata))
                index[record.id] = record.topic
            elif isinstance(record, Metadata):
                data = dict(record.metadata)
                if change_meta and record.name == 'slide_sim':
                    data = change_meta(data)
                writer.add_metadata(record.name, data)
            elif isinstance(record, Message):
                log, data = record.log_time, record.data
                if change_message:
                    log, data = change_message(index[record.channel_id], log, data)
                writer.add_message(channels[record.channel_id], log, data, log)
        writer.finish()
    return target


def late(at_pose: int, seconds: float = 1e6):
    state = {'poses': 0}

    def change(topic, log, data):
        if topic.endswith('trolley/pose'):
            state['poses'] += 1
            if state['poses'] == at_pose:
                log += int(seconds * 1e9)
        return log, data
    return change


@pytest.mark.parametrize('where, duration', [(200, None), (501, None), (200, '0.0')],
                         ids=['middle', 'last', 'middle-of-an-endless-run'])
def test_a_message_stamped_1e6_s_late_is_skipped_and_the_reproduction_ends(
        recording, tmp_path, where, duration):
    meta = (lambda d: {**d, 'sim.duration': duration}) if duration else None
    path = rewrite(recording, tmp_path / 'late.mcap', late(where), meta)
    run = bag.RunFile(str(path))
    poses = sum(1 for _ in bag.messages(run, {'trolley/pose'}))
    assert run.late == 1 and poses == 500 and 'after the end of the recorded run' in run.problem
    redo = cli('simulate', '--from-recording', path, '--json', timeout=120)
    no_traceback(redo)
    summary = last_json(redo)
    assert summary['sim_time_s'] <= 5.0 and 'after the end of the recorded run' in redo.stderr
    assert summary['matches_recording'] is False  # a state is missing: it cannot be compared
    replay = subprocess.run([os.path.join(BIN, 'zipline_replay'), str(path), '--rate', '100'],
                            capture_output=True, text=True, timeout=120)
    assert replay.returncode == 0, replay.stderr
    assert 'after the end of the recorded run' in replay.stdout + replay.stderr


def test_a_foreign_type_on_trolley_pose_is_refused_with_the_type(recording, tmp_path):
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    text = serialize_message(String(data='not a pose'))

    def to_string(writer, channel, schema_id):
        if channel.topic.endswith('trolley/pose'):
            return writer.register_schema('std_msgs/msg/String', 'ros2msg', b'string data')
        return schema_id

    def data(topic, log, payload):
        return log, text if topic.endswith('trolley/pose') else payload
    path = rewrite(recording, tmp_path / 'string.mcap', data, change_channel=to_string)
    for args in (['report', path], ['simulate', '--from-recording', path]):
        out = cli(*args)
        no_traceback(out)
        assert out.returncode == 2 and 'std_msgs/msg/String' in out.stderr, out.stderr


def test_a_fifo_as_input_is_refused_at_once_by_every_reader(tmp_path):
    fifo = tmp_path / 'run.mcap'
    os.mkfifo(fifo)
    for command in ([os.path.join(BIN, 'slide_sim'), 'report', str(fifo)],
                    [os.path.join(BIN, 'slide_sim'), 'recover', str(fifo)],
                    [os.path.join(BIN, 'slide_sim'), 'simulate', '--from-recording', str(fifo)],
                    [os.path.join(BIN, 'zipline_replay'), str(fifo)]):
        out = subprocess.run(command, capture_output=True, text=True, timeout=60)
        assert out.returncode == 2, (command, out.stderr)
        assert 'FIFO' in out.stdout + out.stderr and 'Traceback' not in out.stderr, out.stderr
    assert not (tmp_path / 'run.recovered.mcap').exists()


def test_a_reproduction_never_overwrites_its_input(tmp_path):
    source = tmp_path / 'own.mcap'
    made = cli('simulate', 'zipline', '--duration', '0.5', '--out', source,
               '--set', 'record.overwrite=true')
    assert made.returncode == 0, made.stderr
    before = source.read_bytes()
    same = cli('simulate', '--from-recording', source, '--out', source)
    no_traceback(same)
    assert same.returncode == 2 and 'never overwritten' in same.stderr
    other = tmp_path / 'other.mcap'
    other.write_bytes(b'keep me')
    into = cli('simulate', '--from-recording', source, '--out', other)
    assert into.returncode == 2 and 'exists' in into.stderr
    assert source.read_bytes() == before and other.read_bytes() == b'keep me'


def test_report_of_two_runs_named_alike_writes_distinct_csv_files(recording, tmp_path):
    for folder in ('r1', 'r2'):
        (tmp_path / folder).mkdir()
    (tmp_path / 'r1' / 'run.mcap').write_bytes(recording.read_bytes())
    made = cli('simulate', 'zipline', '--duration', '1', '--out', tmp_path / 'r2' / 'run.mcap')
    assert made.returncode == 0
    out = cli('report', tmp_path / 'r1' / 'run.mcap', tmp_path / 'r2' / 'run.mcap', '--csv',
              tmp_path / 'd')
    assert out.returncode == 0, out.stderr
    first = (tmp_path / 'd' / 'r1_run_trolley_pose.csv').read_text().splitlines()
    second = (tmp_path / 'd' / 'r2_run_trolley_pose.csv').read_text().splitlines()
    assert len(first) == 502 and len(second) == 102  # a header and every state, each its own


@pytest.mark.parametrize('args, fragment', [
    (['--csv', 'FILE'], 'a folder for the CSV files (this is a file)'),
    (['--csv', '/sys/kernel/slide_sim_csv'], 'a folder that can be made'),
    (['--csv', '/sys/kernel'], 'a folder you can write to'),
    (['--plot', '/sys/kernel/p.png'], 'a folder you can write to'),
    (['--plot', 'p.xyz'], '.png, '),
    (['--breaking-load', 'nan'], 'a finite force > 0 N'),
    (['--breaking-load', '-5'], 'a finite force > 0 N'),
    (['--breaking-load', '0'], 'a finite force > 0 N'),
    (['--breaking-load', 'inf'], 'a finite force > 0 N'),
])
def test_report_refuses_bad_outputs_and_breaking_loads_before_reading(recording, tmp_path,
                                                                     args, fragment):
    (tmp_path / 'FILE').write_text('mine\n')
    args = [str(tmp_path / 'FILE') if a == 'FILE' else a for a in args]
    out = cli('report', recording, *args, cwd=tmp_path)
    no_traceback(out)
    assert out.returncode == 2 and fragment in out.stderr, out.stderr
    assert (tmp_path / 'FILE').read_text() == 'mine\n'


def test_report_into_a_closed_pipe_has_no_traceback(recording):
    shell = f'{os.path.join(BIN, "slide_sim")} report {recording} {recording} | head -1'
    out = subprocess.run(['bash', '-o', 'pipefail', '-c', shell], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.count('\n') == 1, out.stderr
    assert 'Traceback' not in out.stderr and 'BrokenPipe' not in out.stderr, out.stderr
    json_out = cli('report', recording, '--json', '--breaking-load', '64000')
    assert 'NaN' not in json_out.stdout and json.loads(json_out.stdout)['cable_safety_factor'] > 0
