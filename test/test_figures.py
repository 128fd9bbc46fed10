"""The figures a designer signs with, against references outside the code.

Each figure is named for the body it measures: the trolley (the attachment point), the rider
(the body's centre of mass) or, unprefixed, the combined centre of mass of both, whose
momentum only external forces change.  References: the conservation of E + W, the definition
of the centre of mass, closed forms for a rider at rest, and the trajectory itself.
"""

import itertools
import math

from conftest import scenario
import pytest

from slide_sim.core import criteria as crit
from slide_sim.core import devices as dev
from slide_sim.core.params import Params
from slide_sim.core.run import Run
from slide_sim.core.simulator import Simulator
from slide_sim.core.units import STANDARD_GRAVITY

# A short line (120 m span, 6 m drop) so that each of the product's 24 rides is quick; the
# rider is launched at 12 m/s 15 m before the devices.
SHORT = {'cable.span': 120.0, 'cable.height_difference': 6.0, 'cable.length': 120.4,
         'cable.axial_stiffness': 6e6, 'initial.position': 45.0, 'gravity': 9.81,
         'integrator.rtol': 1e-9, 'integrator.atol': 1e-10, 'devices.engagement_distance': 0.5}
HEAVY = {'cable.mass_per_length': 0.55, 'cable.install_sag': 2.0}
SLIDING = {'body.mass': 85.0, 'trolley.mass': 0.0, 'body.pendulum_length': 0.0}
PENDULUM = {'body.mass': 80.0, 'trolley.mass': 5.0, 'body.pendulum_length': 1.0,
            'body.radius_of_gyration': 0.3}
# Each device set so that it does work within the ride (the forces are kept small, so that
# the devices further down the line are reached too when all act together).
ALONE = {
    'magnetic_brake': {'magnetic_brake.enabled': True, 'magnetic_brake.start': 60.0,
                       'magnetic_brake.end': 100.0, 'magnetic_brake.peak_force': 150.0},
    'arrest': {'arrest.enabled': True, 'arrest.engage_position': 62.0, 'arrest.stroke': 40.0,
               'arrest.peak_force': 150.0, 'arrest.retraction_preload': 40.0,
               'arrest.retraction_stiffness': 3.0},
    'arrestor': {'arrestor.enabled': True, 'arrestor.position': 70.0, 'arrestor.stiffness': 8.0,
                 'arrestor.preload': 20.0, 'arrestor.damping': 5.0, 'arrestor.stroke': 40.0,
                 'arrestor.stiffening': 1.0},
    'ead': {'ead.enabled': True, 'ead.position': 80.0, 'ead.stiffness': 8.0,
            'ead.preload': 30.0, 'ead.damping': 5.0, 'ead.stroke': 30.0},
    'end_stop': {'end_stop.enabled': True, 'end_stop.clearance': 5.0},
}
ALL = {**{k: v for group in ALONE.values() for k, v in group.items()},
       'magnetic_brake.peak_force': 40.0, 'arrest.peak_force': 40.0, 'end_stop.clearance': 25.0}


def launched(values, speed=12.0):
    sim = Simulator(Params(values))
    sim.set_velocity(speed, speed * 0.05)
    return sim


@pytest.mark.parametrize('cable, body, devices', list(itertools.product(
    ('massless', 'heavy'), ('sliding', 'pendulum'), (*ALONE, 'all'))))
def test_energy_balance_with_every_device_on_either_cable(cable, body, devices):
    # E + W is an exact invariant of the equations (docs/model.md): a term missing from E
    # (the heavy cable's branch once left out the devices' springs) shows as drift wherever
    # that term changes.  Sampled at every tick, not only at the end.
    values = {**SHORT, **(HEAVY if cable == 'heavy' else {}),
              **(SLIDING if body == 'sliding' else PENDULUM),
              **(ALL if devices == 'all' else ALONE[devices])}
    sim = launched(values, 20.0 if devices == 'all' else 12.0)
    e0 = sim.energy() + sim.dissipated_work()
    worst = 0.0
    for k in range(1, 1201):
        sim.step_to(k * 0.01)
        worst = max(worst, abs(sim.energy() + sim.dissipated_work() - e0))
    s = sim.summary()
    names = dev.DEVICE_NAMES if devices == 'all' else (devices,)
    for name in names:
        assert s['devices'][name]['entry_time_s'] is not None, name
    # The springs were loaded at some point: their stored energy is what the check is about.
    assert worst / s['energy_scale_j'] < 1e-7, (worst, s['energy_scale_j'])


