"""A ride's figures do not depend on how it is cut into integrator calls.

The read-outs fold the continuous ride from the integrator's dense output (test
test_tick_independence.py covers every figure in three cuts), and instants (the arrival, a
device's engagement) are located, so the open-loop ride a campaign runs in one call per
stretch and the same ride stepped tick by tick, at any tick rate, agree to the integrator's
accuracy.  References: the same ride cut differently, the integrated dissipated work (a
state of the ODE).
"""

import pytest
from test_devices import ARRESTOR, launch, straight_line
from test_tick_independence import SHIPPED, differences, figures, line

from slide_sim.core.run import Run


def test_every_shipped_scenario_is_covered():
    assert len(SHIPPED) >= 12 and 'zipline' in SHIPPED and 'real_12mm_rope' in SHIPPED


@pytest.mark.parametrize('name', ['zipline', 'real_12mm_rope_150kg', 'paper_short_mass'])
def test_a_tick_rate_that_puts_samples_inside_ticks_changes_no_figure(name):
    # 7 Hz ticks: tick ends that fall anywhere in the integrator's steps.
    base = line(name).replace({'sim.duration': 63.0})  # a whole number of 7 Hz ticks
    at_7 = Run(base.replace({'sim.rate': 7.0}))
    at_7.run_to_end(ticks=True)
    at_100 = Run(base)
    at_100.run_to_end(ticks=True)
    assert differences(figures(at_7.summary()), figures(at_100.summary())) == []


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
