"""The zipline_sim node's life cycle as a ROS user meets it: start, signals, reset, the end.

Real rclpy and DDS throughout; the node runs in this process or as its own executable.
"""

import json
import math
import os
import signal
import time

from conftest import REPO
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from mcap.reader import make_reader
import numpy as np
import pytest
from rosutil import (
    executor_for,
    overrides,
    ros_context,
    spin_until,
    start,
    start_python,
    wait_subscribed,
)
from std_srvs.srv import SetBool, Trigger
from test_node import client_node, collect, seconds

from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file
from slide_sim.core.run import Run
from slide_sim.ros.zipline_sim import ZiplineSim


def run_core(params):
    """Return the trolley's final position of ``params`` run headless by the core.

    Stepped tick by tick, as the node steps: the open-loop path's long steps would agree
    only to the integrator's accuracy, and these tests compare to the bit.
    """
    return Run(params).run_to_end(ticks=True).state.a

CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')
PAPER = os.path.join(REPO, 'config', 'paper_long_mass.yaml')


def call(executor, client, request):
    assert client.wait_for_service(timeout_sec=10.0)
    future = client.call_async(request)
    spin_until(executor, future.done)
    return future.result()


def test_two_sigints_finish_the_file_and_the_summary_is_logged_first(tmp_path):
    path = tmp_path / 'interrupted.mcap'
    proc = start('zipline_sim', '--ros-args', '--params-file', CONFIG,
                 '-p', 'sim.time_mode:=realtime', '-p', 'sim.duration:=0.0',
                 '-p', f'record.path:={path}')
    deadline = time.monotonic() + 60
    while not (path.exists() and path.stat().st_size > 20_000):  # running and flushed once
        assert time.monotonic() < deadline and proc.poll() is None
        time.sleep(0.1)
    # What a terminal's Ctrl-C under ros2 launch does: SIGINT to the group, and launch
    # forwards another one while the node is shutting down.
    proc.send_signal(signal.SIGINT)
    time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    log = out + err
    assert proc.returncode == 0, log
    assert 'summary: t =' in log and 'recorded' in log
    assert 'Traceback' not in log and 'KeyboardInterrupt' not in log
    assert 'Failed to publish log message to rosout' not in log
    with open(path, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None and summary.statistics.message_count > 100


def test_a_reset_that_cannot_start_its_recording_says_so_and_the_node_goes_on(tmp_path):
    path = tmp_path / 'run.mcap'
    (tmp_path / 'run-run2.mcap').write_bytes(b'an earlier run; keep it')
    with ros_context('--params-file', CONFIG) as ctx:
        sim = ZiplineSim(context=ctx, parameter_overrides=overrides({
            'record.path': str(path), 'sim.duration': 0.0}))
        helper = client_node(ctx)
        ex = executor_for(ctx, sim, helper)
        response = call(ex, helper.reset, Trigger.Request())
        assert not response.success
        assert 'run-run2.mcap' in response.message and 'exists' in response.message
        # Still alive and stepping: pause, then step.
        assert call(ex, helper.pause, SetBool.Request(data=True)).success
        assert call(ex, helper.step, Trigger.Request()).success
        assert sim.simulation.k == 1
        assert (tmp_path / 'run-run2.mcap').read_bytes() == b'an earlier run; keep it'
        sim.close()
        sim.destroy_node()
        helper.destroy_node()


def test_max_mode_publishes_diagnostics_on_simulated_time_and_a_final_status():
    with ros_context('--params-file', CONFIG) as ctx:
        sim = ZiplineSim(context=ctx, parameter_overrides=overrides({
            'sim.time_mode': 'max', 'sim.duration': 5.0, 'record.enabled': False}))
        listener = client_node(ctx)
        arrays = collect(listener, DiagnosticArray, '/diagnostics')
        ex = executor_for(ctx, sim, listener)
        wait_subscribed(ex, sim, '/diagnostics')
        assert sim.run(ex) == 0
        spin_until(ex, lambda: arrays and arrays[-1].status[0].message.startswith('run ended'))
    stamps = [seconds(a.header.stamp) for a in arrays]
    # At least 1 Hz of simulated time, whatever the wall time (a max run lasts < 1 s).
    assert stamps[:6] == [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    final = arrays[-1].status[0]
    # Five seconds of the ride: it ran fine, but the rider is not at rest in the landing zone,
    # and the line's criteria say so (a WARN, not an OK).
    assert final.level == final.WARN
    assert final.message.startswith('run ended: duration; criteria failed: ')
    values = {kv.key: kv.value for kv in final.values}
    assert values['stop_reason'] == 'duration' and float(values['sim_time_s']) == 5.0
    assert float(values['max_speed_kmh']) > 10.0
    assert 'comes_to_rest_in_landing_zone' in values['criteria_failed'].split(', ')


def test_a_run_that_leaves_the_line_ends_with_a_warn_that_says_so():
    with ros_context('--params-file', PAPER) as ctx:
        sim = ZiplineSim(context=ctx, parameter_overrides=overrides({
            'sim.time_mode': 'max', 'sim.duration': 30.0, 'record.enabled': False}))
        listener = client_node(ctx)
        arrays = collect(listener, DiagnosticArray, '/diagnostics')
        ex = executor_for(ctx, sim, listener)
        wait_subscribed(ex, sim, '/diagnostics')
        assert sim.run(ex) == 0
        spin_until(ex, lambda: arrays and arrays[-1].status[0].message.startswith('run ended'))
        summary = sim.summary()
    final = arrays[-1].status[0]
    values = {kv.key: kv.value for kv in final.values}
    assert final.level == final.WARN and 'stays_on_line' in final.message
    assert values['passed_support'] == 'lower'
    assert float(values['passed_support_time_s']) == summary['arrival_time_s']
    # Within 0.5 s of the arrival at 25.2 s the paper's trolley is 0.6 m past the support.
    assert summary['passed_support']['speed_kmh'] > 100.0


def test_stop_on_arrival_in_the_node_ends_at_the_arrival_instant():
    with ros_context('--params-file', PAPER) as ctx:
        sim = ZiplineSim(context=ctx, parameter_overrides=overrides({
            'sim.time_mode': 'max', 'sim.stop_on_arrival': True, 'record.enabled': False}))
        listener = client_node(ctx)
        poses = collect(listener, PoseStamped, '/trolley/pose')
        ex = executor_for(ctx, sim, listener)
        wait_subscribed(ex, sim, '/trolley/pose')
        assert sim.run(ex) == 0
        steps = sim.simulation.k
        spin_until(ex, lambda: len(poses) == steps + 1)
        arrival = sim.summary()['arrival_time_s']
    last = poses[-1]
    assert 25.0 < arrival < 25.5  # the paper's longer cable arrives at about 25.2 s
    assert last.pose.position.x == 600.0 or abs(last.pose.position.x - 600.0) < 1e-9
    assert abs(seconds(last.header.stamp) - arrival) < 1e-9


def test_lockstep_gives_up_with_an_error_when_its_controller_is_gone():
    controller = start_python(os.path.join(REPO, 'test', 'scripted_controller.py'), '30')
    sim = start('zipline_sim', '--ros-args', '--params-file', CONFIG,
                '-p', 'sim.time_mode:=lockstep', '-p', 'sim.duration:=600.0',
                '-p', 'sim.lockstep_timeout:=2.0', '-p', 'record.enabled:=false')
    try:
        out, err = sim.communicate(timeout=120)  # the controller answers 30 states, then quits
    finally:
        for p in (sim, controller):
            if p.poll() is None:
                p.kill()
        controller.communicate(timeout=30)
    assert sim.returncode == 1, err
    assert 'is gone' in out + err and 'Traceback' not in out + err


def test_the_first_run_compiles_its_kernels_before_simulated_time_starts(tmp_path):
    # An empty kernel cache stands in for a fresh install (the colcon route has no warm-up).
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / 'numba'))
    proc = start('zipline_sim', '--ros-args', '--params-file', CONFIG,
                 '-p', 'sim.time_mode:=realtime', '-p', 'sim.duration:=2.0',
                 '-p', 'record.enabled:=false', env=env)
    out, err = proc.communicate(timeout=300)
    log = out + err
    assert proc.returncode == 0, log
    assert log.count('compiled the physics kernels') == 1
    assert 'WARN' not in log  # on schedule from the first step: no re-anchoring


