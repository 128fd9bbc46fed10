"""The ROS simulation standard (simulation_interfaces) as a tool written for it meets zipline_sim.

The client is ``examples/sim_standard_client.py``: rclpy and simulation_interfaces only, no
slide_sim import. The node runs as its own process over real DDS; the numbers it answers are
checked against the core run headless here (slide_sim is imported by the test, never by the
client), its recordings with the independent readers mcap and rosbags.
"""

import importlib.util
import json
import math
import os
import signal
import subprocess
import sys

from conftest import REPO
from mcap.reader import make_reader
import pytest
from rosbags.rosbag2 import Reader as RosbagsReader
from rosutil import ros_context, start, start_python

from slide_sim.core.initial_conditions import solve_initial
from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file
from slide_sim.core.run import Run
from slide_sim.core.units import SIM_EPOCH_NS, stamp_ns

CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')
CLIENT_SCRIPT = os.path.join(REPO, 'examples', 'sim_standard_client.py')
CONTROLLER = os.path.join(REPO, 'test', 'scripted_controller.py')

_spec = importlib.util.spec_from_file_location('sim_standard_client', CLIENT_SCRIPT)
standard = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(standard)

from simulation_interfaces.msg import EntityState, Result, SimulationState  # noqa: E402
from simulation_interfaces.srv import SetEntityState, SetSimulationState  # noqa: E402

PARAMS = load_params_file(CONFIG)
RATE = PARAMS['sim.rate']
STEP_NS = round(1e9 / RATE)
SUCCEEDED, CANCELED = 4, 5  # action_msgs/GoalStatus


def ns_of(state) -> int:
    return state.header.stamp.sec * 1_000_000_000 + state.header.stamp.nanosec


def start_node(path, *extra):
    return start('zipline_sim', '--ros-args', '--params-file', CONFIG,
                 '-p', 'sim.duration:=0.0', '-p', f'record.path:={path}', *extra)


def finish(proc, timeout=60):
    """Wait for a node process to end by itself; return its log (kill it if it does not)."""
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate(timeout=30)
        raise AssertionError(f'the node did not end within {timeout} s:\n{out}{err}') from None
    return out + err


