"""Several riders on one line, the ROS side: topics, commands per trolley, recording, replay.

Real rclpy nodes and DDS, real MCAP files read back by rosbags (an independent reader) and by
slide_sim's own readers. The reference of every trajectory is the physics core stepped by
hand (``Simulator.step_to`` with one command per trolley), outside the node, the emitter and
the recorder. One rider's names, bytes and files are the byte tests' (test_node_bytes,
test_mcap_writer, test_recording_format), unchanged.
"""

from functools import partial
import json
import os
import subprocess

from geometry_msgs.msg import PoseStamped, TwistStamped
import numpy as np
import pytest
from rclpy.node import Node
from rosbags.rosbag2 import Reader as RosbagsReader
from rosbags.typesys import Stores, get_typestore
from rosutil import BIN, call_answered, executor_for, ros_context, spin_until, start
from std_msgs.msg import Float64
from test_node import client_node, collect, seconds

from slide_sim.core import readout as ro
from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file
from slide_sim.core.run import Event
from slide_sim.core.simulator import Simulator
from slide_sim.core.units import stamp_ns
from slide_sim.messages import qos, topics
from slide_sim.recording.headless import record_run, reproduce
from slide_sim.testing import closed_loop
from slide_sim.topic_names import BRAKE_COMMAND, PER_RIDER, TROLLEY_POSE, rider_name

HERE = os.path.dirname(os.path.abspath(__file__))
MASSLESS = os.path.join(HERE, 'data', 'zipline_massless.yaml')
STORE = get_typestore(Stores.ROS2_JAZZY)
RATE = 100.0
TWO = {'dispatch.count': 2, 'dispatch.interval_s': 1.5}
GAIN, CAP = 60.0, 900.0  # rider 1's brake: N per m/s of its trolley's speed, at most CAP


def two_riders(**extra) -> dict:
    return {**load_params_file(MASSLESS), **TWO, 'sim.rate': RATE, **extra}


def law(rider: int, speed: float) -> float:
    """Return the test controller's command for a trolley: rider 1 brakes, rider 0 not."""
    return min(GAIN * abs(speed), CAP) if rider == 1 else 0.0


def reference(values: dict, steps: int, brake=law) -> list[np.ndarray]:
    """Step the core by hand, each trolley under ``brake`` of its own state; every rider's a.

    The node in lockstep applies the answer to state k over [t_k, t_k+1]: so does this.
    """
    sim = Simulator(Params(values))
    n = sim.rider_count
    a = [[] for _ in range(n)]
    for k in range(steps + 1):
        outs = [sim.readout(i).copy() for i in range(n)]
        for i in range(n):
            a[i].append(outs[i][ro.O_TROLLEY_POS])
        if k == steps:
            break
        # The tick ends as Run.step places them: k times 1/rate, exactly.
        sim.step_to((k + 1) * (1.0 / RATE),
                    [brake(i, outs[i][ro.O_TROLLEY_VEL]) for i in range(n)])
    return [np.array(x) for x in a]


class TrolleyBrakes(Node):
    """A lockstep controller of some trolleys: each stamp of a trolley answered once.

    ``riders`` are the trolleys it commands (one node for all, or one node per trolley), each
    from its own ``rider_<i>/trolley/twist`` by :func:`law`.
    """

    def __init__(self, context, riders, name='trolley_brakes', count=2):
        super().__init__(name, context=context)
        self.answered = {i: [] for i in riders}
        for i in riders:
            pub = self.create_publisher(Float64, rider_name(BRAKE_COMMAND, i, count),
                                        qos.command_qos())
            self.create_subscription(TwistStamped, rider_name('trolley/twist', i, count),
                                     partial(self._answer, i, pub), qos.state_qos())

    def _answer(self, rider, pub, msg):
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        seen = self.answered[rider]
        if seen and seen[-1] == stamp:
            return  # the same state sent again: answered already
        seen.append(stamp)
        pub.publish(Float64(data=law(rider, msg.twist.linear.x)))