def test_a_typo_in_a_params_file_is_refused_with_the_closest_names(tmp_path):
    typo = tmp_path / 'typo.yaml'
    typo.write_text('/**:\n  ros__parameters:\n    body.mas: 90.0\n    sim.duration: 1.0\n')
    proc = start('zipline_sim', '--ros-args', '--params-file', str(typo))
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, out + err
    assert "'body.mas'" in out + err and "'body.mass'" in out + err
    assert 'Traceback' not in out + err


@pytest.mark.parametrize('content', [None, b'\xff\xfe\x00binary', 'folder'])
def test_a_missing_binary_or_folder_params_file_is_named_and_exits_2(tmp_path, content):
    path = tmp_path / 'params.yaml'
    if content == 'folder':
        path.mkdir()
    elif content is not None:
        path.write_bytes(content)
    proc = start('zipline_sim', '--ros-args', '--params-file', str(path))
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, out + err
    assert str(path) in out + err and 'Traceback' not in out + err


def test_the_node_publishes_anchor_forces_rider_acceleration_and_devices(tmp_path):
    from geometry_msgs.msg import WrenchStamped

    from slide_sim.recording import bag
    path = tmp_path / 'ride.mcap'
    with ros_context('--params-file', CONFIG) as ctx:
        # On a massless cable (the shipped line's rope taken off): see the anchors below.
        sim = ZiplineSim(context=ctx, parameter_overrides=overrides({
            'sim.time_mode': 'max', 'sim.duration': 60.0, 'record.path': str(path),
            'cable.mass_per_length': 0.0, 'cable.install_sag_ratio': 0.0,
            'cable.length': 603.2}))
        listener = client_node(ctx)
        live = collect(listener, WrenchStamped, '/anchors/upper/wrench')
        ex = executor_for(ctx, sim, listener)
        wait_subscribed(ex, sim, '/anchors/upper/wrench')
        assert sim.run(ex) == 0
        spin_until(ex, lambda: len(live) > 100)  # max mode: DDS may drop (keep-last 10)
        stroke = sim.summary()['devices']['arrest']['max_stroke_m']
        sim.close()
    # Every step is in the file (the node publishes the bytes it records).
    rows: dict[str, dict[int, object]] = {}
    for topic, ns, _, decode in bag.messages(bag.RunFile(str(path)), {
            'anchors/upper/wrench', 'anchors/lower/wrench', 'cable/tension',
            'rider/acceleration', 'devices/state'}):
        rows.setdefault(topic, {})[ns] = decode()
    upper, lower = rows['anchors/upper/wrench'], rows['anchors/lower/wrench']
    tension, devices = rows['cable/tension'], rows['devices/state']
    assert len(upper) == len(lower) == len(tension) == len(devices) == 6001
    # The massless cable pulls each anchor with the tension along the segment.
    for ns in list(tension)[::500]:
        for msg in (upper[ns], lower[ns]):
            f = msg.wrench.force
            assert abs(math.hypot(f.x, f.y, f.z) - tension[ns].data) <= 1e-9 * tension[ns].data
    first = min(upper)
    # The cable pulls each anchor toward the rider: A (at the top) forward and down, B (60 m
    # lower, the rider still near the top) back and up.
    assert upper[first].wrench.force.x > 0.0 > upper[first].wrench.force.z
    assert lower[first].wrench.force.x < 0.0 < lower[first].wrench.force.z
    names = devices[first].name
    assert 'arrest' in names
    k = names.index('arrest')
    # Sampled each step against the core's maximum over its internal steps.
    assert max(d.position[k] for d in devices.values()) == pytest.approx(stroke, rel=1e-3)
    assert min(d.effort[k] for d in devices.values()) < -100.0  # braking toward A
    assert any(abs(a.accel.linear.x) > 1.0 for a in rows['rider/acceleration'].values())
    # What a subscriber got live is what was recorded, message for message.
    for msg in live[:50]:
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        assert msg.wrench.force.x == upper[ns].wrench.force.x


