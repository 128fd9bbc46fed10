"""Every summary figure is a property of the continuous ride, not of how it is cut.

The read-outs fold each step's dense output (extremes located in it, crossings and at-rest
windows found on it, the time above the level between located crossings): a ride integrated
in one call, stepped in ticks of the shipped 100 Hz, or in ticks of 1 s gives every figure
within 1e-6 relative.  Absolute floors, and why:

* a figure that is 0 in exact arithmetic reads rounding (a planar ride's accelerometer y: the
  sine of an angle of 1e-17 rad): ``FLOOR`` of its unit;
* a component taken *at* the peak of a magnitude (the rider's acceleration x and z where its
  magnitude peaks) sits where a smooth maximum is, whose time is fixed only to about the
  square root of the peak's accuracy: the component moves by its slope times that, and a
  component that passes through 0 at the peak has no relative accuracy.  It is compared
  within 1e-6 of the magnitude it belongs to (measured: paper_short_mass's z component at
  its 51 g peak, 0.4417 g, moves by 6e-6 g between cuts: 1.2e-7 of the magnitude).

References outside the cut: the lines' own figures in three cuts; a fine grid of 0.2 ms
samples of the same ride, which a continuous peak must bound from above and a time above the
level must match to the grid's resolution.
"""

import glob
import math
import os

import numpy as np
import pytest

from slide_sim.campaign import load
from slide_sim.campaign.cases import case_params, generate
from slide_sim.campaign.ride import run_case
from slide_sim.core import dynamics as dyn
from slide_sim.core.criteria import flatten
from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file
from slide_sim.core.run import Run
from slide_sim.core.simulator import Simulator

HERE = os.path.dirname(os.path.abspath(__file__))
CONFIG = os.path.join(HERE, '..', 'config')
SHIPPED = sorted(os.path.splitext(os.path.basename(p))[0]
                 for p in glob.glob(os.path.join(CONFIG, '*.yaml')))
# The integrator's own counts, its error measure and the ticks differ with the cut by their
# nature; the wall time is the machine's.
CUT_DEPENDENT = {'integrator_steps', 'rejected_steps', 'energy_drift_rel', 'steps',
                 'criteria.energy_balance.value', 'wall_time_s'}
REL = 1e-6
FLOOR = 1e-9
# Components at a magnitude's peak, and the magnitude they are compared against.
AT_PEAK = {'rider_peak_acceleration_x_g': 'rider_peak_acceleration_g',
           'rider_peak_acceleration_z_g': 'rider_peak_acceleration_g'}
# The paper's pendulum rides on to 60 s past the arrival, looping around the support: a
# motion so sensitive that the integrator's own error parts two cuts by 1e-4 within the
# minute.  They are compared up to the arrival.
TO_ARRIVAL = {'paper_long_pendulum', 'paper_short_pendulum'}
# The default line in 3D: a crosswind, an obstacle under the line and the ground.
GROUND = '0 -10; 100 -40; 200 -52; 280 -59; 400 -71.5; 500 -70.5; 560 -70.5; 600 -72'
VARIANTS = {
    'zipline_3d_obstacle_ground': ('zipline', {
        'wind.speed': 6.0, 'wind.direction': 90.0, 'obstacle1.enabled': True,
        'obstacle1.x': 300.0, 'obstacle1.y': 2.0, 'obstacle1.z': -45.0,
        'ground.profile': GROUND, 'sim.duration': 60.0}),
    'zipline_gust': ('zipline', {
        'wind.speed': 4.0, 'wind.direction': 60.0, 'wind.gust': 'eog', 'wind.gust_time': 15.0,
        'sim.duration': 60.0}),
}


def line(name: str) -> Params:
    if name in VARIANTS:
        base, sets = VARIANTS[name]
        return line(base).replace(sets)
    params = Params(load_params_file(os.path.join(CONFIG, name + '.yaml')))
    if name in TO_ARRIVAL:
        params = params.replace({'sim.stop_on_arrival': True})
    return params


def figures(summary: dict) -> dict:
    return {k: v for k, v in flatten(summary).items() if k not in CUT_DEPENDENT}


def differences(a: dict, b: dict) -> list:
    assert a.keys() == b.keys()
    out = []
    for key, x in a.items():
        y = b[key]
        if isinstance(x, float) and isinstance(y, float):
            if math.isnan(x) and math.isnan(y):
                continue
            scale = max(abs(x), abs(y))
            if key in AT_PEAK:
                scale = max(scale, abs(a[AT_PEAK[key]]))
            if not abs(x - y) <= REL * scale + FLOOR:
                out.append((key, x, y, abs(x - y) / max(abs(x), abs(y))))
        elif x != y:
            out.append((key, x, y))
    return out


def three_cuts(params: Params) -> tuple[dict, dict, dict, Run]:
    """Return the figures of one ride in one call, in 100 Hz ticks and in 1 Hz ticks."""
    one = Run(params.replace({'sim.rate': 100.0}))
    one.STRETCH_S = 1e9  # the whole ride in one call of the integrator
    one.run_to_end()
    ticks = Run(params.replace({'sim.rate': 100.0})).run_to_end(ticks=True)
    second = Run(params.replace({'sim.rate': 1.0})).run_to_end(ticks=True)
    return (figures(one.summary()), figures(ticks.summary()), figures(second.summary()), one)


