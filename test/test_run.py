"""The core's one run loop, without DDS: stop rules, parameters, stale commands, replay, pacing.

Every entry point (the node in each time mode, ``slide_sim simulate``, ``--from-recording``,
the closed-loop harness) drives :class:`slide_sim.core.run.Run`, so these rules are tested
once, here; the node tests check the wiring.
"""

import math

from conftest import scenario
import pytest

from slide_sim.core.pacing import Pacer
from slide_sim.core.params import ParameterError
from slide_sim.core.run import ARRIVAL, DURATION, POSITION, Event, Run
from slide_sim.core.units import stamp_ns


def fast_line(**overrides):
    """Return the paper's sliding mass: it arrives at about 25.2 s at 127 km/h."""
    return scenario('paper_long_mass', **overrides)


def test_duration_ends_after_exactly_its_steps():
    run = Run(fast_line(sim__duration=0.25, sim__rate=100.0)).run_to_end()
    assert (run.k, run.stop_reason) == (25, DURATION)
    assert run.t == 0.25  # tick boundaries are k / rate, exactly


def test_stop_on_arrival_ends_at_the_arrival_instant_itself():
    run = Run(fast_line(sim__duration=60.0, sim__stop_on_arrival=True)).run_to_end()
    s = run.summary()
    assert run.stop_reason == ARRIVAL
    # The last step ends where the integrator located a = span, not at a tick boundary.
    assert run.t == s['arrival_time_s']
    assert run.state.a == pytest.approx(600.0, abs=1e-9)
    assert 0.0 < run.t - (run.k - 1) * run.dt < run.dt


def test_stop_at_position_ends_after_the_step_that_passes_it():
    run = Run(fast_line(sim__duration=60.0, sim__stop_at_position=300.0)).run_to_end()
    assert run.stop_reason == POSITION
    assert run.state.a >= 300.0
    before = Run(fast_line(sim__duration=(run.k - 1) / 100.0)).run_to_end()
    assert before.state.a < 300.0  # one step earlier it had not passed


def test_a_run_without_any_stop_rule_is_refused_for_run_to_end():
    with pytest.raises(ValueError, match='never ends'):
        Run(fast_line(sim__duration=0.0)).run_to_end()


def test_live_parameters_apply_now_and_the_rest_on_reset():
    run = Run(fast_line(sim__duration=1.0))
    deferred = run.set_parameters({'resistance.viscous': 5.0, 'body.mass': 90.0})
    assert deferred == ['body.mass']
    assert run.sim.params['resistance.viscous'] == 5.0      # in force in the physics now
    assert run.params['body.mass'] == 150.0 and run.pending['body.mass'] == 90.0
    # An unchanged value is not a pending change (ros2 param load of an unchanged dump).
    assert run.set_parameters({'body.mass': 90.0, 'cable.span': 600.0}) == []
    run.step()
    run.reset()
    assert run.params['body.mass'] == 90.0 and run.k == 0 and run.t == 0.0
    with pytest.raises(ParameterError, match='body.mass'):
        run.set_parameters({'body.mass': -1.0})
    assert run.pending['body.mass'] == 90.0  # a refused change leaves everything


def test_a_live_brake_limit_and_lag_clamp_the_next_tick():
    # The simulator reads them once per change, not every tick: a change must reach the tick.
    run = Run(fast_line(sim__duration=1.0, brake__time_constant=0.0, brake__max_force=3000.0))
    run.offer_command(2500.0)
    run.step()
    assert run.sim.brake_force == pytest.approx(2500.0)
    run.set_parameters({'brake.max_force': 1000.0})
    run.step()
    assert run.sim.brake_force == pytest.approx(1000.0)       # clamped from this tick on
    run.set_parameters({'brake.max_force': 3000.0, 'brake.time_constant': 10.0})
    run.step()                                                 # lags 10 s toward 2500 N
    assert 1000.0 < run.sim.brake_force < 1100.0


def test_a_longer_duration_set_live_lets_a_finished_run_go_on():
    run = Run(fast_line(sim__duration=0.05)).run_to_end()
    assert run.done
    run.set_parameters({'sim.duration': 0.1})
    assert not run.done
    run.run_to_end()
    assert run.k == 10


@pytest.mark.parametrize('policy, expected', [('hold', 700.0), ('release', 0.0),
                                              ('full', 3000.0)])