def test_one_rider_keeps_every_name_and_two_riders_have_their_own():
    one = topics.step_topics(1)
    assert [e.name for e in one] == [t.name for t in topics.STATE_TOPICS]
    assert topics.motion_count(1) == 5
    two = topics.step_topics(2)
    names = [e.name for e in two]
    assert len(names) == len(set(names))
    per = [t.name for t in topics.STATE_TOPICS if t.name in PER_RIDER]
    line = [t.name for t in topics.STATE_TOPICS if t.name not in PER_RIDER]
    assert set(names) == {f'rider_{i}/{n}' for n in per for i in (0, 1)} | set(line)
    # /clock first, then every rider's motion, as one rider's motion comes first.
    assert names[:topics.motion_count(2)] == [
        '/clock', *(f'rider_{i}/{n}' for i in (0, 1) for n in (
            'trolley/pose', 'trolley/twist', 'payload/pose', 'payload/twist'))]
    assert rider_name(BRAKE_COMMAND, 1, 2) == 'rider_1/brake/command'
    assert rider_name('cable/tension', 1, 2) == 'cable/tension'


def _rosbags_read(path):
    """Every message of ``path`` as rosbags decodes it: topic -> [(ns, msg)]."""
    out = {}
    with RosbagsReader(path) as reader:
        for connection, ns, raw in reader.messages():
            out.setdefault(connection.topic, []).append(
                (ns, STORE.deserialize_cdr(raw, connection.msgtype)))
    return out


@pytest.mark.timeout(300)
def test_two_riders_are_recorded_and_read_back_by_rosbags(tmp_path):
    values = two_riders(**{'sim.duration': 4.0})
    path = tmp_path / 'two.mcap'
    result = record_run(Params(values), str(path))
    assert result.recording_error is None
    read = _rosbags_read(path)
    expected = {'/' + e.name.lstrip('/') for e in topics.step_topics(2)}
    expected |= {'/markers', '/tf', '/rider_0/brake/command', '/rider_1/brake/command',
                 '/parameter_events'}
    with RosbagsReader(path) as reader:
        assert {c.topic for c in reader.connections} == expected
    # Each rider's recorded trolley pose is the core's, stepped by hand without a brake.
    a = reference(values, 400, brake=lambda i, v: 0.0)
    for i in (0, 1):
        x = np.array([m.pose.position.x for _, m in read[f'/rider_{i}/trolley/pose']])
        assert len(x) == 401
        np.testing.assert_array_equal(x, a[i])
    # Rider 1 waited at the platform until 1.5 s, then left from the start position.
    assert np.all(a[1][:150] == 0.0) and a[1][151] >= 1.0 and a[0][-1] > a[1][-1] + 5.0
    # /tf: each rider its two frames; trolley_1's translation is rider 1's pose.
    ns, tf = read['/tf'][300]
    frames = {(t.header.frame_id, t.child_frame_id): t.transform for t in tf.transforms}
    assert set(frames) == {('world', 'trolley_0'), ('trolley_0', 'rider_0'),
                           ('world', 'trolley_1'), ('trolley_1', 'rider_1')}
    pose = dict(read['/rider_1/trolley/pose'])[ns].pose.position
    assert frames[('world', 'trolley_1')].translation.x == pose.x
    # The markers: the supports, the cable through both trolleys in their order, and per
    # rider its trolley, body and hanger.
    ns, markers = read['/markers'][-1]
    assert [m.id for m in markers.markers] == list(range(8))
    cable = [p.x for p in markers.markers[1].points]
    poses = dict(read['/rider_0/trolley/pose'])[ns].pose.position.x, dict(
        read['/rider_1/trolley/pose'])[ns].pose.position.x
    assert cable == [0.0, min(poses), max(poses), values['cable.span']]
    assert markers.markers[2 + 3].pose.position.x == poses[1]  # rider 1's trolley marker
    # The reproduction from the file alone compares every rider's pose.
    again = reproduce(str(path))
    assert again.matches, again.mismatch()


def _brake_run(loop, controllers, until_t):
    return loop.run(controllers, until='time', time_limit=until_t)


@pytest.mark.timeout(300)
def test_the_harness_brakes_two_trolleys_in_lockstep_one_controller_or_one_per_trolley():
    values = two_riders()
    with closed_loop(values) as loop:
        both = TrolleyBrakes(loop.context, (0, 1))
        one = _brake_run(loop, both, 4.0)
        both.destroy_node()
        apart = [TrolleyBrakes(loop.context, (i,), name=f'brake_{i}') for i in (0, 1)]
        two = _brake_run(loop, apart, 4.0)
        for node in apart:
            node.destroy_node()
    assert one.riders == two.riders == 2
    a = reference(values, 400)
    free = reference(values, 400, brake=lambda i, v: 0.0)
    for result in (one, two):
        for i in (0, 1):
            # A rider's run is from its release on (rider 1: 1.5 s), the core's to the bit.
            rider = result.rider(i)
            assert len(rider.x) == 401 - 150 * i
            np.testing.assert_array_equal(rider.x, a[i][150 * i:])
        # The brake on rider_1 brakes rider 1's trolley only.
        assert np.all(result.rider(0).brake_force == 0.0)
        assert result.rider(1).brake_force.max() > 100.0
        assert result.summary['riders'][1]['max_speed_kmh'] > 0.0
    assert free[1][-1] - a[1][-1] > 1.0                      # rider 1 went less far
    assert abs(free[0][-1] - a[0][-1]) < 0.05 * (free[1][-1] - a[1][-1])
    # Every state of each trolley was answered once by its controller.
    assert min(len(apart[0].answered[0]), len(apart[1].answered[1])) >= 400


