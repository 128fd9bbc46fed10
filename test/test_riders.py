"""Several riders on one line (core): one rider as today, N loads, bumpers, energy, dispatch."""

import math

from conftest import scenario
import numpy as np
import pytest
from scipy.optimize import fsolve

from slide_sim.core import catenary as cat
from slide_sim.core import catenary_n as catn
from slide_sim.core import devices as dev
from slide_sim.core import dynamics as dyn
from slide_sim.core import extremes as xt
from slide_sim.core import fleet as fl
from slide_sim.core.criteria import flatten
from slide_sim.core.fleet_sim import FleetSimulator
from slide_sim.core.params import ParameterError, Params, with_elements
from slide_sim.core.run import Run
from slide_sim.core.simulator import Simulator

# The shipped line on the massless rope it had before it got its weight (as test_physics).
MASSLESS = dict(cable__mass_per_length=0.0, cable__diameter=0.0,
                cable__install_sag_ratio=0.0, cable__length=603.2, cable__axial_stiffness=6.0e6)
# What the cut of a ride into integrator calls changes by its nature (campaign/ride.py), and
# what a second rider on the line adds to the whole run's figures.
CUT = ('integrator_steps', 'rejected_steps', 'accepted_steps', 'energy_drift_rel',
       'criteria.energy_balance.value', 'energy_scale_j', 'steps')


def _ride(params):
    return Run(params).run_to_end().summary()


def _on_the_fleets_grid(params):
    """Return one rider's ride with its point figures folded as a rider's among several.

    The ride in ticks of the fleet's sample interval, each tick's end folded by the fleet's
    own sample fold (``fleet._fold_rider_sample``) into a second read-out array, whose point
    figures (the peaks and what is taken at them, the time above the level, the onset rate)
    then replace the continuous ones; what follows the path stays continuous, as in the fleet.
    """
    run = Run(params.replace({'sim.rate': 1.0 / fl.SAMPLE_DT}))
    sim = run.sim
    grid = xt.new_extremes()
    starts = np.empty(dev.N_DEV)
    dev.device_starts(sim._P, starts)
    xt.start(grid, sim.t, sim._y, sim._dy, sim.tension, sim._P, starts)

    def sample(run):
        if run.sim.t > 0.0:
            fl._fold_rider_sample(grid, run.sim.t, sim._y, sim._dy, sim.tension, sim._P, starts)

    run.run_to_end(on_step=sample)
    points = list(xt.PK_SLOT) + [xt.X.accel_x_at_peak, xt.X.accel_z_at_peak,
                                 xt.X.time_above_level, xt.X.onset_rate_max]
    points += [xt.X_CLEAR + xt.XO_N * i + xt.XO.clearance_x for i in range(xt.N_OBST)]
    sim._ext[points] = grid[points]
    return run.summary()


def _numbers(summary):
    return {k: v for k, v in flatten(summary).items()
            if isinstance(v, float) and k not in CUT and not k.startswith('criteria.')}


# --- one rider: today's simulator ---------------------------------------------------------

def test_one_rider_is_todays_simulator_whatever_the_dispatch_rows():
    """dispatch.count = 1 builds today's Simulator, and no dispatch row changes its ride."""
    params = scenario('zipline', sim__duration=40.0)
    assert type(Simulator(params)) is Simulator
    other = params.replace({'dispatch.interval_s': 7.0, 'dispatch.bumper_stiffness': 3e7,
                            'dispatch.unload_time_s': 1.0, 'dispatch.masses': [55.0]})
    a, b = _ride(params), _ride(other)
    a.pop('wall_time_s', None)
    b.pop('wall_time_s', None)
    assert a == b


# --- two riders far apart: the first rides as alone until the second leaves -------------------

@pytest.mark.timeout(600)
@pytest.mark.parametrize('cable', ['massless', 'heavy'])
def test_the_first_of_two_riders_far_apart_rides_as_alone_until_the_second_leaves(cable):
    overrides = MASSLESS if cable == 'massless' else {}
    alone = scenario('zipline', sim__duration=60.0, **overrides)
    two = alone.replace({'dispatch.count': 2, 'dispatch.interval_s': 60.0})
    # Among several riders the point figures are folded on the fleet's grid, for one rider on
    # the continuous ride (docs/model.md, "Several riders"): compare the grid's with the grid's.
    # The fleet in one call (its samples inside its steps) to the integrator's accuracy, and
    # in the grid's ticks (the same integrator calls as the lone rider's) nearly to the bit.
    single = _numbers(_on_the_fleets_grid(alone))
    in_ticks = Run(two.replace({'sim.rate': 1.0 / fl.SAMPLE_DT})).run_to_end(ticks=True)
    for fleet in (_ride(two), in_ticks.summary()):
        first = _numbers(fleet['riders'][0])
        assert fleet['riders'][1]['released'] is True   # clipped on at 60 s, at the end
        assert set(single) <= set(first) | {'wall_time_s'}
        for key, x in single.items():
            if key == 'wall_time_s':
                continue
            y = first[key]
            assert y == pytest.approx(x, rel=1e-6, abs=1e-9), key
    assert first['max_speed_kmh'] == pytest.approx(single['max_speed_kmh'], rel=1e-9)