def test_a_stale_command_becomes_what_brake_on_timeout_says(policy, expected):
    run = Run(fast_line(sim__duration=1.0, brake__max_force=3000.0,
                        brake__command_timeout=0.1, brake__on_timeout=policy))
    assert run.offer_command(700.0)
    for _ in range(10):                   # 0.1 s: not yet stale
        assert run.command() == 700.0
        run.step()
    run.step()                            # 0.11 s since the command: stale now
    assert run.command() == expected
    run.step()
    # The applied force follows (no lag in this scenario, clamp at brake.max_force).
    assert run.state.brake_force == expected
    assert run.offer_command(50.0) and run.command() == 50.0  # a fresh one wins again


def test_invalid_commands_are_refused_and_counted_and_never_reach_the_physics():
    run = Run(fast_line(sim__duration=1.0))
    for bad in (math.nan, math.inf, -1.0):
        assert not run.offer_command(bad)
    assert run.brake.rejected == 3 and run.command() == 0.0


def test_replayed_events_reproduce_a_live_run_to_the_bit():
    live = Run(fast_line(sim__duration=0.5))
    events = []
    while not live.done:
        if live.k in (3, 20):
            value = 100.0 * live.k
            live.offer_command(value)
            events.append(Event(stamp_ns(live.t), 'command', value))
        if live.k == 30:
            live.set_parameters({'resistance.viscous': 20.0})
            events.append(Event(stamp_ns(live.t), 'parameters', {'resistance.viscous': 20.0}))
        live.step()
    replay = Run(fast_line(sim__duration=0.5))
    seen = []
    replay.on_event = seen.append
    replay.schedule(reversed(events))  # any order in; applied by stamp
    replay.run_to_end()
    assert seen == events
    assert replay.state.as_dict() == live.state.as_dict()
    free = Run(fast_line(sim__duration=0.5)).run_to_end()
    assert free.state.u != live.state.u  # the events mattered


def test_a_controller_callable_is_asked_once_per_step():
    asked = []

    def controller(t, sim):
        asked.append(t)
        return 400.0

    run = Run(fast_line(sim__duration=0.1, brake__max_force=3000.0),
              controller=controller).run_to_end()
    assert asked == [k / 100.0 for k in range(10)]
    assert run.state.brake_force == 400.0


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_pacer_deadlines_do_not_drift_and_a_late_step_reanchors():
    clock = FakeClock()
    pacer = Pacer(clock=clock, reanchor_late=0.5)
    period = 0.01
    for k in range(100):
        due = pacer.deadline(k, period)
        assert due == pytest.approx(100.0 + (k + 1) * period, abs=1e-12)
        clock.now = due + 0.001  # every step 1 ms late: the schedule does not slide
        assert pacer.stepped(due) == pytest.approx(0.001)
    p50, p99 = pacer.percentiles()
    assert p50 == pytest.approx(0.001) and p99 == pytest.approx(0.001)
    clock.now += 2.0                         # a 2 s stall
    due = pacer.deadline(100, period)
    assert pacer.stepped(due) > 0.5 and pacer.reanchors == 1
    assert pacer.deadline(101, period) == pytest.approx(clock.now + period)  # no burst


def test_dropped_commands_never_arrive_and_the_stale_policy_takes_over():
    run = Run(fast_line(sim__duration=1.0, brake__max_force=3000.0,
                        faults__command_drop_rate=1.0, brake__command_timeout=0.05,
                        brake__on_timeout='full'))
    for _ in range(20):
        assert run.offer_command(500.0)  # sent (valid) ...
        run.step()
    assert run.command_faults.dropped == 20
    assert run.brake.value == 0.0         # ... but none arrived
    assert run.state.brake_force == 3000.0  # stale: brake.on_timeout = full


def test_a_command_delay_of_n_steps_applies_each_command_n_steps_late():
    delayed = Run(fast_line(sim__duration=1.0, brake__max_force=3000.0,
                            faults__command_delay_steps=3))
    forces = []
    for k in range(10):
        delayed.offer_command(100.0 * (k + 1))
        delayed.step()
        forces.append(delayed.state.brake_force)
    # Step k applies the command sent at step k - 3 (nothing before the first arrives).
    assert forces == [0.0, 0.0, 0.0, 100.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0]


def test_command_faults_are_seeded_so_a_run_repeats_to_the_bit():
    def ride(seed):
        run = Run(fast_line(sim__duration=2.0, brake__max_force=3000.0,
                            faults__command_drop_rate=0.5, faults__seed=seed))
        while not run.done:
            run.offer_command(50.0 * (run.k % 7))
            run.step()
        return run.state.as_dict(), run.command_faults.dropped

    assert ride(3) == ride(3)
    assert ride(3) != ride(4)
    assert 60 < ride(3)[1] < 140  # about half of 200 dropped
