"""The zipline_sim node over real rclpy and DDS: parameters, time modes, brake, services."""

import math
import os
import threading
import time

from conftest import REPO, scenario
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, TwistStamped
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from rosutil import (
    executor_for,
    overrides,
    ros_context,
    spin_until,
    start,
    start_python,
    wait_subscribed,
)
from std_msgs.msg import Float64
from std_srvs.srv import SetBool, Trigger

from slide_sim import summary_text
from slide_sim.core import figures
from slide_sim.core.params_file import load_params_file
from slide_sim.core.run import run
from slide_sim.core.scenarios import resolve
from slide_sim.core.units import SIM_EPOCH_NS
from slide_sim.ros.brake_controller import BrakeController
from slide_sim.ros.serve import EXECUTORS, make_executor
from slide_sim.ros.zipline_sim import ZiplineSim

CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')
DEEP = QoSProfile(depth=100_000, reliability=ReliabilityPolicy.RELIABLE)


def collect(node, msg_type, topic):
    """Subscribe ``node`` to ``topic`` and return the list the messages land in."""
    box = []
    node.create_subscription(msg_type, topic, box.append, DEEP)
    return box


def seconds(stamp) -> float:
    return (stamp.sec * 1_000_000_000 + stamp.nanosec - SIM_EPOCH_NS) * 1e-9


def test_params_file_loads_and_a_bad_set_is_refused_with_its_reason():
    with ros_context('--params-file', CONFIG) as ctx:
        sim = ZiplineSim(context=ctx)
        helper = client_node(ctx)
        ex = executor_for(ctx, sim, helper)
        assert sim.get_parameter('body.mass').value == 80.0
        assert sim.get_parameter('resistance.drag_area').value == 0.5
        client = AsyncParameterClient(helper, 'zipline_sim')
        assert client.wait_for_services(timeout_sec=10.0)

        def set_params(**values):
            future = client.set_parameters(
                [Parameter(k.replace('__', '.'), value=v) for k, v in values.items()])
            spin_until(ex, future.done)
            return future.result().results[0]

        bad = set_params(body__mass=-1.0)
        assert not bad.successful and 'body.mass' in bad.reason
        bad = set_params(initial__position=700.0)
        assert not bad.successful and 'strictly between the supports' in bad.reason
        bad = set_params(sim__time_mode='warp')
        assert not bad.successful and 'lockstep' in bad.reason
        bad = set_params(body__mass='heavy')  # wrong type: rclpy refuses it
        assert not bad.successful
        assert sim.get_parameter('body.mass').value == 80.0
        assert sim.get_parameter('sim.time_mode').value == 'accelerated'

        physics = sim.simulation.sim  # the parameters the integrator uses now
        good = set_params(resistance__viscous=7.5)  # live
        assert good.successful
        assert physics.params['resistance.viscous'] == 7.5
        good = set_params(body__mass=95.0)          # applies on reset
        assert good.successful and physics.params['body.mass'] == 80.0
        future = helper.reset.call_async(Trigger.Request())
        spin_until(ex, future.done)
        assert future.result().success
        assert physics.params['body.mass'] == 95.0
        sim.destroy_node()
        helper.destroy_node()


def client_node(ctx):
    """Make a plain node with clients for the sim's services."""
    node = Node('test_client', context=ctx)
    node.reset = node.create_client(Trigger, '/zipline_sim/reset')
    node.pause = node.create_client(SetBool, '/zipline_sim/pause')
    node.step = node.create_client(Trigger, '/zipline_sim/step')
    return node


def test_max_mode_exits_by_itself_with_status_0():
    proc = start('zipline_sim', '--ros-args', '--params-file', CONFIG,
                 '-p', 'sim.time_mode:=max', '-p', 'sim.duration:=5.0')
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert 'summary: t = 5.000 s' in out + err


def test_max_mode_publishes_the_headless_trajectory():
    with ros_context('--params-file', CONFIG) as ctx:
        sim = ZiplineSim(context=ctx, parameter_overrides=overrides(
            {'sim.time_mode': 'max', 'sim.duration': 5.0}))
        listener = client_node(ctx)
        poses = collect(listener, PoseStamped, '/trolley/pose')
        ex = executor_for(ctx, sim, listener)
        wait_subscribed(ex, sim, '/trolley/pose')
        assert sim.run(ex) == 0
        spin_until(ex, lambda: len(poses) == 501)
        rows = []
        run(scenario('zipline'), 5.0, 100.0, on_sample=lambda s: rows.append(
            (s.t, s.state.a, s.state.f)))
        got = np.array([(seconds(m.header.stamp), m.pose.position.x, -m.pose.position.z)
                        for m in poses])
        ref = np.array(rows)
        assert np.array_equal(got[:, 1:], ref[:, 1:])  # bit for bit: the same stepping
        assert np.max(np.abs(got[:, 0] - ref[:, 0])) < 1e-9
        sim.destroy_node()
        listener.destroy_node()


