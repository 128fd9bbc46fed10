"""The bytes and records of a recording, checked with readers that are not ours.

rosbags (its own CDR and .msg parser), mcap-ros2-support's decoder and rclpy's
deserialize_message; rosbag2's metadata layout as the Jazzy source writes it.
"""

import json
import os
import subprocess

from conftest import REPO
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import pytest
from rcl_interfaces.msg import ParameterEvent
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore
from rosutil import BIN
from test_node import DEEP, LockstepBrake
from test_recording import node_run
import yaml

from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file
from slide_sim.core.simulator import Simulator
from slide_sim.messages import topics
from slide_sim.messages.markers import CableMarkers
from slide_sim.messages.state import StateMessages
from slide_sim.recording import bag, cdr, recorder
from slide_sim.recording.message_definitions import type_hash, type_name
from slide_sim.recording.tf import TfState

CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')
STORE = get_typestore(Stores.ROS2_JAZZY)


def every_message(path):
    """Yield (topic, schema name, data) of every message, through mcap's indexed reader."""
    with open(path, 'rb') as stream:
        reader = make_reader(stream)
        for schema, channel, message in reader.iter_messages():
            yield channel.topic, schema.name, message.data


def assert_exact_cdr(name, data):
    """Check that rosbags decodes ``data`` (checking its size) and encodes the same bytes."""
    msg = STORE.deserialize_cdr(data, name)
    assert STORE.serialize_cdr(msg, name) == data, name
    return msg


def state_and_markers():
    sim = Simulator(Params({}))
    sim.step(0.37, 150.0)
    state = StateMessages('world')
    state.fill(sim)
    return state, CableMarkers('world', sim).fill(state)


def variable_messages():
    event = ParameterEvent(node='/line2/zipline_sim', changed_parameters=[
        Parameter('resistance.viscous', value=12.5).to_parameter_msg(),
        Parameter('frame_id', value='odom').to_parameter_msg(),
        Parameter('sim.rate', value=200).to_parameter_msg(),
        Parameter('record.clock', value=False).to_parameter_msg()])
    event.stamp.sec, event.stamp.nanosec = 3, 250_000_000
    diag = DiagnosticArray(status=[DiagnosticStatus(
        level=DiagnosticStatus.WARN, name='zipline_sim: run', message='behind',
        hardware_id='sim', values=[KeyValue(key='t', value='1.23'),
                                   KeyValue(key='odd', value='')])])
    return [event, diag]


def test_each_type_encodes_as_rclpy_and_rosbags_read_it_with_no_byte_left_over():
    state, markers = state_and_markers()
    messages = [msg for _, msg in state.items] + [markers] + variable_messages()
    for msg in messages:
        name = type_name(type(msg))
        data = cdr.encode(msg)
        reference = serialize_message(msg)
        # The same message as rclpy's own type support reads it ...
        assert deserialize_message(data, type(msg)) == deserialize_message(reference, type(msg))
        # ... and as rosbags and mcap-ros2-support read it, with nothing left over.
        assert_exact_cdr(name, data)
        assert len(data) <= len(reference), name  # rclpy's may be longer, never shorter
        # Deterministic: encoding twice gives the same bytes, padding included.
        assert cdr.encode(msg) == data
    # rclpy's own serialisation of a ParameterEvent carries extra bytes rosbags refuses:
    # what this encoder exists to avoid.
    event = variable_messages()[0]
    assert len(serialize_message(event)) > len(cdr.encode(event))
    with pytest.raises(Exception, match='size mismatch'):
        STORE.deserialize_cdr(serialize_message(event), 'rcl_interfaces/msg/ParameterEvent')


