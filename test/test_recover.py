"""slide_sim recover, and what report says about a broken file."""

import os
import signal
import subprocess
import time

from conftest import REPO, killable_env
from mcap.exceptions import McapError
from mcap.reader import make_reader
import pytest
from rosbags.rosbag2 import Reader as RosbagsReader
from rosbags.typesys import Stores, get_typestore
from rosutil import BIN, start

from slide_sim.recording import bag

CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')


def _cli(*args):
    return subprocess.run([os.path.join(BIN, 'slide_sim'), *args], capture_output=True,
                          text=True, timeout=300)


def _stream(path):
    run = bag.RunFile(str(path))
    rows = [(topic, ns, data) for topic, ns, data, _ in bag.messages(run, recorded=True)]
    return run, rows


@pytest.fixture(scope='module')
def killed(tmp_path_factory):
    """Return a node recording killed with SIGKILL mid-run (realtime, flushed every 0.5 s)."""
    path = tmp_path_factory.mktemp('killed') / 'killed.mcap'
    proc = start('zipline_sim', '--ros-args', '--params-file', CONFIG,
                 '-p', f'record.path:={path}', '-p', 'sim.time_mode:=realtime',
                 '-p', 'sim.duration:=0.0', '-p', 'record.flush_interval:=0.5',
                 env=killable_env())
    # Kill once a few chunks are on disk (start-up time varies with the machine's load).
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.5)
        if os.path.exists(path):
            try:
                poses = sum(1 for _ in bag.messages(bag.RunFile(str(path)), {'trolley/pose'}))
            except bag.BagError:
                continue
            if poses > 150:
                break
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=30)
    return path


def test_recover_makes_a_killed_recording_whole_and_says_what_it_recovered(killed, tmp_path):
    with open(killed, 'rb') as stream:  # an indexed reader cannot use the broken file
        with pytest.raises(McapError):
            make_reader(stream).get_summary()
    before, rows = _stream(killed)
    assert not before.complete and rows
    out = tmp_path / 'whole.mcap'
    proc = _cli('recover', str(killed), str(out))
    assert proc.returncode == 0, proc.stderr
    assert f'recovered {len(rows)} messages' in proc.stdout
    assert 'lost:' in proc.stdout and 'time range: t = 0.000 s to' in proc.stdout
    with open(out, 'rb') as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary.statistics.message_count == len(rows)
        assert summary.chunk_indexes and all(c.message_index_offsets
                                             for c in summary.chunk_indexes)
        names = {m.name for m in reader.iter_metadata()}
    assert names == {'slide_sim', 'rosbag2'}
    after, again = _stream(out)
    assert after.complete and after.problem is None
    assert again == rows  # everything that was readable, in order, byte for byte
    assert after.parameters() == before.parameters()
    # An independent reader of the indexed format reads and decodes all of it.
    store = get_typestore(Stores.ROS2_JAZZY)
    with RosbagsReader(out) as reader:
        assert reader.message_count == len(rows)
        for connection, _, raw in reader.messages():
            store.deserialize_cdr(raw, connection.msgtype)
    # And the source is left as it was.
    assert _stream(killed)[1] == rows


def test_recover_never_overwrites_and_refuses_a_non_mcap(killed, tmp_path):
    default = str(killed).replace('.mcap', '.recovered.mcap')
    if os.path.exists(default):
        os.unlink(default)
    first = _cli('recover', str(killed))
    assert first.returncode == 0 and os.path.exists(default), first.stderr
    content = open(default, 'rb').read()
    second = _cli('recover', str(killed))
    assert second.returncode == 2 and 'refusing to overwrite' in second.stderr
    assert 'Traceback' not in second.stderr and open(default, 'rb').read() == content
    text = tmp_path / 'notes.mcap'
    text.write_text('not a recording\n' * 20)
    bad = _cli('recover', str(text), str(tmp_path / 'out.mcap'))
    assert bad.returncode == 2 and 'not an MCAP file' in bad.stderr
    assert 'Traceback' not in bad.stderr and not (tmp_path / 'out.mcap').exists()
    missing = _cli('recover', str(tmp_path / 'nosuch.mcap'))
    assert missing.returncode == 2 and 'nosuch.mcap' in missing.stderr


@pytest.mark.parametrize('cut', [8, 200, 5000, 'half'])
def test_report_on_a_cut_file_names_the_break_and_says_incomplete(tmp_path, cut):
    whole = tmp_path / 'whole.mcap'
    proc = _cli('simulate', CONFIG, '--duration', '2', '--set', 'record.flush_interval=0.25',
                '--out', str(whole))
    assert proc.returncode == 0, proc.stderr
    data = whole.read_bytes()
    keep = len(data) // 2 if cut == 'half' else len(data) - cut
    path = tmp_path / 'cut.mcap'
    path.write_bytes(data[:keep])
    report = _cli('report', str(path))
    assert report.returncode == 0, report.stderr
    warning = report.stderr
    assert 'breaks off' in warning and 'breaks off: ;' not in warning
    reason = warning.split('breaks off', 1)[1].split(';')[0]
    assert f'of {keep}' in reason and ':' in reason and len(reason.split(':', 1)[1]) > 3
    row = next(line for line in report.stdout.splitlines() if line.startswith('file complete'))
    assert row.split()[-1] == 'NO'
    # recover writes what the stream held, whatever the cut.
    out = tmp_path / 'fixed.mcap'
    fixed = _cli('recover', str(path), str(out))
    assert fixed.returncode == 0, fixed.stderr
    assert _stream(out)[1] == _stream(path)[1] and _stream(out)[0].complete