def test_state_faults_reach_the_controller_but_never_the_recording(tmp_path):
    from geometry_msgs.msg import PoseStamped

    from slide_sim.recording import bag
    path = tmp_path / 'noisy.mcap'
    with ros_context('--params-file', CONFIG) as ctx:
        sim = ZiplineSim(context=ctx, parameter_overrides=overrides({
            'sim.time_mode': 'max', 'sim.duration': 2.0, 'record.path': str(path),
            'faults.position_noise': 0.5, 'faults.seed': 7}))
        listener = client_node(ctx)
        seen = collect(listener, PoseStamped, '/trolley/pose')
        ex = executor_for(ctx, sim, listener)
        wait_subscribed(ex, sim, '/trolley/pose')
        assert sim.run(ex) == 0
        spin_until(ex, lambda: len(seen) == 201)
        sim.close()
    run = bag.RunFile(str(path))
    truth = [decode().pose.position.x for _, _, _, decode in bag.messages(run, {'trolley/pose'})]
    assert json.loads(run.metadata['slide_sim']['slide_sim.faults']) == {
        'faults.position_noise': 0.5, 'faults.seed': 7}
    errors = [m.pose.position.x - x for m, x in zip(seen, truth, strict=True)]
    assert 0.35 < float(np.std(errors)) < 0.65   # the controller saw 0.5 m of noise
    headless = run_core(Params({**load_params_file(CONFIG), 'sim.duration': 2.0}))
    assert truth[-1] == headless  # the recording is the truth, to the bit