def ticked(params, seconds, dt=0.01):
    """Run ``params`` tick by tick; return the simulator and per-tick samples by name."""
    sim = Simulator(params)
    rows = []
    m, mt = params['body.mass'], params['trolley.mass']
    for k in range(1, int(round(seconds / dt)) + 1):
        sim.step_to(k * dt)
        st = sim.state
        cm = math.hypot((mt * st.u + m * st.body_u) / (m + mt),
                        (mt * st.v + m * st.body_v) / (m + mt))
        rows.append((sim.t, st.a, st.speed, st.body_speed, cm))
    return sim, rows


def crossing(rows, position, column):
    """Linear interpolation of ``column`` at the first tick pair that crosses ``position``."""
    for (_, a0, *v0), (_, a1, *v1) in zip(rows, rows[1:], strict=False):
        if a0 < position <= a1:
            w = (position - a0) / (a1 - a0)
            return v0[column] + w * (v1[column] - v0[column])
    raise AssertionError(f'{position} m never crossed')


def test_entry_speeds_are_named_for_their_body():
    # On the default line the 5 kg trolley swings with the rider's pendulum into the arrest
    # device; the combined centre of mass (trolley + rider) does not.  Each figure is checked
    # against the trajectory sampled independently at every tick.
    p = scenario('zipline')
    sim, rows = ticked(p, 36.0)
    s = sim.summary()
    arrest = s['devices']['arrest']
    pos = p['arrest.engage_position']
    for key, column in (('trolley_entry_speed_kmh', 0), ('rider_entry_speed_kmh', 1),
                        ('entry_speed_kmh', 2)):
        assert arrest[key] == pytest.approx(crossing(rows, pos, column) * 3.6, abs=0.05), key
    assert s['first_device_entry_speed_kmh'] == arrest['entry_speed_kmh']
    # The trolley's figure is off the carried energy's by several km/h here (the issue's
    # point), the rider's within the trolley's share of the mass.
    assert abs(arrest['trolley_entry_speed_kmh'] - arrest['entry_speed_kmh']) > 2.0
    assert abs(arrest['rider_entry_speed_kmh'] - arrest['entry_speed_kmh']) < 1.0


def test_heavier_riders_enter_the_arrest_faster_by_the_combined_speed():
    # Drag matters less for a heavier rider, so the speed that carries the energy rises with
    # the mass; the trolley's speed, rocked by the pendulum, does not (180 of 700
    # steps of a mass table inverted).
    combined, trolley = [], []
    for mass in range(100, 141, 5):
        d = Run(scenario('zipline', body__mass=float(mass), sim__duration=40.0)).run_to_end()
        arrest = d.summary()['devices']['arrest']
        combined.append(arrest['entry_speed_kmh'])
        trolley.append(arrest['trolley_entry_speed_kmh'])
    assert all(b > a for a, b in zip(combined, combined[1:], strict=False)), combined
    assert not all(b > a for a, b in zip(trolley, trolley[1:], strict=False)), trolley


def test_rider_and_trolley_decelerations_are_told_apart():
    p = scenario('zipline')
    sim, rows = ticked(p, 45.0)
    s = sim.summary()
    g = STANDARD_GRAVITY  # figures in g are in the unit g, whatever the ride's g
    # The rider's deceleration along its path is -d|v|/dt; by finite differences of the tick
    # samples (the integrator's own figure sees every internal step).
    decel = max(-(r1[3] - r0[3]) / (r1[0] - r0[0]) / g
                for r0, r1 in zip(rows, rows[1:], strict=False))
    assert s['rider_max_decel_g'] == pytest.approx(decel, rel=0.05)
    assert s['trolley_max_decel_g'] > 3.0 * s['rider_max_decel_g']
    assert 'max_decel_g' not in s
    for key in crit.flatten(s):
        leaf = key.rsplit('.', 1)[-1]
        if leaf.endswith(('_g', '_gps')) and not leaf.startswith('criteria'):
            assert leaf.startswith(('rider_', 'trolley_')), key


