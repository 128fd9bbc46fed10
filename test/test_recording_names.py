"""Recorded topic names: fully qualified as published, and old files with relative names.

Every reader (bag, analysis, --from-recording, report, zipline_replay) must find the
slide_sim topics in both kinds of file, also under a namespace.
"""

import json
import os
import subprocess

from conftest import REPO
from geometry_msgs.msg import PoseStamped
from mcap.reader import make_reader
from rclpy.node import Node
from rosbags.rosbag2 import Reader as RosbagsReader
from rosutil import BIN, call_answered, executor_for, ros_context, spin_until, start
from test_node import client_node, collect

from slide_sim import analysis
from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file
from slide_sim.core.run import Event, Run
from slide_sim.core.units import stamp_ns
from slide_sim.messages import qos, topics
from slide_sim.recording import bag
from slide_sim.recording.emitter import StepEmitter
from slide_sim.recording.headless import record_run
from slide_sim.recording.run_recording import RunRecording

CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')
GLOBAL = {'/clock', '/parameter_events', '/tf'}


def _params(**values):
    base = load_params_file(CONFIG)
    base.update(values)
    return Params(base)


def _write(path, **kwargs):
    events = [Event(stamp_ns(0.5), 'command', 400.0),
              Event(stamp_ns(0.6), 'parameters', {'resistance.viscous': 9.0})]
    result = record_run(_params(**{'sim.duration': 1.0}), str(path), events=events, **kwargs)
    assert result.recording_error is None
    return path