@pytest.mark.timeout(120)
def test_lockstep_waits_for_every_trolley_one_answer_is_not_enough():
    # Only rider 0 is answered: every step waits out the timeout for rider 1.
    values = two_riders(**{'sim.lockstep_timeout': 0.2})
    with closed_loop(values, lockstep_timeout=0.2) as loop:
        only = TrolleyBrakes(loop.context, (0,))
        # Rider 1's command topic needs a publisher for the node to see a controller.
        only.create_publisher(Float64, 'rider_1/brake/command', qos.command_qos())
        result = loop.run(only, until='time', time_limit=0.05)
        timeouts = loop_timeouts(result)  # while the harness keeps its recording
    assert result.summary['sim_time_s'] == pytest.approx(0.05)
    assert timeouts == 5
    # The trolley that was answered took its commands (law: 0 N for rider 0) all the same.
    assert len(only.answered[0]) >= 5


def loop_timeouts(result) -> int:
    """Return the lockstep timeouts of a harness run, from its final /diagnostics status."""
    from slide_sim.recording import bag
    run = bag.RunFile(result.run.path)
    last = None
    for _, _, _, decode in bag.messages(run, {'/diagnostics'}):
        last = decode()
    values = {kv.key: kv.value for kv in last.status[0].values}
    return int(values['lockstep_timeouts'])


def _replay_counts(path, topics_, count, *args):
    """Play ``path`` with zipline_replay; return each topic's messages once all ``count`` came."""
    with ros_context() as ctx:
        node = client_node(ctx)
        boxes = {t: collect(node, PoseStamped, t) for t in topics_}
        ex = executor_for(ctx, node)
        proc = start('zipline_replay', str(path), '--start-paused', *args)
        try:
            from std_srvs.srv import SetBool
            pause = node.create_client(SetBool, '/zipline_replay/pause')
            assert pause.wait_for_service(timeout_sec=20)
            for t in topics_:
                spin_until(ex, lambda t=t: node.count_publishers(t) > 0, timeout=20)
            call_answered(ex, pause, SetBool.Request(data=True), process=proc)
            call_answered(ex, pause, SetBool.Request(data=False), process=proc,
                          effect=lambda: any(boxes.values()))
            spin_until(ex, lambda: all(len(b) == count for b in boxes.values()), timeout=60)
            assert proc.wait(timeout=30) == 0
        finally:
            if proc.poll() is None:
                proc.kill()
        node.destroy_node()
    return boxes


def _cli(*args):
    return subprocess.run([os.path.join(BIN, 'slide_sim'), *args], capture_output=True,
                          text=True, timeout=300)


@pytest.mark.timeout(300)
def test_a_two_rider_recording_replays_and_reports_both_riders(tmp_path):
    values = two_riders(**{'sim.duration': 2.0})
    path = tmp_path / 'two.mcap'
    record_run(Params(values), str(path))
    # Replay: both riders' poses, as recorded (the same numbers, every one).
    names = ['/rider_0/trolley/pose', '/rider_1/trolley/pose']
    boxes = _replay_counts(path, names, 201, '--rate', '20')
    recorded = _rosbags_read(path)
    for name in names:
        assert [m.pose.position.x for m in boxes[name]] == [
            m.pose.position.x for _, m in recorded[name]]
    # The report: a column per rider, the line's rows, and each rider's figures as the
    # core's summary has them (from 100 Hz samples: within 0.5 km/h).
    table = _cli('report', str(path))
    assert table.returncode == 0, table.stderr
    assert 'two.mcap #0' in table.stdout and 'two.mcap #1' in table.stdout
    assert 'line: min gap between riders [m]' in table.stdout
    out = _cli('report', str(path), '--json')
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    sim = Simulator(Params(values))
    sim.step_to(2.0, 0.0)
    core = sim.summary()
    assert summary['rider_count'] == 2 and len(summary['riders']) == 2
    for mine, theirs in zip(summary['riders'], core['riders'], strict=True):
        assert mine['max_speed_kmh'] == pytest.approx(theirs['max_speed_kmh'], abs=0.5)
        assert mine['energy_balance_rel'] is None  # a rider's energy is the line's
    a = reference(values, 200, brake=lambda i, v: 0.0)
    gap = min(a[0][k] - a[1][k] for k in range(150, 201))
    assert summary['min_gap_m'] == pytest.approx(gap, rel=1e-12)
    csv = tmp_path / 'csv'
    assert _cli('report', str(path), '--csv', str(csv)).returncode == 0
    assert (csv / 'two_rider_1_trolley_pose.csv').exists()