def test_the_node_logs_a_warning_when_the_trolley_passes_a_support():
    proc = start('zipline_sim', '--ros-args', '--params-file', PAPER, '-p',
                 'sim.time_mode:=max', '-p', 'sim.duration:=30.0', '-p', 'record.enabled:=false')
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    log = out + err
    assert '[WARN]' in log and 'the trolley passed the lower support at t = 25.195 s' in log
    assert 'criteria FAIL: stays_on_line' in log


@pytest.mark.timeout(180)
@pytest.mark.parametrize('paused', [False, True])
def test_a_context_shut_down_from_outside_ends_the_loop(paused):
    # An application that embeds the node may shut its context down from another thread;
    # the loop reads a flag the context's shutdown sets (not ok() per step), running or
    # paused, and run() ends: it returns, or raises rclpy's ExternalShutdownException from
    # the executor's wait, as rclpy's own spin does (main() catches it); never an RCLError
    # from a publish in the step the shutdown fell in. Where the shutdown falls is a race,
    # so a running loop is shut down several times.
    import threading

    from rclpy.executors import ExternalShutdownException
    for _ in range(1 if paused else 5):
        with ros_context('--params-file', CONFIG) as ctx:
            sim = ZiplineSim(context=ctx, parameter_overrides=overrides({
                'sim.time_mode': 'max' if not paused else 'realtime', 'sim.duration': 0.0,
                'record.enabled': False}))
            if paused:
                sim.pause_callback(SetBool.Request(data=True), SetBool.Response())
            ex = executor_for(ctx, sim)
            result = {}

            def run(sim=sim, ex=ex, result=result):
                try:
                    result['code'] = sim.run(ex)
                except ExternalShutdownException:
                    result['code'] = 'external shutdown'
            thread = threading.Thread(target=run)
            thread.start()
            time.sleep(0.5)
            assert thread.is_alive()  # an endless run
            ctx.try_shutdown()
            thread.join(timeout=30.0)
            assert not thread.is_alive(), 'the loop went on after the context was shut down'
            assert 'code' in result  # else the thread died of an exception (pytest warns)
            assert (sim.simulation.t > 0.5) != paused