class LockstepBrake:
    """In-process lockstep controller: answers each stamp's twist with a scripted command.

    Each stamp once: the simulator sends a state again when a reader matched late or no
    answer came (slide_sim.ros.lockstep), and a copy must not be answered twice.
    """

    def __init__(self, node, script):
        self.step = 0
        self.script = script
        self.copies = 0
        self._last = None
        self.pub = node.create_publisher(Float64, '/brake/command', DEEP)
        node.create_subscription(TwistStamped, '/trolley/twist', self.twist_callback, DEEP)

    def twist_callback(self, msg):
        stamp = (msg.header.stamp.sec, msg.header.stamp.nanosec)
        if stamp == self._last:
            self.copies += 1
            return
        self._last = stamp
        for value in self.script(self.step):
            self.pub.publish(Float64(data=value))
        self.step += 1


def test_brake_command_is_clamped_lagged_and_invalid_values_are_refused():
    tau, max_force, dt = 0.1, 2000.0, 0.01

    def script(k):
        if k < 20:
            return [600.0]
        if k < 30:
            return [math.nan, -5.0, math.inf, 600.0]  # refused, refused, refused, taken
        if k < 40:
            return [1e12]                              # clamped to brake.max_force
        return [0.0]

    with ros_context('--params-file', CONFIG) as ctx:
        sim = ZiplineSim(context=ctx, parameter_overrides=overrides({
            'sim.time_mode': 'lockstep', 'sim.duration': 0.6, 'sim.lockstep_timeout': 5.0,
            'brake.time_constant': tau, 'brake.max_force': max_force,
            'body.pendulum_length': 0.0}))
        ctl = client_node(ctx)
        brake = LockstepBrake(ctl, script)
        forces = collect(ctl, Float64, '/brake/force')
        ex = executor_for(ctx, sim, ctl)
        assert sim.run(ex) == 0
        spin_until(ex, lambda: len(forces) >= 61)
        applied = [m.data for m in forces[-61:]]
        expected = [0.0]
        for k in range(60):
            command = min(script(k)[-1], max_force)
            expected.append(command + (expected[-1] - command) * math.exp(-dt / tau))
        assert np.allclose(applied, expected, rtol=1e-12, atol=1e-9)
        assert sim.simulation.brake.rejected == 30
        assert brake.step >= 60
        # And it slows the trolley (a sliding mass here): compare with 0.6 s unbraked.
        free = run(scenario('zipline', body__pendulum_length=0.0), 0.6, 100.0)
        assert sim.simulation.state.u < free.state.u - 0.05
        sim.destroy_node()
        ctl.destroy_node()


def _lockstep_run(steps):
    controller = start_python(os.path.join(REPO, 'test', 'scripted_controller.py'),
                       str(steps + 1))
    sim = start('zipline_sim', '--ros-args', '--params-file', CONFIG,
                '-p', 'sim.time_mode:=lockstep', '-p', f'sim.duration:={steps / 100.0}',
                '-p', 'sim.lockstep_timeout:=10.0', '-p', 'body.pendulum_length:=0.0')
    try:
        sim_out, sim_err = sim.communicate(timeout=120)
        ctl_out, ctl_err = controller.communicate(timeout=60)
    finally:
        for p in (sim, controller):
            if p.poll() is None:
                p.kill()
    assert sim.returncode == 0, sim_err
    assert 'lockstep: no brake/command' not in sim_out + sim_err
    rows = [tuple(float.fromhex(v) for v in line.split()) for line in ctl_out.splitlines()]
    return rows


def test_lockstep_with_a_controller_process_is_deterministic_to_the_bit():
    first = _lockstep_run(200)
    second = _lockstep_run(200)
    assert len(first) == 201
    assert first == second
    # The controller braked, so the trajectory depends on its answers.
    free = run(scenario('zipline', body__pendulum_length=0.0), 2.0, 100.0)
    assert first[-1][1] < free.state.u - 0.1