def complete(path) -> int:
    """Return the message count of a complete MCAP file (summary and index), read twice."""
    with open(path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None, f'{path}: no summary (the file was not finished)'
    with RosbagsReader(path) as reader:
        counted = sum(c.msgcount for c in reader.connections)
    assert counted == summary.statistics.message_count
    return counted


@pytest.fixture
def node(tmp_path):
    """Yield a client of the standard (this process), a zipline_sim process, its file."""
    path = tmp_path / 'run.mcap'
    proc = start_node(path, '-p', 'sim.time_mode:=realtime')
    with ros_context() as ctx:
        client = standard.StandardClient('/zipline_sim', context=ctx)
        try:
            client.wait(90.0)
            yield client, proc, path
        finally:
            client.close()
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
            finish(proc)


@pytest.mark.timeout(240)
def test_the_standalone_script_pauses_steps_resets_and_quits_with_the_recording_complete(
        tmp_path):
    path = tmp_path / 'run.mcap'
    proc = start_node(path, '-p', 'sim.time_mode:=realtime')
    script = start_python(CLIENT_SCRIPT, '--steps', '10', '--timeout', '90')
    out, err = script.communicate(timeout=180)
    log = finish(proc)
    assert script.returncode == 0, out + err + log
    calls = {line['call']: line for line in map(json.loads, out.splitlines())}
    assert SimulationState.STATE_PAUSED == calls['get_simulation_state']['state']
    before, after, again = calls['trolley_before'], calls['trolley_after'], calls['trolley_reset']
    assert round((after['t'] - before['t']) * RATE) == 10  # exactly 10 steps (stamps 10 ms)
    assert after['x'] != before['x']
    assert again['t'] == SIM_EPOCH_NS * 1e-9 and again['x'] == PARAMS['initial.position']
    assert again['vx'] == 0.0
    # Quitting ended the node cleanly: exit 0, the summary logged, both recordings finished.
    assert proc.returncode == 0, log
    assert 'summary: t =' in log and 'Traceback' not in log
    assert complete(path) > 100
    assert complete(tmp_path / 'run-run2.mcap') > 0  # the run after the reset


@pytest.mark.timeout(240)
def test_pause_step_ten_reset_against_the_core(node):
    client, proc, _ = node
    features = client.features()
    assert {10, 11, 12, 20, 24, 25, 26, 31, 32, 33} <= set(features)
    assert not {0, 1, 5} & set(features)  # no spawning, deleting or bounds
    step = client.step(1)
    assert step.result == Result.RESULT_OPERATION_FAILED  # playing: the standard's answer
    assert client.set_state(SimulationState.STATE_PAUSED).result == Result.RESULT_OK
    assert client.state() == SimulationState.STATE_PAUSED
    again = client.set_state(SimulationState.STATE_PAUSED)
    assert again.result == SetSimulationState.Response.ALREADY_IN_TARGET_STATE
    _, before = client.entity_state('trolley')
    _, still = client.entity_state('trolley')
    assert ns_of(still) == ns_of(before)  # paused: time stands
    assert client.step(10).result == Result.RESULT_OK
    _, after = client.entity_state('trolley')
    assert ns_of(after) - ns_of(before) == 10 * STEP_NS
    # The trolley moved. Not necessarily forward: in the first second the pendulum's swing
    # pulls it back for 13 ticks near x = 1.63 m, where a pause of the realtime run can land.
    assert after.pose.position.x != before.pose.position.x
    _, rider = client.entity_state('rider')
    assert ns_of(rider) == ns_of(after)
    assert rider.pose.position.z < after.pose.position.z  # hanging below the trolley
    assert rider.header.frame_id == PARAMS['frame_id']
    # Reset: the initial state, as the core solves it, and still paused.
    assert client.reset().result == Result.RESULT_OK
    _, start_state = client.entity_state('trolley')
    f0, _ = solve_initial(Params(PARAMS))
    assert ns_of(start_state) == SIM_EPOCH_NS
    assert start_state.pose.position.x == PARAMS['initial.position']
    assert start_state.pose.position.z == -f0
    assert start_state.twist.linear.x == 0.0
    assert client.state() == SimulationState.STATE_PAUSED
    # Ten steps from there are the core's ten ticks, to the bit.
    assert client.step(10).result == Result.RESULT_OK
    _, stepped = client.entity_state('trolley')
    core = Run(Params(PARAMS))
    for _ in range(10):
        core.step()
    assert stepped.pose.position.x == core.state.a
    assert stepped.twist.linear.x == core.state.u
    # A scope slide_sim cannot honour alone is refused, not half done.
    refused = client.reset(scope=1)  # SCOPE_TIME only
    assert refused.result == Result.RESULT_FEATURE_UNSUPPORTED
    _, unchanged = client.entity_state('trolley')
    assert ns_of(unchanged) == ns_of(stepped)


@pytest.mark.timeout(240)
def test_stop_play_and_quit(node):
    client, proc, path = node
    assert client.set_state(SimulationState.STATE_STOPPED).result == Result.RESULT_OK
    assert client.state() == SimulationState.STATE_STOPPED
    _, state = client.entity_state('trolley')
    assert ns_of(state) == SIM_EPOCH_NS  # stopped = paused at the start
    assert client.set_state(SimulationState.STATE_PLAYING).result == Result.RESULT_OK
    assert client.state() == SimulationState.STATE_PLAYING
    assert client.set_state(SimulationState.STATE_QUITTING).result == Result.RESULT_OK
    log = finish(proc)
    assert proc.returncode == 0, log
    assert complete(path) > 0 and complete(path.with_name('run-run2.mcap')) > 0


@pytest.mark.timeout(240)
def test_simulate_steps_reports_each_step_and_a_cancel_stops_it_midway(node):
    client, _, _ = node
    assert client.set_state(SimulationState.STATE_PAUSED).result == Result.RESULT_OK
    _, before = client.entity_state('trolley')
    status, result, feedback = client.simulate(5)
    assert status == SUCCEEDED and result.result == Result.RESULT_OK
    # One feedback per step, in order (the client library drops those after the result).
    assert feedback and feedback == list(range(feedback[0], feedback[-1] + 1))
    assert feedback[-1] <= 5
    _, after = client.entity_state('trolley')
    assert ns_of(after) - ns_of(before) == 5 * STEP_NS
    # A long goal, cancelled after a few steps: it ends early, and every step it took counts.
    status, result, feedback = client.simulate(100_000, cancel_after=3)
    assert status == CANCELED, (status, result.error_message)
    _, end = client.entity_state('trolley')
    taken = (ns_of(end) - ns_of(after)) // STEP_NS
    assert 3 <= taken < 100_000
    assert f'cancelled after {taken} of 100000 steps' == result.error_message
    assert client.state() == SimulationState.STATE_PAUSED


@pytest.mark.timeout(240)
def test_unknown_entities_and_unphysical_states_get_the_standards_errors(node):
    client, _, _ = node
    assert sorted(client.entities()) == ['rider', 'trolley']
    result, _ = client.entity_state('gondola')
    assert result.result == Result.RESULT_NOT_FOUND and 'gondola' in result.error_message
    assert client.set_entity_state('gondola', EntityState()).result == \
        Result.RESULT_NOT_FOUND
    info = client.call('get_entity_info', standard.GetEntityInfo.Request(entity='gondola'))
    assert info.result.result == Result.RESULT_NOT_FOUND
    assert client.set_state(SimulationState.STATE_PAUSED).result == Result.RESULT_OK
    params = Params(PARAMS)
    x = 200.0
    z = -solve_initial(params.replace({'initial.position': x}))[0]
    placed = EntityState()
    placed.header.frame_id = PARAMS['frame_id']
    placed.pose.position.x, placed.pose.position.z = x, z
    placed.pose.orientation.w = 1.0
    # Off the cable (5 m above it), past the lower support, not a unit quaternion: refused.
    invalid = SetEntityState.Response.INVALID_POSE
    off = EntityState()
    off.pose.position.x, off.pose.position.z, off.pose.orientation.w = x, z + 5.0, 1.0
    assert client.set_entity_state('trolley', off).result == invalid
    beyond = EntityState()
    beyond.pose.position.x, beyond.pose.orientation.w = PARAMS['cable.span'] + 10.0, 1.0
    assert client.set_entity_state('trolley', beyond).result == invalid
    bad_q = EntityState()
    bad_q.pose.position.x, bad_q.pose.position.z = x, z
    bad_q.pose.orientation.w = 0.0  # (0, 0, 0, 0): the default is the identity (w = 1)
    assert client.set_entity_state('trolley', bad_q).result == invalid
    # Straight down through the cable: not along it.
    falling = EntityState()
    falling.pose = placed.pose
    falling.twist.linear.z = -5.0
    assert client.set_entity_state('trolley', falling).result == \
        Result.RESULT_OPERATION_FAILED
    assert client.set_entity_state('rider', placed).result == \
        Result.RESULT_FEATURE_UNSUPPORTED
    _, unchanged = client.entity_state('trolley')
    assert unchanged.pose.position.x != x  # nothing refused moved it
    # On the cable at x, moving along it at 5 m/s: placed, and the run restarts from there.
    slope = (solve_initial(params.replace({'initial.position': x + 1e-3}))[0]
             - solve_initial(params.replace({'initial.position': x - 1e-3}))[0]) / 2e-3
    norm = math.hypot(1.0, slope)
    placed.twist.linear.x, placed.twist.linear.z = 5.0 / norm, -5.0 * slope / norm
    assert client.set_entity_state('trolley', placed).result == Result.RESULT_OK
    _, now = client.entity_state('trolley')
    assert now.pose.position.x == x and now.pose.position.z == z
    assert math.hypot(now.twist.linear.x, now.twist.linear.z) == pytest.approx(5.0, rel=1e-9)
    assert ns_of(now) == SIM_EPOCH_NS
    assert client.step(10).result == Result.RESULT_OK
    _, moved = client.entity_state('trolley')
    assert moved.pose.position.x == pytest.approx(x + 0.5, abs=0.05)  # 0.1 s at ~5 m/s
    # A reset goes back to the node's own initial state, not the placement.
    assert client.reset().result == Result.RESULT_OK
    _, reset = client.entity_state('trolley')
    assert reset.pose.position.x == PARAMS['initial.position']


def lockstep_reference(states: int, base: float):
    """Return (t, u, w) of states 0..states-1 of the scripted closed loop run headless."""
    run = Run(Params({**PARAMS, 'sim.time_mode': 'lockstep'}),
              controller=lambda t, sim: base + min(40.0 * abs(sim.state.u), 900.0))
    rows = []
    for _ in range(states):
        s = run.state
        sec, nanosec = divmod(stamp_ns(run.t), 1_000_000_000)  # as the controller reads it
        rows.append((sec + nanosec * 1e-9, s.u, -s.v))
        run.step()
    return rows


@pytest.mark.timeout(300)
def test_in_lockstep_each_requested_step_waits_for_the_controllers_answer(tmp_path):
    """StepSimulation and SimulateSteps keep the lockstep contract: one answer per state.

    The scripted controller answers each state once with a command computed from it; had a
    step been taken before the answer to its state arrived, it would hold the previous
    command and the trajectory would leave the core's closed loop run headless.
    """
    path = tmp_path / 'run.mcap'
    proc = start_node(path, '-p', 'sim.time_mode:=lockstep', '-p', 'sim.lockstep_timeout:=30.0')
    controller = start_python(CONTROLLER, '100000', '300.0')
    try:
        with ros_context() as ctx:
            client = standard.StandardClient('/zipline_sim', context=ctx)
            try:
                client.wait(90.0)
                assert client.set_state(SimulationState.STATE_PAUSED).result == \
                    Result.RESULT_OK
                _, before = client.entity_state('trolley')
                assert client.step(10).result == Result.RESULT_OK
                status, result, feedback = client.simulate(7)
                assert status == SUCCEEDED and result.result == Result.RESULT_OK
                _, after = client.entity_state('trolley')
                assert ns_of(after) - ns_of(before) == 17 * STEP_NS
                assert client.set_state(SimulationState.STATE_QUITTING).result == \
                    Result.RESULT_OK
            finally:
                client.close()
        log = finish(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
        controller.send_signal(signal.SIGINT)
        out, err = controller.communicate(timeout=60)
    assert proc.returncode == 0, log
    assert 'lockstep timeouts: 0' in log, log
    rows = [tuple(float.fromhex(v) for v in line.split()) for line in out.splitlines()]
    last = (ns_of(after) - SIM_EPOCH_NS) // STEP_NS
    assert len(rows) >= last + 1, err
    assert rows[:last + 1] == lockstep_reference(last + 1, 300.0)


def test_the_client_imports_nothing_of_slide_sim():
    with open(CLIENT_SCRIPT, encoding='utf-8') as stream:
        text = stream.read()
    imported = [line.split()[1] for line in text.splitlines()
                if line.startswith(('import ', 'from '))]
    assert not [m for m in imported if m.startswith('slide_sim')]
    assert {m.split('.')[0] for m in imported} <= {
        'argparse', 'json', 'sys', 'time', 'rclpy', 'simulation_interfaces'}
    assert sys.modules.get('sim_standard_client') is None  # loaded by path, not installed


def replay(recording, *calls):
    """Run zipline_replay paused on ``recording``, ``calls(client)`` in turn; return its log."""
    proc = start('zipline_replay', str(recording), '--start-paused')
    try:
        with ros_context() as ctx:
            client = standard.StandardClient('/zipline_replay', context=ctx)
            try:
                client.wait(90.0, services=('get_simulator_features', 'get_simulation_state',
                                            'set_simulation_state', 'step_simulation'))
                for call in calls:
                    call(client)
            finally:
                client.close()
        log = finish(proc)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, log
    assert 'Traceback' not in log
    return log


@pytest.mark.timeout(240)
def test_the_replay_steps_through_the_file_and_quits_through_the_standard(short_recording):
    def paused(client):
        features = set(client.features())
        assert {24, 25, 26, 31, 32} <= features and not {10, 11, 20, 33} & features
        assert client.state() == SimulationState.STATE_PAUSED
        assert client.set_state(SimulationState.STATE_STOPPED).result == \
            Result.RESULT_FEATURE_UNSUPPORTED  # a replay is not rewound
        assert client.step(5).result == Result.RESULT_OK
        assert client.set_state(SimulationState.STATE_QUITTING).result == Result.RESULT_OK
    assert 'played 5 messages' in replay(short_recording, paused)  # a step: one message

    def playing(client):
        assert client.set_state(SimulationState.STATE_PLAYING).result == Result.RESULT_OK
        assert client.state() == SimulationState.STATE_PLAYING
        assert client.step(1).result == Result.RESULT_OPERATION_FAILED
        assert client.set_state(SimulationState.STATE_PAUSED).result == Result.RESULT_OK
        assert client.state() == SimulationState.STATE_PAUSED
        assert client.set_state(SimulationState.STATE_QUITTING).result == Result.RESULT_OK
    replay(short_recording, playing)


@pytest.mark.timeout(240)
def test_every_rider_on_the_line_is_an_entity_of_the_standard(tmp_path):
    """Two riders: trolley_<i> and rider_<i>, each in the core's state; placing one refused."""
    from slide_sim.recording.riders_run import make_run
    extra = {'dispatch.count': 2, 'dispatch.interval_s': 0.05}
    proc = start_node(tmp_path / 'run.mcap', '-p', 'sim.time_mode:=realtime',
                      *[a for k, v in extra.items() for a in ('-p', f'{k}:={v}')])
    with ros_context() as ctx:
        client = standard.StandardClient('/zipline_sim', context=ctx)
        try:
            client.wait(90.0)
            assert client.entities() == ['trolley_0', 'rider_0', 'trolley_1', 'rider_1']
            result, _ = client.entity_state('trolley')
            assert result.result == Result.RESULT_NOT_FOUND and 'trolley_1' in result.error_message
            assert client.set_state(SimulationState.STATE_PAUSED).result == Result.RESULT_OK
            assert client.reset().result == Result.RESULT_OK
            assert client.step(10).result == Result.RESULT_OK
            states = {name: client.entity_state(name)[1] for name in client.entities()}
            placed = client.set_entity_state('trolley_1', states['trolley_1'])
            assert placed.result == Result.RESULT_FEATURE_UNSUPPORTED
        finally:
            client.close()
            proc.send_signal(signal.SIGINT)
            log = finish(proc)
    assert proc.returncode == 0 and 'Traceback' not in log, log
    core = make_run(Params({**PARAMS, **extra}))
    for _ in range(10):
        core.step()
    for i in range(2):
        trolley, rider = states[f'trolley_{i}'], states[f'rider_{i}']
        assert ns_of(trolley) == ns_of(rider) == SIM_EPOCH_NS + 10 * STEP_NS
        assert trolley.pose.position.x == core.sim.riders[i].a
        assert trolley.twist.linear.x == core.sim.riders[i].u
        assert rider.pose.position.z < trolley.pose.position.z
    assert states['trolley_1'].twist.linear.x < states['trolley_0'].twist.linear.x  # 50 ms later
