"""Reliability: bad input, physics edge cases, integrator failure and untrusted files.

The fast, bounded subset that CI runs; ``bench/reliability.py`` runs the long and the
many-times versions (docs/RELIABILITY.md has the table).
"""

import math
import os
import random
import subprocess

from conftest import REPO, scenario
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rosutil import BIN, executor_for, overrides, ros_context, spin_until, start
from std_srvs.srv import SetBool, Trigger
from test_node import client_node

from slide_sim import analysis
from slide_sim.core.brake_input import BrakeInput
from slide_sim.core.params import SPECS, ParameterError, Params
from slide_sim.core.run import run
from slide_sim.core.simulator import IntegrationError, Simulator
from slide_sim.recording import bag
from slide_sim.ros.zipline_sim import ZiplineSim

CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')
NASTY = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([math.nan, math.inf, -math.inf, -0.0, 0.0, 1e308, -1e308, 5e-324,
                     -5e-324, 2.2250738585072014e-308, -1.0, 1e12]))


# --- brake command abuse -------------------------------------------------------------------
@settings(max_examples=300, deadline=None)
@given(st.lists(NASTY, min_size=1, max_size=40))
def test_brake_commands_of_any_value_never_make_the_state_non_finite(values):
    params = scenario('zipline')
    sim = Simulator(params)
    brake = BrakeInput()
    for value in values:
        brake.offer(value, sim.t)
        command = brake.effective(sim.t, params)
        assert math.isfinite(command) and command >= 0.0
        sim.step(0.01, command)
        assert all(math.isfinite(v) for v in sim.state.as_dict().values())
        assert 0.0 <= sim.brake_force <= params['brake.max_force']


# --- physics edge cases --------------------------------------------------------------------
EDGES = {
    'a0 1e-6 m from the upper support': {'initial.position': 1e-6},
    'a0 1e-6 m from the lower support': {'initial.position': 600.0 - 1e-6},
    'cable far longer than the chord': {'cable.length': 700.0},
    'cable much shorter than the chord': {'cable.length': 590.0},
    'level supports, h = 0': {'cable.height_difference': 0.0},
    'uphill, h < 0': {'cable.height_difference': -60.0},
    'EA very small': {'cable.axial_stiffness': 1e2},
    'EA very large': {'cable.axial_stiffness': 1e12},
    'pendulum started near pi': {'body.pendulum_length': 1.0, 'body.radius_of_gyration': 0.3,
                                 'trolley.mass': 5.0, 'initial.angle': math.pi - 1e-6},
    '0.1 kg body': {'body.mass': 0.1},
    '10 t body': {'body.mass': 1e4},
}


@pytest.mark.parametrize('name', EDGES)
def test_physics_edge_cases_run_finite_and_conserve_energy(name):
    sim = run(Params(EDGES[name]), 20.0, 100.0)
    s = sim.summary()
    assert s['sim_time_s'] == pytest.approx(20.0)
    assert all(math.isfinite(v) for v in sim.state.as_dict().values())
    assert s['energy_drift_rel'] < 1e-6  # no resistance: E is conserved, a sensible run
    assert s['max_tension_n'] > 0.0


@pytest.mark.parametrize('values, error', [
    ({'initial.position': 0.0}, ParameterError),
    ({'initial.position': 600.0}, ParameterError),
    ({'gravity': 0.0}, ParameterError),
    ({'cable.axial_stiffness': 0.0}, ParameterError),
])
def test_impossible_edges_are_refused_at_start(values, error):
    with pytest.raises(error):
        Simulator(Params(values))


def test_an_infeasible_step_fails_clearly_and_keeps_the_state():
    # A tiny regularisation under full brake makes the equations too stiff for the budget.
    sim = Simulator(Params({'resistance.smoothing_speed': 1e-6, 'integrator.max_steps': 1000}))
    before = sim.state.as_dict()
    with pytest.raises(IntegrationError, match='step limit'):
        sim.step(0.01, 3000.0)
    assert sim.state.as_dict() == before and sim.t == 0.0


# --- parameter abuse through the real SetParameters service ---------------------------------
NAMES = [s.name for s in SPECS if not s.name.startswith('record.')]
VALUES = st.one_of(NASTY, st.integers(-10**6, 10**6), st.booleans(),
                   st.text(max_size=8), st.floats(0.0, 1e4))


GOOD: dict = {}  # the parameters the live node started with


@pytest.fixture(scope='module')
def live_node():
    with ros_context('--params-file', CONFIG) as ctx:
        sim = ZiplineSim(context=ctx, parameter_overrides=overrides(
            {'record.enabled': False, 'sim.time_mode': 'max', 'sim.duration': 0.0}))
        helper = client_node(ctx)
        client = helper.create_client(SetParameters, '/zipline_sim/set_parameters')
        ex = executor_for(ctx, sim, helper)
        assert client.wait_for_service(timeout_sec=10.0)
        services = Services(helper, ex)
        assert services.call(helper.pause, SetBool.Request(data=True)).success
        GOOD.update({n: sim.simulation.params[n] for n in NAMES})
        yield sim, client, services, ex
        sim.destroy_node()
        helper.destroy_node()


class Services:
    """Call the node's services through a client, as ros2 service call does."""

    def __init__(self, helper, executor):
        self.helper, self.executor = helper, executor

    def call(self, client, request):
        assert client.wait_for_service(timeout_sec=10.0)
        future = client.call_async(request)
        spin_until(self.executor, future.done)
        return future.result()

    def step(self):
        return self.call(self.helper.step, Trigger.Request())

    def reset(self):
        return self.call(self.helper.reset, Trigger.Request())