def test_lockstep_without_a_controller_steps_on_timeout_and_counts_them():
    with ros_context('--params-file', CONFIG) as ctx:
        sim = ZiplineSim(context=ctx, parameter_overrides=overrides({
            'sim.time_mode': 'lockstep', 'sim.duration': 0.1, 'sim.lockstep_timeout': 0.02,
            'record.enabled': False}))
        listener = client_node(ctx)
        statuses = collect(listener, DiagnosticArray, '/diagnostics')
        ex = executor_for(ctx, sim, listener)
        wait_subscribed(ex, sim, '/diagnostics')
        assert sim.run(ex) == 0
        assert sim.lockstep.timeouts == 10
        assert sim.simulation.t == pytest.approx(0.1)
        # Counted where a user looks: the summary line and the final /diagnostics status
        # (the warning itself is throttled: ten timeouts print one line).
        assert '; lockstep timeouts: 10;' in summary_text.line(sim.summary())
        spin_until(ex, lambda: statuses and statuses[-1].status[0].message.startswith(
            'run ended'))
        final = {kv.key: kv.value for kv in statuses[-1].status[0].values}
        assert final['lockstep_timeouts'] == '10' and final['stop_reason'] == 'duration'
        assert statuses[-1].status[0].level == DiagnosticStatus.WARN
        sim.destroy_node()
        listener.destroy_node()


def test_the_node_log_and_the_cli_table_come_from_one_table_of_figures():
    proc = start('zipline_sim', '--ros-args', '--params-file', CONFIG,
                 '-p', 'sim.time_mode:=max', '-p', 'sim.duration:=2.0',
                 '-p', 'record.enabled:=false')
    node_out, node_err = proc.communicate(timeout=120)
    cli = start('slide_sim', 'simulate', CONFIG, '--duration', '2.0')
    cli_out, _ = cli.communicate(timeout=120)
    assert proc.returncode == 0 and cli.returncode == 0
    line = next(t for t in (node_out + node_err).splitlines() if 'summary: t = ' in t)
    for f in figures.FIGURES:
        if f.when:
            continue  # a 3D run's and a line with obstacles' only (test_lateral.py)
        if 'line' in f.shown:
            assert f'; {f.label}: ' in line, (f.label, line)
        if 'table' in f.shown and f.key != 'lockstep_timeouts':  # the node's only
            assert f'  {f.label:<34} ' in cli_out, (f.label, cli_out)
    # The same figure, formatted by the same row, in both (2 s of the same ride).
    label = figures.BY_KEY['max_speed_kmh'].label
    speed = next(t for t in cli_out.splitlines() if f'  {label} ' in t).split()[-2]
    assert f'; {label}: {speed} km/h;' in line


def test_realtime_tracks_wall_time_and_clock_drives_use_sim_time_nodes():
    with ros_context('--params-file', CONFIG) as ctx:
        sim = ZiplineSim(context=ctx, parameter_overrides=overrides({
            'sim.time_mode': 'realtime', 'sim.duration': 10.0}))
        follower = Node('follower', context=ctx,
                        parameter_overrides=[Parameter('use_sim_time', value=True)])
        clocks = collect(follower, Clock, '/clock')
        seen = []
        follower.create_timer(0.5, lambda: seen.append(follower.get_clock().now().nanoseconds))
        ex = executor_for(ctx, sim, follower)
        wait_subscribed(ex, sim, '/clock')
        start_wall = time.perf_counter()
        assert sim.run(ex) == 0
        wall = time.perf_counter() - start_wall
        # Behaviour, not machine speed (the drift figure is bench/node.py realtime): every one
        # of the 1000 steps was paced against a deadline, and the run took at least its
        # simulated time (a realtime run never runs ahead of the wall clock).
        assert sim.simulation.k == 1000 and len(sim.lateness) == 1000
        assert wall >= 10.0 - 0.01
        print(f'realtime 10 s took {wall:.3f} s of wall time')
        final = SIM_EPOCH_NS + 10_000_000_000
        spin_until(ex, lambda: clocks[-1].clock.sec * 1_000_000_000 + clocks[-1].clock.nanosec
                   == final)
        stamps = [c.clock.sec * 1_000_000_000 + c.clock.nanosec for c in clocks]
        assert len(stamps) > 900
        assert all(b > a for a, b in zip(stamps, stamps[1:], strict=False))
        # The use_sim_time node's timer fired on simulated time, and its clock read it.
        assert len(seen) >= 15
        assert all(SIM_EPOCH_NS <= ns <= stamps[-1] for ns in seen)
        p50, p99 = sim.lateness_percentiles()
        print(f'realtime step lateness: p50 {p50 * 1e3:.3f} ms, p99 {p99 * 1e3:.3f} ms')
        sim.destroy_node()
        follower.destroy_node()


