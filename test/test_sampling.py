"""A ride's figures do not depend on how it is cut into integrator calls.

The read-outs fold the continuous ride from the integrator's dense output (test
test_tick_independence.py covers every figure in three cuts), and instants (the arrival, a
device's engagement) are located, so the open-loop ride a campaign runs in one call per
stretch and the same ride stepped tick by tick, at any tick rate, agree to the integrator's
accuracy.  References: the same ride cut differently, the integrated dissipated work (a
state of the ODE).
"""

import glob
import math
import os

import pytest
from test_devices import ARRESTOR, launch, straight_line

from slide_sim.core.criteria import flatten
from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file
from slide_sim.core.run import Run

HERE = os.path.dirname(os.path.abspath(__file__))
SHIPPED = sorted(os.path.splitext(os.path.basename(p))[0]
                 for p in glob.glob(os.path.join(HERE, '..', 'config', '*.yaml')))
# The integrator's own counts and its error measure differ with the cut by their nature.
NOT_FIGURES = {'integrator_steps', 'rejected_steps', 'energy_drift_rel', 'steps',
               'criteria.energy_balance.value', 'wall_time_s'}
# The paper's pendulum rides on to 60 s past the arrival, looping around the support: a
# motion so sensitive that the integrator's own error parts two cuts by 1e-4 within the
# minute (the final speed of paper_short_pendulum: 40.43 km/h in ticks, 45.66 in one call at
# rtol 1e-8; 40.4284 and 40.4287 at 1e-12).  They are compared up to the arrival.
TO_ARRIVAL = {'paper_long_pendulum', 'paper_short_pendulum'}


def shipped(name: str) -> Params:
    params = Params(load_params_file(os.path.join(HERE, '..', 'config', name + '.yaml')))
    if name in TO_ARRIVAL:
        params = params.replace({'sim.stop_on_arrival': True})
    return params


def figures(summary: dict) -> dict:
    return {k: v for k, v in flatten(summary).items() if k not in NOT_FIGURES}


def differences(a: dict, b: dict, rel: float) -> list:
    assert a.keys() == b.keys()
    out = []
    for key, x in a.items():
        y = b[key]
        if isinstance(x, float) and isinstance(y, float):
            if math.isnan(x) and math.isnan(y):
                continue
            if not abs(x - y) <= rel * max(abs(x), abs(y), 1e-9):
                out.append((key, x, y))
        elif x != y:
            out.append((key, x, y))
    return out


def test_every_shipped_scenario_is_covered():
    assert len(SHIPPED) >= 12 and 'zipline' in SHIPPED and 'real_12mm_rope' in SHIPPED


@pytest.mark.parametrize('name', SHIPPED)
def test_one_call_and_ticks_give_the_same_figures(name):
    params = shipped(name)
    one = Run(params)
    one.run_to_end()
    stepped = Run(params)
    stepped.run_to_end(ticks=True)
    # The open-loop ride took long steps, the stepped one at most a tick each ...
    assert one.k == stepped.k
    assert one.summary()['integrator_steps'] < stepped.summary()['integrator_steps'] / 4
    # ... and every figure agrees within 1e-6 (most within 1e-8).
    a, b = figures(one.summary()), figures(stepped.summary())
    assert len(a) > 60
    assert differences(a, b, 1e-6) == [], name
    assert one.summary()['energy_drift_rel'] < 1e-6
    assert stepped.summary()['energy_drift_rel'] < 1e-6


@pytest.mark.parametrize('name', ['zipline', 'real_12mm_rope_150kg', 'paper_short_mass'])
def test_a_tick_rate_that_puts_samples_inside_ticks_changes_no_figure(name):
    # 7 Hz ticks: tick ends that fall anywhere in the integrator's steps.
    base = shipped(name).replace({'sim.duration': 63.0})  # a whole number of 7 Hz ticks
    at_7 = Run(base.replace({'sim.rate': 7.0}))
    at_7.run_to_end(ticks=True)
    at_100 = Run(base)
    at_100.run_to_end(ticks=True)
    assert differences(figures(at_7.summary()), figures(at_100.summary()), 1e-6) == []


def test_device_work_is_the_integral_of_its_power():
    # Only the damped arrestor dissipates: its work (Gauss-Legendre over the steps, which are
    # cut where it engages) is the integrated state W, in ticks and in one call.  (The
    # trapezoid over 10 ms samples read 1.8 % low: the damper's power jumps as it engages.)
    p = straight_line(**{**ARRESTOR, 'arrestor.stiffness': 400.0, 'arrestor.damping': 150.0,
                         'arrestor.preload': 100.0})
    for one_call in (True, False):
        sim = launch(p, 8.0)
        if one_call:
            sim.step(10.0)
        else:
            while sim.t < 10.0 - 1e-12:
                sim.step(0.01)
        work = sim.dissipated_work()
        assert work > 0.3 * 0.5 * 85.0 * 64.0
        assert sim.summary()['devices']['arrestor']['work_j'] == pytest.approx(work, rel=1e-7)