def test_a_trolley_that_passes_a_support_is_flagged():
    free = Run(scenario('paper_long_mass', sim__duration=30.0)).run_to_end().summary()
    passed = free['passed_support']
    assert passed['support'] == 'lower'
    assert passed['time_s'] == free['arrival_time_s']
    assert passed['speed_kmh'] == pytest.approx(free['arrival_speed_kmh'])
    assert not free['criteria']['stays_on_line']['pass']
    assert 'stays_on_line' in free['criteria_failed']
    stopped = Run(scenario('paper_long_mass', sim__duration=30.0,
                           sim__stop_on_arrival=True)).run_to_end().summary()
    assert stopped['passed_support']['time_s'] is None
    assert stopped['criteria']['stays_on_line']['pass']
    # Backward past the upper support: launched up the line at 10 m/s from 3 m; the crossing
    # of a = 0 interpolated between the tick samples of the trajectory.
    sim = Simulator(Params({**SHORT, **SLIDING, 'initial.position': 3.0}))
    sim.set_velocity(-10.0, -0.5)
    rows = [(0.0, 3.0, sim.state.speed)]
    for k in range(1, 101):
        sim.step_to(k * 0.01)
        rows.append((sim.t, sim.state.a, sim.state.speed))
    (t0, a0, v0), (t1, a1, v1) = next((r0, r1) for r0, r1 in zip(rows, rows[1:], strict=False)
                                      if r0[1] >= 0.0 > r1[1])
    w = a0 / (a0 - a1)
    up = sim.summary()['passed_support']
    assert up['support'] == 'upper'
    assert up['time_s'] == pytest.approx(t0 + w * (t1 - t0), abs=1e-4)
    assert up['trolley_speed_kmh'] == pytest.approx((v0 + w * (v1 - v0)) * 3.6, abs=0.05)


def straight(slope=0.0, **values):
    """Return a straight, stiff line (test_devices.straight_line), a sliding rider at 300 m."""
    from test_devices import straight_line
    return straight_line(slope, **values)


@pytest.mark.parametrize('terminal, at_rest', [(0.03, True), (0.08, False)])
def test_at_rest_is_a_mean_speed_below_the_rest_speed(terminal, at_rest):
    # A rider creeping down a 1 % slope against viscous damping reaches the terminal speed
    # m g s / c (closed form, time constant m / c = 0.3 s): below devices.rest_speed (0.05 m/s)
    # that is at rest, and the creep is reported; above it, never at rest.
    m, g, s = 85.0, 9.81, 0.01
    p = straight(s, **{'resistance.viscous': m * g * s / terminal, 'landing.start': 290.0,
                       'landing.end': 310.0, 'sim.duration': 30.0})
    r = Run(p).run_to_end().summary()
    if at_rest:
        assert r['rest_time_s'] is not None and r['rest_time_s'] < 0.1
        assert r['creep_speed_kmh'] == pytest.approx(terminal * 3.6, rel=0.02)
        assert r['landing_rest_time_s'] == r['rest_time_s']
        assert r['criteria']['comes_to_rest_in_landing_zone']['pass']
    else:
        assert r['rest_time_s'] is None and r['landing_rest_time_s'] is None
        assert r['final_speed_kmh'] == pytest.approx(terminal * 3.6, rel=1e-3)
        assert not r['criteria']['comes_to_rest_in_landing_zone']['pass']


def test_coming_to_rest_under_an_eddy_brake_against_the_closed_form():
    # Level line, eddy brake in its linear range: v = v0 exp(-t/tau), tau = m / c, so the
    # distance covered over the hold H from t is v(t) tau (1 - exp(-H/tau)); at rest from the
    # first t at which that is below rest_speed * H (t*), found within one hold after t*.
    m, v0, f_peak, v_c, hold, rest = 85.0, 1.0, 500.0, 50.0, 3.0, 0.05
    tau = m / (2.0 * f_peak / v_c)
    t_star = tau * math.log(v0 * tau * (1.0 - math.exp(-hold / tau)) / (rest * hold))
    values = {'magnetic_brake.enabled': True, 'magnetic_brake.start': 250.0,
              'magnetic_brake.end': 350.0, 'magnetic_brake.peak_force': f_peak,
              'magnetic_brake.critical_speed': v_c, 'landing.start': 299.0,
              'landing.end': 320.0, 'landing.hold_time': hold}

    def ride(**more):
        sim = Simulator(straight(**{**values, **more}))
        sim.set_velocity(v0, 0.0)
        for k in range(1, 3001):
            sim.step_to(k * 0.01)
        return sim.summary()

    s = ride()
    assert t_star - 0.02 <= s['rest_time_s'] <= t_star + hold
    expected_a = 300.0 + v0 * tau * (1.0 - math.exp(-s['rest_time_s'] / tau))
    assert s['rest_position_m'] == pytest.approx(expected_a, abs=2e-3)
    assert s['landing_rest_time_s'] == s['rest_time_s']
    assert not ride(**{'landing.time_limit': t_star - 1.0})['criteria'][
        'comes_to_rest_in_landing_zone']['pass']
    assert ride(**{'landing.time_limit': t_star + hold + 0.1})['criteria'][
        'comes_to_rest_in_landing_zone']['pass']
    # A zone the rider never stops in.
    far = ride(**{**values, 'landing.start': 310.0})
    assert far['landing_rest_time_s'] is None and far['rest_time_s'] is not None
    assert not far['criteria']['comes_to_rest_in_landing_zone']['pass']
    assert not far['criteria']['stays_in_landing_zone']['pass']