def test_tf_message_encodes_without_tf2_msgs_and_its_frames_compose_to_the_body_pose():
    state, _ = state_and_markers()
    tf = TfState('world')
    data = tf.encode_state(state.trolley_pose, state.payload_pose)
    msg = assert_exact_cdr(cdr.TF_TYPE, data)
    # The schema-driven encoder (dicts, no Python type) writes the same bytes.
    plain = {'transforms': [{
        'header': {'stamp': {'sec': t.header.stamp.sec, 'nanosec': t.header.stamp.nanosec},
                   'frame_id': t.header.frame_id},
        'child_frame_id': t.child_frame_id,
        'transform': {'translation': {k: getattr(t.transform.translation, k) for k in 'xyz'},
                      'rotation': {k: getattr(t.transform.rotation, k) for k in 'xyzw'}}}
        for t in msg.transforms]}
    assert cdr.dynamic_encoder(cdr.TF_TYPE)(plain) == data
    world, rider = msg.transforms
    assert (world.header.frame_id, world.child_frame_id) == ('world', 'trolley')
    assert (rider.header.frame_id, rider.child_frame_id) == ('trolley', 'rider')
    assert world.header.stamp.sec == state.trolley_pose.header.stamp.sec
    # world -> trolley is the trolley pose; composing trolley -> rider gives the body pose.
    import numpy as np
    from scipy.spatial.transform import Rotation

    def rot(q):
        return Rotation.from_quat([q.x, q.y, q.z, q.w])
    t0, t1 = world.transform, rider.transform
    p = state.trolley_pose.pose
    assert (t0.translation.x, t0.translation.z) == (p.position.x, p.position.z)
    body = state.payload_pose.pose
    composed = rot(t0.rotation).apply([t1.translation.x, t1.translation.y, t1.translation.z])
    composed += [t0.translation.x, t0.translation.y, t0.translation.z]
    assert np.allclose(composed, [body.position.x, body.position.y, body.position.z],
                       atol=1e-9)
    assert (rot(t0.rotation) * rot(t1.rotation)).approx_equal(rot(body.orientation), 1e-12)
    # The hanger length is the pendulum length: the rider hangs below the trolley.
    assert np.hypot(t1.translation.x, t1.translation.z) == pytest.approx(
        Params({})['body.pendulum_length'], rel=1e-12)


def test_a_node_run_with_live_parameter_sets_decodes_message_by_message(tmp_path):
    """Every message of a node run, /parameter_events from `ros2 param set`s included."""
    path = tmp_path / 'live.mcap'
    results = []

    def controller(node, sim):
        brake = LockstepBrake(node, lambda k: [min(20.0 * k, 600.0)])
        client = AsyncParameterClient(node, 'zipline_sim')

        def set_live(msg):
            # Through the node's parameter services, as `ros2 param set` calls them.
            if brake.step in (40, 120) and len(results) < (1 if brake.step == 40 else 2):
                results.append(client.set_parameters([
                    Parameter('resistance.viscous', value=5.0 + brake.step)]))
        from geometry_msgs.msg import TwistStamped
        node.create_subscription(TwistStamped, '/trolley/twist', set_live, DEEP)

    node_run(path, {'sim.time_mode': 'lockstep', 'sim.duration': 2.0,
                    'sim.lockstep_timeout': 5.0}, controller)
    assert len(results) == 2 and all(f.done() and f.result().results[0].successful
                                     for f in results)
    decoders = DecoderFactory()
    seen = {}
    with open(path, 'rb') as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        for schema, channel, message in reader.iter_messages():
            msg = assert_exact_cdr(schema.name, message.data)
            decoders.decoder_for('cdr', schema)(message.data)
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
            if channel.topic == '/parameter_events':
                values = [p.value.double_value for p in msg.changed_parameters]
                assert values in ([45.0], [125.0])
    assert sum(seen.values()) == summary.statistics.message_count
    # (/diagnostics is on wall time and this run is shorter than its period: the type is
    # checked in the first test.)
    assert seen['/parameter_events'] == 2
    assert seen['/tf'] == seen['/trolley/pose'] == 201 and seen['/brake/command'] >= 200