def test_the_two_rider_foxglove_layout_plots_recorded_fields(tmp_path):
    from ament_index_python.packages import get_package_share_directory
    layout_path = os.path.join(get_package_share_directory('slide_sim'), 'config', 'foxglove',
                               'slide_sim_two_riders.json')
    with open(layout_path, encoding='utf-8') as stream:
        layout = json.load(stream)
    panels = layout['configById']
    path = tmp_path / 'two.mcap'
    # A command on each trolley, so that the commands' channels hold a message.
    events = [Event(stamp_ns(0.5), 'command', (i, 300.0)) for i in (0, 1)]
    record_run(Params(two_riders(**{'sim.duration': 2.0})), str(path), events=events)
    read = _rosbags_read(path)
    first = {topic: messages[0][1] for topic, messages in read.items()}
    plotted = [p['value'] for key, cfg in panels.items() if key.startswith('Plot!')
               for p in cfg['paths']]
    assert any('/rider_1/' in v for v in plotted) and any('/rider_0/' in v for v in plotted)
    for value in plotted:
        topic, _, fields = value.partition('.')
        msg = first[topic]
        for name in fields.split('.'):
            msg = getattr(msg, name)
        assert isinstance(msg, float), value
    frames = {t.child_frame_id for t in first['/tf'].transforms}
    assert panels['3D!slidesim']['followTf'] in frames
    assert set(panels['3D!slidesim']['topics']) <= set(first)


@pytest.mark.timeout(120)
def test_the_node_publishes_each_riders_topics_over_dds():
    values = two_riders()
    with closed_loop(values) as loop:
        brakes = TrolleyBrakes(loop.context, (0, 1))
        watcher = Node('watcher', context=loop.context)
        poses = {i: collect(watcher, PoseStamped, rider_name(TROLLEY_POSE, i, 2))
                 for i in (0, 1)}
        tension = collect(watcher, Float64, 'cable/tension')
        loop.run([brakes, watcher], until='time', time_limit=0.5)
        brakes.destroy_node()
        watcher.destroy_node()
    a = reference(two_riders(), 50)
    for i in (0, 1):
        # Every state the controller answered came to this reader too (the last one, after
        # which the run ends, may not have), each rider's the core's.
        x = {round(seconds(m.header.stamp) * RATE): m.pose.position.x for m in poses[i]}
        assert set(range(50)) <= set(x) <= set(range(51))
        assert all(v == a[i][k] for k, v in x.items())
    assert len(tension) >= 50 and all(m.data > 0.0 for m in tension)