def _channels(path):
    with open(path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    return {c.topic: summary.statistics.channel_message_counts.get(i, 0)
            for i, c in summary.channels.items()}


def _cli(*args):
    return subprocess.run([os.path.join(BIN, 'slide_sim'), *args], capture_output=True,
                          text=True, timeout=300)


def _readers_find_the_run(path):
    """Assert what every reader makes of ``path``: the same run, read by the code's names."""
    run = bag.RunFile(str(path))
    poses = [ns for topic, ns, _, _ in bag.messages(run, {'trolley/pose'})]
    assert len(poses) == 101 and run.complete
    loaded = analysis.load(str(path))
    assert loaded.summary['samples'] == 101 and len(loaded['trolley/pose']['x']) == 101
    assert loaded.summary['max_tension_n'] > 0
    again = _cli('simulate', '--from-recording', str(path), '--json')
    assert again.returncode == 0, again.stderr
    result = json.loads(again.stdout.strip().splitlines()[-1])
    assert result['matches_recording'] and result['compared_states'] == 101
    report = _cli('report', str(path))
    assert report.returncode == 0 and 'file complete' in report.stdout, report.stderr
    return loaded


def _replay_delivers(path, topic, *args):
    with ros_context() as ctx:
        node = client_node(ctx)
        poses = collect(node, PoseStamped, topic)
        ex = executor_for(ctx, node)
        proc = start('zipline_replay', str(path), '--start-paused', *args)
        try:
            from std_srvs.srv import SetBool
            pause = node.create_client(SetBool, '/zipline_replay/pause')
            assert pause.wait_for_service(timeout_sec=20)
            spin_until(ex, lambda: node.count_publishers(topic) > 0, timeout=20)
            # Seeing its publisher does not say the replay has matched our subscription: a
            # replay unpaused before that plays its 101 messages to nobody (it happened in CI
            # under load). A reply to a "stay paused" says it has discovered this node's
            # readers (the subscription was announced before the client's reply reader).
            call_answered(ex, pause, SetBool.Request(data=True), process=proc)
            # The unpause has taken effect once poses flow (its reply may be lost, and the
            # replay ends when it has played).
            call_answered(ex, pause, SetBool.Request(data=False), process=proc,
                          effect=lambda: len(poses) > 0)
            spin_until(ex, lambda: len(poses) == 101, timeout=30)
            assert proc.wait(timeout=30) == 0
        finally:
            if proc.poll() is None:
                proc.kill()
        node.destroy_node()
    return poses


def test_a_run_in_a_namespace_is_recorded_fully_qualified_and_every_reader_finds_it(tmp_path):
    path = _write(tmp_path / 'line2.mcap', namespace='/line2')
    channels = _channels(path)
    assert channels['/line2/trolley/pose'] == 101 and channels['/line2/markers'] == 11
    assert channels['/line2/brake/command'] == 1 and channels['/parameter_events'] == 1
    assert all(t.startswith('/line2/') or t in GLOBAL for t in channels)
    run = bag.RunFile(str(path))
    list(bag.messages(run))
    assert run.namespace == '/line2'
    # rosbags (rosbag2's model: absolute names) lists the same names.
    with RosbagsReader(path) as reader:
        assert {c.topic for c in reader.connections} == set(channels)
    _readers_find_the_run(path)
    # The reproduction records in the recorded namespace too.
    out = tmp_path / 'again.mcap'
    proc = _cli('simulate', '--from-recording', str(path), '--out', str(out))
    assert proc.returncode == 0, proc.stderr
    assert set(_channels(out)) == set(channels)
    # The replay publishes the recorded names; --topics takes the recorded or the code's name.
    assert len(_replay_delivers(path, '/line2/trolley/pose', '--rate', '50',
                                '--topics', 'trolley/pose')) == 101
    assert len(_replay_delivers(path, '/line2/trolley/pose', '--rate', '50',
                                '--topics', '/line2/trolley/pose')) == 101


def test_files_written_with_relative_names_still_read(tmp_path):
    path = _write(tmp_path / 'old.mcap', relative_names=True)
    channels = _channels(path)
    assert channels['trolley/pose'] == 101 and '/trolley/pose' not in channels
    assert '/tf' not in channels  # as files written before /tf
    meta = bag.RunFile(str(path))
    list(bag.messages(meta))
    assert 'slide_sim.topics' not in meta.metadata['slide_sim']
    old = _readers_find_the_run(path)
    new = analysis.load(str(_write(tmp_path / 'new.mcap')))
    assert old.summary['max_tension_n'] == new.summary['max_tension_n']
    # A relative name is played in the replay node's namespace: here the root.
    assert len(_replay_delivers(path, '/trolley/pose', '--rate', '50')) == 101


def test_the_node_passes_its_publishers_names_and_they_are_recorded(tmp_path):
    """The contract with the node: ``topic_names`` from ``publisher.topic_name``."""
    path = tmp_path / 'node.mcap'
    params = _params(**{'record.path': str(path)})
    with ros_context('-r', '__ns:=/line2', '-r', 'markers:=viz/markers') as ctx:
        node = Node('zipline_sim', context=ctx)
        names = {t.name: node.create_publisher(t.kind, t.name, t.qos()).topic_name
                 for t in topics.STATE_TOPICS}
        from visualization_msgs.msg import MarkerArray
        names[topics.MARKERS] = node.create_publisher(MarkerArray, topics.MARKERS,
                                                      qos.latched_qos()).topic_name
        recording = RunRecording(params, 'max', 'test', topic_names=names)
        node.destroy_node()
    run = Run(params)
    step = StepEmitter(run, recording).emit(run)  # the node's emitter: records and returns
    assert recording.close()
    channels = _channels(path)
    assert channels['/line2/trolley/pose'] == 1 and channels['/line2/viz/markers'] == 1
    assert channels['/clock'] == 1 and channels['/tf'] == 1
    assert '/line2/brake/command' in channels  # not published here: resolved in /line2
    run = bag.RunFile(str(path))
    got = {topic: raw for topic, _, raw, _ in bag.messages(run)}
    assert run.namespace == '/line2'
    assert got['markers'] == step.markers and got['trolley/pose'] == step.state[1]
    assert step.tf == got['/tf']