@settings(max_examples=80, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(st.sampled_from(NAMES), VALUES), min_size=1, max_size=4))
def test_random_parameter_sets_are_accepted_finite_or_refused_with_a_reason(live_node, batch):
    sim, client, services, ex = live_node
    request = SetParameters.Request(
        parameters=[Parameter(name, value=value).to_parameter_msg() for name, value in batch])
    future = client.call_async(request)
    spin_until(ex, future.done)
    for result in future.result().results:
        assert result.successful or result.reason  # refused: always with a reason
    reset = services.reset()  # apply the non-live ones too
    assert reset.success or 'reset refused' in reset.message
    run = sim.simulation
    for _ in range(5):
        t0, k0 = run.t, run.k
        stepped = services.step()
        if stepped.success:
            # A step that succeeds advances by exactly one tick and leaves a finite state.
            assert run.k == k0 + 1 and run.t > t0
            assert all(math.isfinite(v) for v in run.state.as_dict().values())
        else:
            # One that fails says why, keeps the state and time, and stops the run cleanly.
            assert run.stop_reason == 'failed' and run.failure
            assert run.k == k0 and run.t == t0
            break
    if run.stop_reason == 'failed':
        # Recoverable without a restart: back to the parameters the node started with, a
        # reset must succeed and the run step again.
        sim.set_parameters([Parameter(n, value=v) for n, v in GOOD.items()])
        assert services.reset().success
        assert run.stop_reason is None and services.step().success


# --- integrator failure ------------------------------------------------------------------
def test_integrator_failure_in_duration_mode_exits_non_zero_and_finishes_the_file(tmp_path):
    path = tmp_path / 'failed.mcap'
    proc = start('zipline_sim', '--ros-args', '--params-file', CONFIG,
                 '-p', 'sim.time_mode:=max', '-p', 'sim.duration:=5.0',
                 '-p', 'resistance.smoothing_speed:=1e-6', '-p', 'integrator.max_steps:=1000',
                 '-p', 'brake.command_timeout:=0.01',
                 '-p', 'brake.on_timeout:=full', '-p', f'record.path:={path}')
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 1
    assert '[ERROR]' in out + err and 'integration failed' in out + err
    run_file = bag.RunFile(str(path))
    errors = [decode() for topic, _, _, decode in bag.messages(run_file, {'/diagnostics'})]
    assert run_file.complete  # the recording was finalized
    assert any(s.level in (2, b'\x02') for a in errors for s in a.status)  # ERROR


def test_integrator_failure_without_duration_pauses_and_reset_recovers():
    with ros_context('--params-file', CONFIG) as ctx:
        sim = ZiplineSim(context=ctx, parameter_overrides=overrides({
            'record.enabled': False, 'sim.duration': 0.0, 'resistance.smoothing_speed': 1e-6,
            'integrator.max_steps': 1000, 'brake.command_timeout': 0.01,
            'brake.on_timeout': 'full'}))
        helper = client_node(ctx)
        services = Services(helper, executor_for(ctx, sim, helper))
        assert services.call(helper.pause, SetBool.Request(data=True)).success
        for _ in range(300):  # the full brake stops the rider; at rest the step is too stiff
            if not services.step().success:
                break
        run = sim.simulation
        assert run.stop_reason == 'failed' and 'step limit' in run.failure
        assert not sim.done and sim.exit_code == 0  # without a duration it waits for a reset
        sim.set_parameters([Parameter('resistance.smoothing_speed', value=0.05)])
        assert services.reset().success and run.stop_reason is None
        for _ in range(3):
            assert services.step().success
        assert run.t == pytest.approx(0.03)
        sim.destroy_node()
        helper.destroy_node()


# --- untrusted files ------------------------------------------------------------------------
@pytest.fixture(scope='module')
def small_recording(tmp_path_factory):
    path = tmp_path_factory.mktemp('fuzz') / 'small.mcap'
    out = subprocess.run([os.path.join(BIN, 'slide_sim'), 'simulate', CONFIG, '--duration', '1',
                          '--out', str(path), '--set', 'record.flush_interval=0.2',
                          '--set', 'record.compression=none'],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return path.read_bytes()


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_mutated_and_truncated_files_load_or_fail_clearly(small_recording, tmp_path_factory,
                                                          data):
    blob = bytearray(small_recording)
    cut = data.draw(st.integers(0, len(blob)))
    blob = blob[:cut]
    for _ in range(data.draw(st.integers(0, 8))):
        if blob:
            i = data.draw(st.integers(0, len(blob) - 1))
            blob[i] = data.draw(st.integers(0, 255))
    path = tmp_path_factory.mktemp('m') / 'mutant.mcap'
    path.write_bytes(bytes(blob))
    try:
        result = analysis.load(str(path))
    except bag.BagError:
        return  # a clear error
    assert result.summary['samples'] >= 2
    assert result.complete or result.problem  # a partial result says so


def test_the_tools_never_show_a_traceback_on_mutants(small_recording, tmp_path):
    rng = random.Random(7)
    for k in range(6):
        blob = bytearray(small_recording[: rng.randrange(8, len(small_recording))])
        for _ in range(rng.randrange(0, 20)):
            blob[rng.randrange(len(blob))] = rng.randrange(256)
        path = tmp_path / f'mutant{k}.mcap'
        path.write_bytes(bytes(blob))
        for command in ([os.path.join(BIN, 'slide_sim'), 'report', str(path)],
                        [os.path.join(BIN, 'zipline_replay'), str(path), '--rate', '100']):
            out = subprocess.run(command, capture_output=True, text=True, timeout=120)
            assert out.returncode in (0, 2), (command, out.stderr)
            assert 'Traceback' not in out.stdout + out.stderr, out.stderr