# --- the N-load catenary against its own equations, solved independently ---------------------

def _irvine(H, V0, s, w, EA):
    """Irvine's elastic catenary end point (dx, dz) from its start force, in its usual form."""
    V1 = V0 + w * s
    return (H * s / EA + H / w * (math.asinh(V1 / H) - math.asinh(V0 / H)),
            (math.hypot(H, V1) - math.hypot(H, V0)) / w + (V0 * s + 0.5 * w * s * s) / EA)


def _independent(points, L, EA, w):
    """Solve the segments between the points (x, z up) with scipy: (H_k, V0_k, s_k) each."""
    m = len(points) - 2
    chords = [math.dist(points[k], points[k + 1]) for k in range(m + 1)]

    def residual(x):
        s = list(x[2 * (m + 1):]) + [L - sum(x[2 * (m + 1):])]
        r = []
        for k in range(m + 1):
            dx, dz = _irvine(x[2 * k], x[2 * k + 1], s[k], w, EA)
            r += [dx - (points[k + 1][0] - points[k][0]), dz - (points[k + 1][1] - points[k][1])]
        for k in range(1, m + 1):
            H, V0p, sp = x[2 * k - 2], x[2 * k - 1], s[k - 1]
            r.append((math.hypot(H, V0p + w * sp) - math.hypot(x[2 * k], x[2 * k + 1])) / 1e3)
        return r

    guess = []
    for k in range(m + 1):
        dx = points[k + 1][0] - points[k][0]
        dz = points[k + 1][1] - points[k][1]
        guess += [20000.0, 20000.0 * dz / dx - 0.5 * w * chords[k]]
    guess += [L * c / sum(chords) for c in chords[:m]]
    x, info, ok, msg = fsolve(residual, guess, full_output=True, xtol=1e-13)
    assert ok == 1, msg
    return x


def _solve(xs, fs, span, h, L, EA, w):
    m = len(xs)
    ws = np.zeros(catn.warm_size(m) + 1)
    assert catn.solve(np.array(xs, float), np.array(fs, float), m, span, h, L, EA, w, ws, 0,
                      np.zeros(catn.scratch_size(m))) >= 0
    return ws


def test_the_n_load_catenary_solves_the_segment_equations_solved_independently():
    p = Params(scenario('zipline'))
    P = dyn.pack(p)
    span, h, L, EA, w = (P[dyn.P_SPAN], P[dyn.P_H], P[dyn.P_LEN], P[dyn.P_EA],
                         P[dyn.P_MU] * P[dyn.P_G])
    xs, fs = [150.0, 330.0, 480.0], [40.0, 62.0, 71.0]
    ws = _solve(xs, fs, span, h, L, EA, w)
    points = [(0.0, 0.0)] + [(a, -f) for a, f in zip(xs, fs, strict=True)] + [(span, -h)]
    ref = _independent(points, L, EA, w)
    n = 3 * len(xs) + 2
    assert ws[:n] == pytest.approx(ref, rel=1e-8)


def test_one_load_of_the_n_load_catenary_is_todays_one_load_solve():
    p = Params(scenario('zipline'))
    P = dyn.pack(p)
    span, h, L, EA, w = (P[dyn.P_SPAN], P[dyn.P_H], P[dyn.P_LEN], P[dyn.P_EA],
                         P[dyn.P_MU] * P[dyn.P_G])
    a, f = 260.0, 58.0
    ws = _solve([a], [f], span, h, L, EA, w)
    fa, ff = np.zeros(1), np.zeros(1)
    t_max = catn.load_forces(ws, 0, 1, L, w, fa, ff)
    one = np.zeros(cat.N_WARM)
    t_ref, fa_ref, ff_ref = cat.trolley_force(a, f, span, h, L, EA, w, one, 0)
    assert (fa[0], ff[0], t_max) == pytest.approx((fa_ref, ff_ref, t_ref), rel=1e-9)
    assert catn.support_forces(ws, 0, 1, L, w)[:2] == pytest.approx(
        (one[cat.W_H1], one[cat.W_V1]), rel=1e-9)