def _headless(path, *extra):
    proc = subprocess.run([os.path.join(BIN, 'slide_sim'), 'simulate', CONFIG, '--duration',
                           '3', '--out', str(path), *extra], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr


def test_two_runs_of_a_scenario_give_byte_identical_payloads(tmp_path):
    first, second = tmp_path / 'a.mcap', tmp_path / 'b.mcap'
    _headless(first)
    _headless(second)
    a, b = list(every_message(first)), list(every_message(second))
    # Each step: the per-step topics of the table (wind among them) and /tf; markers at 10 Hz.
    per_step = len(topics.STATE_TOPICS) + 1
    assert per_step == 14
    assert len(a) == len(b) == per_step * 301 + 31
    assert {t for t, _, _ in a} >= {'/markers', '/tf', '/trolley/pose'}
    assert a == b
    # And every payload is exactly what rosbags writes for the decoded message.
    for _, name, data in a[:400]:
        assert_exact_cdr(name, data)


def test_rosbag2_metadata_record_as_jazzy_writes_it(tmp_path):
    path = tmp_path / 'run.mcap'
    _headless(path)
    with open(path, 'rb') as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        records = [m for m in reader.iter_metadata() if m.name == 'rosbag2']
    assert len(records) == 1  # rosbag2 reads every one; one without it warns
    record = records[0].metadata
    assert record['ROS_DISTRO'] == os.environ.get('ROS_DISTRO', 'jazzy')
    meta = yaml.safe_load(record['serialized_metadata'])
    assert '&id' not in record['serialized_metadata']  # no YAML anchors
    assert meta['version'] == 9 and meta['storage_identifier'] == 'mcap'
    assert meta['message_count'] == summary.statistics.message_count
    assert meta['starting_time']['nanoseconds_since_epoch'] == (
        summary.statistics.message_start_time)
    assert meta['duration']['nanoseconds'] == (summary.statistics.message_end_time
                                               - summary.statistics.message_start_time)
    assert meta['relative_file_paths'] == ['run.mcap']
    assert meta['files'][0]['message_count'] == meta['message_count']
    assert meta['ros_distro'] == record['ROS_DISTRO']
    by_topic = {t['topic_metadata']['name']: t for t in meta['topics_with_message_count']}
    channels = {c.topic: (i, c) for i, c in summary.channels.items()}
    assert set(by_topic) == set(channels)
    for topic, (cid, channel) in channels.items():
        entry = by_topic[topic]
        schema = summary.schemas[channel.schema_id]
        assert entry['message_count'] == summary.statistics.channel_message_counts.get(cid, 0)
        assert entry['topic_metadata']['type'] == schema.name
        profile = entry['topic_metadata']['offered_qos_profiles'][0]
        assert profile['reliability'] == 'reliable' and profile['history'] == 'keep_last'
        assert profile['durability'] in ('volatile', 'transient_local')
        # topic_type_hash: the installed type description's hash; none for tf2_msgs here.
        expected = type_hash(schema.name)
        assert channel.metadata.get('topic_type_hash') == expected
        assert entry['topic_metadata']['type_description_hash'] == (expected or '')
        if schema.name != cdr.TF_TYPE:
            assert expected.startswith('RIHS01_') and len(expected) == 7 + 64


def test_the_shipped_foxglove_layout_follows_the_rider_and_plots_recorded_fields(tmp_path):
    from ament_index_python.packages import get_package_share_directory

    from slide_sim.recording import bag
    from slide_sim.recording.tf import RIDER_FRAME
    layout_path = os.path.join(get_package_share_directory('slide_sim'), 'config', 'foxglove',
                               'slide_sim.json')
    with open(layout_path, encoding='utf-8') as stream:
        layout = json.load(stream)
    panels = layout['configById']
    three_d = panels['3D!slidesim']
    assert three_d['followTf'] == RIDER_FRAME and three_d['followMode'] != 'follow-none'
    assert panels['DiagnosticSummary!slidesim']['topicToRender'] == '/diagnostics'
    # Every panel in the tree is configured, and every configured panel is in the tree.
    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node['first']) + leaves(
            node['second'])
    assert sorted(leaves(layout['layout'])) == sorted(panels)
    # Every plotted path is a numeric field of a recorded topic.
    from slide_sim.core.run import Event
    from slide_sim.core.units import stamp_ns
    from slide_sim.recording.headless import record_run
    path = tmp_path / 'run.mcap'
    params = Params({**load_params_file(CONFIG), 'sim.duration': 1.0})
    record_run(params, str(path), events=[Event(stamp_ns(0.5), 'command', 300.0)])
    run = bag.RunFile(str(path))
    first = {}
    for topic, _, _, decode in bag.messages(run, recorded=True):
        first.setdefault(topic, decode())
    plotted = [p['value'] for key, cfg in panels.items() if key.startswith('Plot!')
               for p in cfg['paths']]
    assert len(plotted) >= 6
    for value in plotted:
        topic, _, fields = value.partition('.')
        msg = first[topic]
        for name in fields.split('.'):
            msg = getattr(msg, name)
        assert isinstance(msg, float), value
    frames = {t.child_frame_id for t in first['/tf'].transforms}
    assert RIDER_FRAME in frames and set(three_d['topics']) <= set(first)


_TEXT = st.text(st.characters(blacklist_categories=('Cs',), blacklist_characters='\0'),
                max_size=12)


@settings(max_examples=300, deadline=None)
@given(frame=_TEXT, sec=st.integers(-2**31, 2**31 - 1), nanosec=st.integers(0, 2**32 - 1),
       statuses=st.lists(st.tuples(st.sampled_from([DiagnosticStatus.OK, DiagnosticStatus.WARN,
                                                     DiagnosticStatus.ERROR,
                                                     DiagnosticStatus.STALE]),
                                   _TEXT, _TEXT, _TEXT,
                                   st.lists(st.tuples(_TEXT, _TEXT), max_size=4)),
                         max_size=3))
