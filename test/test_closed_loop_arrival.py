"""The public harness ``slide_sim.testing.closed_loop`` run with ``until='arrival'``.

Checked against the physics core run headless (the same equations without ROS): with a
controller that never brakes, the lockstep loop must stop at the same step, at the same
simulated time and speed, as ``core.run.run(..., stop_on_arrival=True)``: one run loop serves both.
"""

from conftest import scenario
import numpy as np
import pytest
from rclpy.parameter import Parameter

from slide_sim.core.run import run
from slide_sim.ros.brake_controller import BrakeController
from slide_sim.testing import closed_loop

# The paper's 600 m line (L = 603.2 m, g = 10) with an 80 kg rider on a 5 kg trolley, no
# resistance and a 3 kN brake: free, it reaches the lower support in about 26 s.
PARAMS = scenario('paper_long_mass', body__mass=80.0, trolley__mass=5.0,
                  brake__max_force=3000.0, brake__time_constant=0.1)
SPAN = PARAMS['cable.span']
RATE = PARAMS['sim.rate']


def _controller(context, **values):
    values = {'use_sim_time': True, 'rider.mass': 85.0, 'gravity': PARAMS['gravity'], **values}
    return BrakeController(context=context, parameter_overrides=[
        Parameter(k, value=v) for k, v in values.items()])


def test_until_arrival_ends_with_the_step_in_which_the_core_arrives():
    # Stops at the exact arrival; stepped tick by tick, as the node steps.
    core = run(PARAMS, 120.0, RATE, stop_on_arrival=True, ticks=True)
    assert core.arrived and 10.0 < core.t < 120.0
    with closed_loop(dict(PARAMS)) as loop:
        # The example controller told never to brake: it answers every lockstep step with
        # 0 N, so the loop takes the core's steps with the core's (zero) command.
        idle = _controller(loop.context, **{'brake.max_force': 0.0})
        result = loop.run(idle, until='arrival', time_limit=120.0)
        idle.destroy_node()
    # One run loop serves the node and the headless core: the last step ends at the arrival
    # instant the integrator located, in both, to the bit.
    assert result.t[-1] == pytest.approx(core.t, abs=1e-9)  # stamps are whole ns
    assert result.x[-1] == core.state.a and result.x[-2] < SPAN
    assert np.all(result.brake_force == 0.0)
    # The arrival the analysis interpolates between the last two recorded states matches
    # the core's exact one to a small fraction of a tick.
    summary, expected = result.summary, core.summary()
    assert summary['arrival_time_s'] == pytest.approx(expected['arrival_time_s'],
                                                      abs=0.01 / RATE)
    assert summary['arrival_speed_kmh'] == pytest.approx(expected['arrival_speed_kmh'],
                                                         rel=1e-3)
    assert summary['arrival_speed_kmh'] > 50.0  # a free ride arrives fast


def test_until_arrival_runs_to_the_limit_when_the_rider_never_arrives():
    # The example controller brakes to 2 m/s by zone.stop = 560 m; the cable sags below the
    # lower support, so the rider settles in the trough short of it and never arrives.
    with closed_loop(dict(PARAMS)) as loop:
        ctl = _controller(loop.context)
        result = loop.run(ctl, until='arrival', time_limit=70.0)
        ctl.destroy_node()
    assert result.summary['arrival_time_s'] is None
    assert result.t[-1] == pytest.approx(70.0, abs=1e-9)
    assert np.max(result.x) < SPAN and np.max(result.brake_force) > 0.0