@pytest.mark.parametrize('kind', EXECUTORS)
def test_a_realtime_run_behind_schedule_still_takes_each_command(kind):
    """At 10 kHz no machine keeps up with a controller in the loop: every step is late.

    A late step first takes what is ready (the controller's answer to the last state), so
    the controller stays in the loop while the run is behind; before, such a run took 97
    commands in 20 000 steps here, and only while it re-anchored.
    """
    with ros_context() as ctx:
        sim = ZiplineSim(context=ctx, parameter_overrides=overrides({
            **load_params_file(resolve('paper_long_mass')), 'sim.time_mode': 'realtime',
            'sim.rate': 10000.0, 'sim.duration': 0.5, 'record.enabled': False}))
        ctl = BrakeController(context=ctx, parameter_overrides=[
            Parameter('use_sim_time', value=True), Parameter('zone.start', value=0.0)])
        taken = []
        offer = sim.simulation.offer_command

        def counted(force):
            taken.append(sim.simulation.k)
            return offer(force)
        sim.simulation.offer_command = counted
        ex = make_executor(ctx, kind)
        ex.add_node(sim)
        ex.add_node(ctl)
        assert sim.run(ex) == 0
        steps = sim.simulation.k
        assert steps == 5000 and sum(1 for v in sim.lateness if v > 0.0) > 0.9 * steps
        # The answer to (nearly) every state was taken, before the step after it.
        assert len(set(taken)) >= 0.9 * steps, (len(set(taken)), steps)
        ex.shutdown()
        ctl.destroy_node()
        sim.destroy_node()


def test_reset_pause_and_step_services():
    with ros_context('--params-file', CONFIG) as sim_ctx, ros_context() as client_ctx:
        sim = ZiplineSim(context=sim_ctx, parameter_overrides=overrides({
            'sim.time_mode': 'accelerated', 'sim.time_scale': 5.0, 'sim.duration': 0.0}))
        client = client_node(client_ctx)
        clocks = collect(client, Clock, '/clock')
        cex = executor_for(client_ctx, client)
        results = {}

        def call(service, request):
            assert service.wait_for_service(timeout_sec=10.0)
            future = service.call_async(request)
            spin_until(cex, future.done)
            return future.result()

        def drained_clock():
            for _ in range(30):
                cex.spin_once(timeout_sec=0.01)
            c = clocks[-1].clock
            return c.sec * 1_000_000_000 + c.nanosec

        def script():
            try:
                spin_until(cex, lambda: len(clocks) > 20)
                results['step_refused'] = call(client.step, Trigger.Request()).success
                results['paused'] = call(client.pause, SetBool.Request(data=True)).success
                time.sleep(0.1)
                t1 = drained_clock()
                time.sleep(0.3)
                t2 = drained_clock()
                results['still'] = t2 - t1
                results['stepped'] = call(client.step, Trigger.Request()).success
                results['step_size'] = drained_clock() - t2
                results['resumed'] = call(client.pause, SetBool.Request(data=False)).success
                time.sleep(0.3)
                results['advanced'] = drained_clock() - t2
                n = len(clocks)
                results['reset'] = call(client.reset, Trigger.Request()).success

                def restarted():
                    return [c.clock.sec * 1_000_000_000 + c.clock.nanosec for c in clocks[n:]
                            if c.clock.sec * 1_000_000_000 + c.clock.nanosec < t2]
                spin_until(cex, restarted, timeout=5.0)
                results['after_reset'] = min(restarted())
            finally:
                sim.request_stop()

        worker = threading.Thread(target=script)
        worker.start()
        ex = executor_for(sim_ctx, sim)
        sim.run(ex)
        worker.join(timeout=30)
        assert results['step_refused'] is False   # step only while paused
        assert results['paused']
        assert results['still'] == 0              # no time passes while paused
        assert results['stepped'] and results['step_size'] == 10_000_000  # one 1/rate step
        assert results['resumed'] and results['advanced'] > 100_000_000
        # Time restarts at 0 (stamped SIM_EPOCH_NS) and runs on from there.
        assert results['reset'] and results['after_reset'] < SIM_EPOCH_NS + 300_000_000
        sim.destroy_node()
        client.destroy_node()


def test_bad_startup_parameter_exits_2_with_the_reason():
    proc = start('zipline_sim', '--ros-args', '--params-file', CONFIG,
                 '-p', 'initial.position:=900.0')
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert 'initial.position' in out + err and 'Traceback' not in out + err
    proc = start('zipline_sim', '--ros-args', '-p', 'body.mass:=80')  # int for a double
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and 'body.mass' in out + err
    assert 'Traceback' not in out + err