def test_a_diagnostic_array_is_written_as_the_schema_encoder_writes_it(frame, sec, nanosec,
                                                                        statuses):
    # The field-by-field writer against mcap-ros2-support's schema-driven encoder (the
    # reference it replaced), and read back by rclpy and rosbags with nothing left over.
    array = DiagnosticArray(status=[
        DiagnosticStatus(level=level, name=name, message=message, hardware_id=hw,
                         values=[KeyValue(key=k, value=v) for k, v in values])
        for level, name, message, hw, values in statuses])
    array.header.frame_id = frame
    array.header.stamp.sec, array.header.stamp.nanosec = sec, nanosec
    data = cdr.encode(array)
    name = 'diagnostic_msgs/msg/DiagnosticArray'
    assert data == cdr.dynamic_encoder(name)(cdr.plain(array))
    assert deserialize_message(data, DiagnosticArray) == array
    assert_exact_cdr(name, data)


def _records(path):
    """Return every record of the file but the metadata and the data-end record.

    The metadata holds wall-clock times and paths, and the data-end CRC covers them; chunk
    contents are included, in file order.
    """
    from mcap.stream_reader import StreamReader
    with open(path, 'rb') as stream:
        return [r for r in StreamReader(stream, skip_magic=False).records
                if type(r).__name__ not in ('Metadata', 'DataEnd')]


class _McapWriter:
    """mcap's own Writer behind the recorder's writer calls, message by message."""

    def __init__(self, stream, chunk_size, compression, data_crc):
        from mcap.writer import CompressionType, Writer
        kinds = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4,
                 '': CompressionType.NONE}
        self._writer = Writer(stream, chunk_size=chunk_size, compression=kinds[compression],
                              enable_data_crcs=data_crc)
        self._counts, self._times = {}, []

    def __getattr__(self, name):
        return getattr(self._writer, name)

    def add_message(self, channel, log_time, data, publish_time):
        self._writer.add_message(channel, log_time, data, publish_time)
        self._counts[channel] = self._counts.get(channel, 0) + 1
        self._times.append(log_time)

    def add_step(self, ns, channels, datas):
        for channel, data in zip(channels, datas, strict=True):
            self.add_message(channel, ns, data, ns)

    def message_counts(self):
        return dict(self._counts)

    def time_range(self):
        return (min(self._times), max(self._times)) if self._times else (0, 0)


@pytest.mark.parametrize('chunk_size', [recorder.CHUNK_SIZE, 5000])
def test_a_recording_has_the_records_mcaps_own_writer_writes(tmp_path, monkeypatch,
                                                             chunk_size):
    # The recorder's writer (recording/mcap_writer.py) appends a step's messages to the
    # open chunk in one go; the records of a real run (messages, chunks, chunk and message
    # indexes, statistics, summary) must be those mcap's own Writer writes message by
    # message. With 5000-byte chunks a chunk ends inside many steps. Devices, markers and
    # /tf recorded.
    from slide_sim.recording.headless import record_run
    monkeypatch.setattr(recorder, 'CHUNK_SIZE', chunk_size)
    params = Params({**load_params_file(CONFIG), 'sim.duration': 12.0})
    one_go, by_message = tmp_path / 'one_go' / 'run.mcap', tmp_path / 'by_message' / 'run.mcap'
    one_go.parent.mkdir()
    by_message.parent.mkdir()
    record_run(params, str(one_go))
    monkeypatch.setattr(recorder, 'StepWriter', _McapWriter)
    record_run(params, str(by_message))
    run = bag.RunFile(str(one_go))

    def rosbag2(path):  # its topic counts, start and duration: from the writer's counts
        with open(path, 'rb') as stream:
            return [m.metadata['serialized_metadata'] for m in make_reader(stream)
                    .iter_metadata() if m.name == 'rosbag2']
    assert rosbag2(one_go) == rosbag2(by_message)
    one_go, by_message = _records(one_go), _records(by_message)
    kinds = {type(r).__name__ for r in one_go}
    assert {'Message', 'MessageIndex', 'ChunkIndex', 'Statistics'} <= kinds
    chunks = sum(type(r).__name__ == 'ChunkIndex' for r in one_go)
    assert chunks >= (12 if chunk_size == recorder.CHUNK_SIZE else 100)
    assert one_go == by_message
    assert sum(1 for _ in bag.messages(run, {'trolley/pose'})) == 1201
    with open(run.path, 'rb') as stream:  # every message decodes through mcap's own reader
        decoded = list(make_reader(stream, decoder_factories=[DecoderFactory()])
                       .iter_decoded_messages())
    assert len(decoded) == sum(type(r).__name__ == 'Message' for r in one_go)