def test_device_ratings_are_judged():
    light = Run(scenario('zipline')).run_to_end().summary()
    heavy = Run(scenario('zipline_rider_150kg')).run_to_end().summary()
    p = scenario('zipline')
    for s in (light, heavy):
        c = s['criteria']['arrest_entry_speed']
        assert c['value'] == s['devices']['arrest']['entry_speed_kmh']
        assert c['max'] == pytest.approx(p['arrest.rated_entry_speed'] * 3.6)
    assert light['criteria']['arrest_entry_speed']['pass']
    assert light['criteria']['arrest_rider_mass']['pass']
    assert not heavy['criteria']['arrest_entry_speed']['pass']
    assert not heavy['criteria']['arrest_rider_mass']['pass']  # 150 kg > 130 kg


@pytest.mark.parametrize('mount', ['lower_support', 'upper_support', 'foundation'])
def test_structure_loads_add_the_devices_mounted_there(mount):
    # A strong arrest device, so that its reaction sets the peak of the combined load.
    p = scenario('zipline', arrest__peak_force=3000.0, arrest__mount=mount)
    sim = Simulator(p)
    peak_a = peak_b = 0.0
    for k in range(1, 4501):
        sim.step_to(k * 0.01)
        fa, fb = sim.anchor_forces()
        arrest = sim.device_readings()['arrest']
        device = [arrest.force_x, 0.0, arrest.force_z]  # its force on the trolley, world
        if mount == 'lower_support':
            fb = fb + device
        elif mount == 'upper_support':
            fa = fa - device
        peak_a = max(peak_a, float(math.hypot(*fa)))
        peak_b = max(peak_b, float(math.hypot(*fb)))
    s = sim.summary()
    assert s['structure_a_peak_load_n'] == pytest.approx(peak_a, rel=0.01)
    assert s['structure_b_peak_load_n'] == pytest.approx(peak_b, rel=0.01)
    assert s['devices']['arrest']['mount'] == mount
    if mount == 'foundation':
        assert s['structure_b_peak_load_n'] == s['anchor_b_peak_force_n']
    elif mount == 'lower_support':
        assert s['structure_b_peak_load_n'] > 1.05 * s['anchor_b_peak_force_n']


def test_the_12mm_rope_line_is_complete_and_passes():
    p = scenario('real_12mm_rope')
    # ISO 2408 / EN 12385-4 factors for a 6x19-class rope with a steel core (the file's
    # comment): breaking force K d^2 R0, K = 0.356, grade 1960; mass W d^2, W = 0.400.
    assert p['cable.breaking_load'] == pytest.approx(0.356 * 12 ** 2 * 1960.0, rel=1e-3)
    assert p['cable.mass_per_length'] == pytest.approx(0.400 * 12 ** 2 / 100.0, rel=1e-3)
    assert p['arrest.enabled'] and p['ead.enabled'] and p['end_stop.enabled']
    assert crit.landing_zone(p)
    for name in ('real_12mm_rope', 'real_12mm_rope_150kg'):
        s = Run(scenario(name)).run_to_end().summary()
        assert s['criteria_pass'], (name, s['criteria_failed'])
        assert s['passed_support']['time_s'] is None


@pytest.mark.parametrize('mass', [40.0, 80.0, 150.0])
def test_the_controlled_line_brings_every_rider_to_rest_with_the_example_controller(mass):
    from slide_sim.control import declared
    p = scenario('zipline_controlled', body__mass=mass)
    brake, name = declared.brake_for(p)  # the line's own: control.controller, its settings
    assert name == 'example'
    s = Run(p, controller=brake).run_to_end().summary()
    assert s['criteria_pass'], s['criteria_failed']
    assert s['devices']['ead']['entry_time_s'] is None  # the brake did it, not the EAD
    # Without the controller the EAD catches the rider, beyond the rider's limits.
    free = Run(scenario('zipline_controlled', body__mass=mass)).run_to_end().summary()
    assert free['devices']['ead']['entry_time_s'] is not None
