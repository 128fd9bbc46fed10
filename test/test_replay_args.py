"""zipline_replay: every bad option gets its reason and exit 2; parameters set while playing."""

import os
import subprocess

from conftest import REPO
import pytest
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rosutil import BIN, call_answered, executor_for, ros_context, spin_until, start
from std_srvs.srv import SetBool
from test_node import client_node

CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')


@pytest.fixture(scope='module')
def recording(tmp_path_factory):
    path = tmp_path_factory.mktemp('replay') / 'run.mcap'
    proc = subprocess.run([os.path.join(BIN, 'slide_sim'), 'simulate', CONFIG, '--duration',
                           '2', '--out', str(path)], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    return path


def _replay(*args):
    proc = start('zipline_replay', *args)
    out, err = proc.communicate(timeout=60)
    return proc.returncode, out + err


@pytest.mark.parametrize('args, value, allowed', [
    (['--rate', '0'], '0.0', '(0.0, 1000.0]'),
    (['--rate', '-1'], '-1.0', '(0.0, 1000.0]'),
    (['--rate', 'nan'], 'nan', '(0.0, 1000.0]'),
    (['--rate', '1e9'], '1000000000.0', '(0.0, 1000.0]'),
    (['--start', '-5'], '-5.0', '[0.0, 10000000.0]'),
    (['--start', '1e9'], '1000000000.0', '[0.0, 10000000.0]'),
    (['--start', '5'], '5.0', 'at most the length of'),          # the file holds 2 s
    (['--ros-args', '-p', 'rate:=0.0'], '0.0', '(0.0, 1000.0]'),  # as a ROS parameter
    (['--ros-args', '-p', 'rate:=nan'], 'nan', '(0.0, 1000.0]'),
])
def test_a_bad_value_names_itself_and_the_allowed_range(recording, args, value, allowed):
    code, text = _replay(str(recording), *args)
    assert code == 2, text
    assert 'Traceback' not in text and 'Exception' not in text
    assert f'= {value} is not allowed' in text and allowed in text


def test_unknown_topics_are_named_with_the_topics_the_file_has(recording):
    code, text = _replay(str(recording), '--topics', 'nosuch', 'trolley/pose')
    assert code == 2 and 'Traceback' not in text
    assert "'nosuch'" in text and '/trolley/pose' in text and '/cable/tension' in text


def test_a_missing_params_file_is_named(recording, tmp_path):
    missing = tmp_path / 'nosuch.yaml'
    code, text = _replay(str(recording), '--ros-args', '--params-file', str(missing))
    assert code == 2 and str(missing) in text and 'no such file' in text
    assert 'Traceback' not in text and 'RCLError' not in text
    binary = tmp_path / 'binary.yaml'
    binary.write_bytes(b'\xff\xfe\x00garbage')
    code, text = _replay(str(recording), '--ros-args', '--params-file', str(binary))
    assert code == 2 and str(binary) in text and 'Traceback' not in text


def test_parameters_set_while_playing_are_applied_or_refused_with_the_reason(recording):
    proc = start('zipline_replay', str(recording), '--start-paused')
    try:
        with ros_context() as ctx:
            node = client_node(ctx)
            client = AsyncParameterClient(node, 'zipline_replay')
            pause = node.create_client(SetBool, '/zipline_replay/pause')
            ex = executor_for(ctx, node)
            assert client.wait_for_services(timeout_sec=20)

            def call(*params):
                # These sets are idempotent: a reply lost to the discovery race (the server's
                # reply writer not yet matched to our reader: see rosutil.call_answered) is
                # asked again, instead of failing the test on the machine's timing.
                for _ in range(3):
                    future = client.set_parameters(list(params))
                    try:
                        spin_until(ex, future.done, timeout=5.0)
                    except AssertionError:
                        continue
                    return future.result().results
                raise AssertionError(f'set_parameters {params} was not answered in 3 x 5 s')

            applied = call(Parameter('rate', value=50.0))[0]
            assert applied.successful
            future = client.get_parameters(['rate'])
            spin_until(ex, future.done)
            assert future.result().values[0].double_value == 50.0
            for bad, fragment in ((Parameter('rate', value=0.0), '(0.0, 1000.0]'),
                                  (Parameter('rate', value=float('inf')), 'inf'),
                                  (Parameter('file', value='/tmp/other.mcap'), 'restart'),
                                  (Parameter('topics', value='cable/tension'), 'restart'),
                                  (Parameter('start', value=1.0), 'restart')):
                result = call(bad)[0]
                assert not result.successful and fragment in result.reason, result.reason
            future = client.get_parameters(['rate', 'file'])
            spin_until(ex, future.done)
            assert future.result().values[0].double_value == 50.0
            assert future.result().values[1].string_value == str(recording)
            assert pause.wait_for_service(timeout_sec=20)
            call_answered(ex, pause, SetBool.Request(data=False), process=proc)
            node.destroy_node()
        # 2 s at x50 play in 0.04 s of schedule: the live rate is in force (at x1 the wait
        # below would need 2 s per pass; no timing is asserted, only that it ends).
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert 'rate = 50.0 (applied)' in out + err and 'played' in out + err


def test_a_damaged_time_stamp_is_skipped_not_waited_for(recording, tmp_path):
    """A corrupt log time (seen in the fuzz test) would make the replay wait for days."""
    from mcap.reader import make_reader
    from mcap.writer import Writer
    damaged = tmp_path / 'damaged.mcap'
    with open(recording, 'rb') as source, open(damaged, 'wb') as target:
        reader = make_reader(source)
        header = reader.get_header()
        writer = Writer(target)
        writer.start(header.profile, header.library)
        ids = {}
        for schema, channel, message in reader.iter_messages():
            if channel.id not in ids:
                sid = writer.register_schema(schema.name, schema.encoding, schema.data)
                ids[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, sid, dict(channel.metadata))
            log_time = message.log_time
            if channel.topic == '/cable/tension' and log_time == 1_500_000_000:
                log_time = 278178021827328  # 3 days: one damaged byte in the field
            writer.add_message(ids[channel.id], log_time, message.data, message.publish_time)
        for record in reader.iter_metadata():
            writer.add_metadata(record.name, dict(record.metadata))
        writer.finish()
    code, text = _replay(str(damaged), '--rate', '100')
    assert code == 0 and 'damaged time stamp' in text and 'Traceback' not in text
    report = subprocess.run([os.path.join(BIN, 'slide_sim'), 'report', str(damaged)],
                            capture_output=True, text=True, timeout=120)
    assert report.returncode == 0 and '1 message(s) with a damaged time stamp' in report.stderr