def test_every_shipped_line_is_covered():
    assert len(SHIPPED) >= 12 and 'zipline' in SHIPPED and 'real_12mm_rope' in SHIPPED


@pytest.mark.timeout(600)
@pytest.mark.parametrize('name', SHIPPED + sorted(VARIANTS))
def test_one_call_100_hz_and_1_hz_ticks_give_the_same_figures(name):
    a, b, c, one = three_cuts(line(name))
    # One call took the integrator's own steps, the 100 Hz ride at most a tick each.
    assert one.summary()['integrator_steps'] * 3 < one.summary()['steps']
    assert len(a) > 60
    assert differences(a, b) == [], name
    assert differences(a, c) == [], name
    # The figures that a grid got wrong by 10 % between cuts are there to be compared.
    for key in ('rest_time_s', 'rider_time_above_level_s', 'rider_max_onset_rate_gps'):
        assert isinstance(a[key], float) or a[key] is None
    if name in VARIANTS:
        assert one.sim.lateral
        assert a['rider_lateral_offset_max_m'] > 0.05
    if name == 'zipline_3d_obstacle_ground':
        assert a['obstacles.obstacle1.clearance_m'] is not None
        assert a['ground_clearance_min_m'] is not None


@pytest.mark.timeout(600)
def test_a_campaign_spec_gives_the_same_figures_cut_in_ticks():
    spec = load(os.path.join(CONFIG, 'campaigns', 'ead_envelope.yaml'))
    payload = spec.payload()
    chosen = generate(spec)[::17][:4]
    assert len(chosen) == 4
    for case in chosen:
        params, _ = case_params(payload, case.varied)
        row = run_case(params, spec.duration, spec.stop_on_arrival)
        ticked = Run(params.replace({'sim.duration': spec.duration,
                                     'sim.stop_on_arrival': spec.stop_on_arrival}))
        ticked.run_to_end(ticks=True)
        flat = flatten({k: v for k, v in ticked.summary().items()
                        if k not in ('criteria', 'criteria_pass', 'criteria_failed')})
        a = {k: v for k, v in row.items() if k not in CUT_DEPENDENT}
        b = {k: v for k, v in flat.items() if k not in CUT_DEPENDENT}
        assert differences(a, b) == [], case


def fine_grid(params: Params, dt: float, until: float):
    """Return the times, states and derivatives of a ride sampled every ``dt`` (ticks)."""
    sim = Simulator(params)
    ts, ys, dys = [0.0], [sim.y.copy()], []
    while sim.t < until - 1e-12:
        sim.step(dt)
        ts.append(sim.t)
        ys.append(sim.y.copy())
    for t, y in zip(ts, ys, strict=True):
        dy = np.empty(len(y))
        dyn.rhs(t, y, sim.packed, sim._U, dy)
        dys.append(dy)
    return sim, np.array(ts), np.array(ys), np.array(dys)


def within_grid(peak: float, samples: np.ndarray) -> None:
    """Check a continuous peak against a grid of samples of the ride.

    At least the largest sample, and above it by no more than the rise from a neighbour (a
    smooth maximum between two samples).
    """
    i = int(np.argmax(samples))
    rise = max(samples[i] - samples[max(i - 1, 0)], samples[i] - samples[min(i + 1,
                                                                           len(samples) - 1)])
    assert samples[i] * (1 - 1e-12) <= peak <= samples[i] + rise + 1e-12 * abs(peak)


@pytest.mark.timeout(600)
def test_the_continuous_figures_bound_and_match_a_fine_grid():
    # The first 45 s of the default line (down the line, into the arrest device): a grid of
    # 0.2 ms samples of the ride, its peaks and its time above a level that it crosses.
    params = line('zipline').replace({'criteria.acceleration_level_g': 0.25})
    until = 45.0
    run = Run(params.replace({'sim.duration': until})).run_to_end()
    s = run.summary()
    sim, ts, ys, dys = fine_grid(params, 2e-4, until)
    speed = np.hypot(ys[:, dyn.Y_U], ys[:, dyn.Y_V]) * 3.6
    within_grid(s['trolley_max_speed_kmh'], speed)
    within_grid(s['max_position_m'], ys[:, dyn.Y_A])
    acc = np.array([math.hypot(*dyn.body_acceleration(y, dy, sim.packed)) for y, dy in
                    zip(ys, dys, strict=True)]) / 9.80665
    within_grid(s['rider_peak_acceleration_g'], acc)
    above = 2e-4 * np.count_nonzero(acc[1:] > 0.25)
    crossings = np.count_nonzero(np.diff(acc > 0.25))
    assert crossings >= 2
    assert abs(s['rider_time_above_level_s'] - above) <= crossings * 2e-4
    # The onset rate: the change of the rider's acceleration over 10 ms, per second, over
    # every window; the grid's windows (50 samples apart) are some of them, 0.2 ms apart.
    ax = np.array([dyn.body_acceleration(y, dy, sim.packed)
                   for y, dy in zip(ys, dys, strict=True)])
    quotient = np.hypot(*(ax[50:] - ax[:-50]).T) / 0.01 / 9.80665
    within_grid(s['rider_max_onset_rate_gps'], quotient)