def test_two_equal_loads_at_symmetric_points_of_a_level_span_by_hand():
    """Level span, loads at l/3 and 2l/3 at one height: the solution is mirror-symmetric.

    By hand: the outer segments alike (H_0 = H_2, s_0 = s_2, V0_0 = -V1_2), the middle one
    symmetric about mid-span (V0_1 = -w s_1 / 2), equal forces on the loads, and the cable in
    equilibrium: the supports' pull plus the loads' = its weight w L.
    """
    span, h, L, EA, w = 600.0, 0.0, 606.0, 6.9e6, 0.576 * 9.81
    ws = _solve([200.0, 400.0], [30.0, 30.0], span, h, L, EA, w)
    H0, V0, H1, V1, H2, V2, s0, s1 = ws[:8]
    s2 = L - s0 - s1
    assert H0 == pytest.approx(H2, rel=1e-9)
    assert s0 == pytest.approx(s2, rel=1e-9)
    assert V0 == pytest.approx(-(V2 + w * s2), rel=1e-9)
    assert V1 == pytest.approx(-w * s1 / 2.0, rel=1e-9)
    fa, ff = np.zeros(2), np.zeros(2)
    catn.load_forces(ws, 0, 2, L, w, fa, ff)
    assert fa[0] == pytest.approx(-fa[1], rel=1e-9)
    assert ff[0] == pytest.approx(ff[1], rel=1e-9)
    ax, az, bx, bz = catn.support_forces(ws, 0, 2, L, w)
    assert ax + bx + fa.sum() == pytest.approx(0.0, abs=1e-6 * H0)
    assert az + bz - ff.sum() == pytest.approx(-w * L, rel=1e-9)


# --- contacts ---------------------------------------------------------------------------------

def _head_on(damping):
    """Two equal sliding masses 4 m apart head-on at 1 m/s each, the rope slack (g ~ 0)."""
    params = Params({'gravity': 1e-6, 'dispatch.count': 2, 'dispatch.release_times': [0, 0],
                     'dispatch.bumper_stiffness': 1e8, 'dispatch.bumper_damping': damping,
                     'initial.position': 300.0})
    sim = Simulator(params)
    assert isinstance(sim, FleetSimulator)
    slope = params['cable.height_difference'] / params['cable.span']
    sim.place(0, 298.0, 298.0 * slope, u=1.0)
    sim.place(1, 302.0, 302.0 * slope, u=-1.0)
    return sim


def test_a_head_on_elastic_impact_of_two_equal_trolleys_exchanges_their_speeds():
    sim = _head_on(damping=0.0)
    e0 = sim.energy()
    sim.step_to(2.5)
    s = sim.summary()
    assert [c['riders'] for c in s['collisions']] == [[0, 1]]
    assert s['collisions'][0]['time_s'] == pytest.approx(1.5, abs=1e-6)
    assert s['collisions'][0]['relative_speed_kmh'] == pytest.approx(2.0 * 3.6, rel=1e-6)
    assert (sim.riders[0].u, sim.riders[1].u) == pytest.approx((-1.0, 1.0), abs=1e-6)
    assert abs(sim.energy() + sim.dissipated_work() - e0) < 1e-7 * e0
    assert sim.energy_drift()[0] < 1e-7


def test_a_damped_impact_keeps_the_momentum_and_books_its_loss_in_the_work():
    sim = _head_on(damping=0.5)
    e0 = sim.energy()
    sim.step_to(2.5)
    u0, u1 = sim.riders[0].u, sim.riders[1].u
    assert u0 + u1 == pytest.approx(0.0, abs=1e-9)          # equal masses: momentum 0
    assert 0.0 < u1 - u0 < 2.0                               # they part slower than they met
    lost = e0 - sim.energy()
    assert lost == pytest.approx(sim.dissipated_work(), rel=1e-7)
    assert lost == pytest.approx(0.5 * 150.0 * 2 * (1.0 - u1 ** 2), rel=1e-6)


# --- the heavy rider catches the light one ------------------------------------------------------