@pytest.mark.timeout(300)
@pytest.mark.parametrize('name', ['zipline_massless', 'zipline'])
def test_two_riders_bytes_equal_their_message_objects_encoded(name):
    # The emitter's packed bytes of every state message, /tf and the markers against the
    # same numbers in rclpy message objects encoded one by one (the markers by the schema
    # encoder): a massless line and the shipped line on its heavy rope, while rider 1 waits,
    # leaves, and both are on the rope (the heavy cable's polyline gains a segment then).
    from slide_sim.messages.markers import CableMarkers
    from slide_sim.messages.state import StateMessages
    from slide_sim.recording import cdr
    from slide_sim.recording.emitter import StepEmitter
    from slide_sim.recording.riders_run import make_run
    from slide_sim.recording.tf import TfState
    source = MASSLESS if name == 'zipline_massless' else os.path.join(
        HERE, '..', 'config', 'zipline.yaml')
    params = Params({**load_params_file(source), **TWO, 'sim.duration': 3.0})
    run = make_run(params)
    emitter = StepEmitter(run, tf=True)
    frame = params['frame_id']
    objects = [StateMessages(frame, i) for i in (0, 1)]
    layout = topics.step_topics(2)
    messages = [getattr(objects[e.rider], e.topic.state) for e in layout]
    tf = TfState(frame, 2)
    markers = CableMarkers(frame, run.sim, 2)
    counts = set()
    while True:
        handed = []
        step = emitter.emit(run, first=handed.append)
        assert handed == [step.state[:topics.motion_count(2)]]
        for o in objects:
            o.fill(run.sim)
        # The line's cable/tension is the cable's largest, not rider 0's trolley's.
        objects[0].tension.data = run.sim.tension
        assert step.state == [cdr.encode(m) for m in messages], (name, run.k)
        transforms = [v for o in objects for v in
                      tf_values(o.trolley_pose.pose, o.payload_pose.pose)]
        stamp = objects[0].clock.clock
        assert step.tf == tf.packer.pack(stamp.sec, stamp.nanosec, transforms)
        if step.markers is not None:
            array = markers.fill(objects)
            assert step.markers == cdr.encode(array), (name, run.k)
            counts.add(len(array.markers[1].points))
        if run.done:
            break
        run.step()
    assert len(counts) == (2 if name == 'zipline' else 1), counts


def tf_values(trolley_pose, payload_pose):
    from slide_sim.recording.tf import transform_values
    return transform_values(trolley_pose, payload_pose)


def test_a_rider_not_released_in_the_recording_reads_as_not_released(tmp_path):
    path = tmp_path / 'early.mcap'
    values = {**two_riders(), 'dispatch.interval_s': 5.0, 'sim.duration': 1.0}
    record_run(Params(values), str(path))
    from slide_sim import analysis
    run = analysis.load(str(path))
    assert run.summary['riders'][1] == {'released': False, 'samples': 0}
    assert run.summary['riders'][0]['released'] and run.summary['min_gap_m'] is None
    assert run.riders[0].summary['samples'] == 101  # rider 0's run: every state


@pytest.mark.timeout(120)
def test_a_change_of_the_rider_count_is_refused_with_the_reason():
    # The node's topics are its riders': dispatch.count changes on a restart, not a reset.
    from rclpy.parameter import Parameter
    from std_srvs.srv import Trigger

    from slide_sim.ros.zipline_sim import ZiplineSim
    values = {**two_riders(), 'sim.time_mode': 'max', 'record.enabled': False}
    with ros_context() as ctx:
        node = ZiplineSim(context=ctx, parameter_overrides=[
            Parameter(k, value=v) for k, v in values.items()])
        try:
            assert node.riders == 2 and len(node.brake_callbacks) == 2
            refused = node.set_parameters([Parameter('dispatch.count', value=3)])[0]
            assert not refused.successful
            assert 'dispatch.count = 3' in refused.reason and 'restart' in refused.reason
            assert node.simulation.pending['dispatch.count'] == 2
            assert node.set_parameters([Parameter('dispatch.count', value=2)])[0].successful
            assert node.reset_callback(Trigger.Request(), Trigger.Response()).success
        finally:
            node.close()
            node.destroy_node()


def test_with_state_faults_each_rider_is_shown_its_own_noise_and_the_truth_recorded():
    from slide_sim.recording.emitter import StepEmitter
    from slide_sim.recording.riders_run import make_run
    values = {**two_riders(), 'sim.duration': 3.0, 'faults.position_noise': 0.05}
    run = make_run(Params(values))
    emitter = StepEmitter(run, faults=True)
    layout = [e.name for e in emitter.layout]
    for _ in range(200):  # both riders on the line
        step = emitter.emit(run)
        run.step()
    poses = [layout.index(f'rider_{i}/trolley/pose') for i in (0, 1)]
    decoded = [STORE.deserialize_cdr(step.published[k], 'geometry_msgs/msg/PoseStamped')
               for k in poses]
    truth = [STORE.deserialize_cdr(step.state[k], 'geometry_msgs/msg/PoseStamped')
             for k in poses]
    errors = [d.pose.position.x - t.pose.position.x for d, t in zip(decoded, truth,
                                                                    strict=True)]
    # Each rider's own draw (one noise repeated for both would give equal errors).
    assert errors[0] != 0.0 and errors[1] != 0.0 and errors[0] != errors[1]
    assert all(abs(e) < 0.5 for e in errors)