@pytest.mark.timeout(600)
def test_a_heavy_rider_behind_a_light_one_in_a_headwind_catches_it_with_energy_balanced():
    """90 kg 8 s behind 40 kg into a 4 m/s headwind on the default (heavy) rope.

    The terminal speed on a slope, where the drag 1/2 rho CdA v_rel^2 balances the weight's
    share m g sin(alpha), grows as sqrt(m): the heavy rider rides faster and catches up.
    """
    params = scenario('zipline', dispatch__count=2, dispatch__interval_s=8.0,
                      dispatch__masses=[40.0, 90.0], wind__speed=4.0, wind__direction=180.0,
                      sim__duration=60.0)
    s = _ride(params)
    assert s['collision_count'] >= 1
    first = s['collisions'][0]
    assert first['riders'] == [1, 0]              # the one behind hits the one in front
    assert first['relative_speed_kmh'] > 10.0
    assert first['time_s'] < 40.0 and first['position_m'] < 500.0   # on the open line
    assert s['min_gap_m'] < 0.0
    assert s['criteria']['no_collision']['pass'] is False
    assert 'no_collision' in s['criteria_failed']
    assert s['riders'][1]['max_speed_kmh'] > s['riders'][0]['max_speed_kmh']
    assert s['energy_drift_rel'] < 1e-7


@pytest.mark.timeout(600)
def test_a_rider_stranded_short_of_the_landing_is_reached_by_the_next():
    """40 kg into a 4 m/s headwind stops short of the landing zone; 90 kg a minute later."""
    params = scenario('zipline', dispatch__count=2, dispatch__interval_s=60.0,
                      dispatch__masses=[40.0, 90.0], wind__speed=4.0, wind__direction=180.0,
                      sim__duration=150.0)
    s = _ride(params)
    stranded = s['stranded']
    assert stranded['rider'] == 0 and stranded['next_rider'] == 1
    assert stranded['position_m'] < params['landing.start']
    assert stranded['time_s'] < s['collisions'][0]['time_s']
    assert stranded['next_reaches'] is True
    # A stranded rider stays on the line until the next pushes it into the landing zone.
    off = s['riders'][0]['unloaded_time_s']
    assert off is None or off > s['collisions'][0]['time_s']
    assert all(c['time_s'] > 60.0 for c in s['collisions'])


# --- the per-rider API --------------------------------------------------------------------------

def test_each_trolley_takes_its_own_brake_command_and_reads_out_its_own_state():
    params = scenario('zipline', dispatch__count=2, dispatch__release_times=[0.0, 0.5],
                      **MASSLESS)
    sim = Simulator(params)
    assert sim.rider_count == 2 and not sim.released(1)
    sim.step_to(1.0, brake_command=[0.0, 300.0])
    assert sim.released(1) and sim.on_line(1)
    assert sim.brake_forces[0] == 0.0 and sim.brake_forces[1] > 0.0
    with pytest.raises(ValueError, match='one per trolley'):
        sim.step_to(1.1, brake_command=[0.0, 1.0, 2.0])
    out0, out1 = sim.readout(0).copy(), sim.readout(1).copy()
    from slide_sim.core import readout
    assert out0[readout.O_TROLLEY_POS] == pytest.approx(sim.riders[0].a)
    assert out1[readout.O_TROLLEY_POS] == pytest.approx(sim.riders[1].a)
    assert out0[readout.O_UPPER:readout.O_UPPER + 3] == pytest.approx(
        out1[readout.O_UPPER:readout.O_UPPER + 3])
    shape = sim.cable_shape(8)
    for r in sim.riders:   # the polyline passes through every trolley
        assert np.min(np.hypot(shape[:, 0] - r.a, shape[:, 2] + r.f)) < 1e-9


# --- parameters ---------------------------------------------------------------------------------

@pytest.mark.parametrize('values, name', [
    ({'dispatch.count': 0}, 'dispatch.count'),
    ({'dispatch.count': 2, 'dispatch.masses': [40.0]}, 'dispatch.masses'),
    ({'dispatch.count': 2, 'dispatch.interval_s': -1.0}, 'dispatch.interval_s'),
    ({'dispatch.count': 2, 'dispatch.release_times': [5.0, 6.0]}, 'dispatch.release_times'),
    ({'dispatch.count': 2, 'dispatch.release_times': [0.0, -6.0]}, 'dispatch.release_times'),
    ({'dispatch.count': 2, 'model.lateral': 'on'}, 'dispatch.count'),
    ({'dispatch.masses': 'forty'}, 'dispatch.masses'),
])
def test_bad_dispatch_rows_are_refused_by_name(values, name):
    with pytest.raises(ParameterError) as info:
        Params(values)
    assert info.value.name == name


def test_one_riders_element_sets_its_value_in_the_array():
    assert with_elements({'dispatch.count': 3, 'dispatch.masses[1]': 90.0,
                          'body.mass': 70.0})['dispatch.masses'] == '70.0 90.0 70.0'
    with pytest.raises(ParameterError, match='below dispatch.count'):
        with_elements({'dispatch.count': 2, 'dispatch.masses[2]': 90.0})
