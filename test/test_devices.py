"""Braking devices, the end stop and the designer read-outs, against references outside the code.

References: closed-form solutions of the eddy-current brake ODE and of the spring arrestor's
energy balance, Newton's third law and static equilibrium for the anchors, and the
conservation of E + W (docs/model.md, "Braking devices and the end of the line").
"""

import json
import math

from conftest import scenario
from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest

from slide_sim.core import devices as dev
from slide_sim.core import dynamics as dyn
from slide_sim.core.params import ParameterError, Params
from slide_sim.core.run import run
from slide_sim.core.simulator import Simulator

# The shipped zipline line with the massless cable it had before it got its rope (603.2 m,
# EA 6 MN): for the laws of a massless cable (straight segments, eq. 12).
MASSLESS = dict(cable__mass_per_length=0.0, cable__diameter=0.0,
                cable__install_sag_ratio=0.0, cable__length=603.2, cable__axial_stiffness=6.0e6)

# A level (or evenly sloped) line: a pretensioned, very stiff cable is straight to within
# W x^2 / (2 T l) ~ 1e-5 m over the few metres these tests use, so gravity does no work along
# it beyond the chord's slope.  The rider is a sliding mass without resistance.
STRAIGHT = {'cable.span': 600.0, 'cable.axial_stiffness': 1e9, 'body.mass': 85.0,
            'body.pendulum_length': 0.0, 'trolley.mass': 0.0, 'initial.position': 300.0,
            'resistance.air_density': 0.0, 'integrator.rtol': 1e-10, 'integrator.atol': 1e-12}


def straight_line(slope=0.0, **values):
    h = 600.0 * slope
    chord = math.hypot(600.0, h)
    return Params({**STRAIGHT, 'cable.height_difference': h, 'cable.length': chord * (1 - 1e-3),
                   **values})


def launch(params, speed):
    """Return a simulator with the trolley moving at ``speed`` along the chord."""
    sim = Simulator(params)
    alpha = math.atan2(params['cable.height_difference'], params['cable.span'])
    sim.set_velocity(speed * math.cos(alpha), speed * math.sin(alpha))
    return sim


def speed_of(sim):
    return sim.state.speed


def eddy_time(v, v0, f_peak, v_c, m):
    """Return the time to slow from v0 to v: m v' = -2 F_peak v_c v / (v^2 + v_c^2) solved."""
    return m * ((v0 * v0 - v * v) / 2.0 + v_c * v_c * math.log(v0 / v)) / (2.0 * f_peak * v_c)


MAGNETIC = {'magnetic_brake.enabled': True, 'magnetic_brake.start': 250.0,
            'magnetic_brake.end': 350.0}


def test_eddy_brake_linear_range_is_exponential():
    # v << v_c: F = c v with c = 2 F_peak / v_c, so v(t) = v0 exp(-c t / m).
    f_peak, v_c, m, v0 = 500.0, 50.0, 85.0, 1.0
    p = straight_line(**MAGNETIC, **{'magnetic_brake.peak_force': f_peak,
                                     'magnetic_brake.critical_speed': v_c})
    sim = launch(p, v0)
    c = 2.0 * f_peak / v_c
    for t in (1.0, 2.0, 4.0):
        sim.step(t - sim.t)
        # The curve's departure from linear is (v/v_c)^2 <= 4e-4 relative.
        assert speed_of(sim) == pytest.approx(v0 * math.exp(-c * t / m), rel=1e-3)
    assert sim.summary()['energy_drift_rel'] < 1e-9


def test_eddy_brake_falls_off_at_high_speed_as_the_curve_says():
    f_peak, v_c, m, v0 = 500.0, 2.0, 85.0, 20.0
    # Force at the peak and at 10 v_c, from the kernel, against 2 F_peak / (v/v_c + v_c/v).
    for v in (v_c, 10.0 * v_c, 0.1 * v_c):
        c = dev.eddy_coefficient(v * v, f_peak, v_c)
        assert c * v == pytest.approx(2.0 * f_peak / (v / v_c + v_c / v), rel=1e-14)
    assert dev.eddy_coefficient(v_c ** 2, f_peak, v_c) * v_c == pytest.approx(f_peak)
    # The ride: the time to slow down matches the closed-form solution, from 10 v_c down.
    p = straight_line(**{**MAGNETIC, 'magnetic_brake.start': 100.0,
                         'magnetic_brake.end': 590.0, 'magnetic_brake.peak_force': f_peak,
                         'magnetic_brake.critical_speed': v_c})
    sim = launch(p, v0)
    for t in (1.0, 3.0, 6.0):
        sim.step(t - sim.t)
        v = speed_of(sim)
        # The line sags by up to 3 mm over the 60 m braked: gravity's work is 1e-4 of the
        # brake's, hence the tolerance.
        assert eddy_time(v, v0, f_peak, v_c, m) == pytest.approx(t, rel=1e-3)
    # At rest there is no holding force.
    magnetic = dev.DEVICE_NAMES.index('magnetic_brake')
    assert dev.device_row(magnetic, 300.0, 0.0, 0.0, sim.packed)[:2] == (0.0, 0.0)


ARRESTOR = {'arrestor.enabled': True, 'arrestor.position': 302.0, 'arrestor.damping': 0.0,
            'arrestor.stroke': 50.0, 'devices.engagement_distance': 0.01}


def max_stroke(sim, seconds=6.0):
    run_to = sim.t + seconds
    while sim.t < run_to - 1e-12:
        sim.step(0.01)
    return sim.summary()['devices']['arrestor']['max_stroke_m']


@pytest.mark.parametrize('slope, preload', [(0.0, 0.0), (0.0, 300.0), (0.1, 0.0),
                                            (0.1, 200.0)])
def test_undamped_spring_arrestor_stroke(slope, preload):
    k, m, v0, d = 400.0, 85.0, 8.0, 0.01
    p = straight_line(slope, **ARRESTOR, **{'arrestor.stiffness': k, 'arrestor.preload': preload})
    sim = launch(p, v0)
    x = max_stroke(sim)
    # Energy balance at the largest stroke X (speed 0): the kinetic energy and the chord's
    # drop over the travel (2 m before the arrestor + X) go into k X^2/2 + P0 (X - d/2).
    g = p['gravity']
    a = 0.5 * k
    b = preload - m * g * slope
    cst = -(0.5 * m * v0 * v0 + m * g * slope * 2.0 + preload * d / 2.0)
    expected = (-b + math.sqrt(b * b - 4.0 * a * cst)) / (2.0 * a)
    if slope == 0.0 and preload == 0.0:
        assert expected == pytest.approx(v0 * math.sqrt(m / k), rel=1e-12)  # the textbook one
    # On the sloped line the 1 MN pretension's elastic energy changes by ~1 J over the travel
    # (T de, the path is not exactly an ellipse of constant stretch): 3e-4 of the spring's.
    assert x == pytest.approx(expected, rel=1e-4 if slope == 0.0 else 1e-3)


def test_damped_arrestor_balances_its_energy():
    k, c, m, v0 = 400.0, 150.0, 85.0, 8.0
    p = straight_line(**{**ARRESTOR, 'arrestor.stiffness': k, 'arrestor.damping': c})
    sim = launch(p, v0)
    e0 = sim.energy()
    x = max_stroke(sim, 10.0)
    s = sim.summary()
    assert x < v0 * math.sqrt(m / k)  # damping shortens the stroke
    work = sim.dissipated_work()
    assert work > 0.3 * 0.5 * m * v0 * v0 and s['energy_drift_rel'] < 1e-9
    # All the work is the arrestor's: the per-device sum (Gauss-Legendre over the steps,
    # which are cut where it engages) agrees with the integrated state W.
    assert s['devices']['arrestor']['work_j'] == pytest.approx(work, rel=1e-7)
    # And the books: what is left is kinetic plus the spring's energy, nothing else.
    assert sim.energy() + work == pytest.approx(e0, rel=1e-9)


END_STOP_ONLY = {'end_stop.enabled': True, 'arrest.enabled': False, 'ead.enabled': False}


@settings(max_examples=30, deadline=None)
@given(speed_kmh=st.floats(0.0, 150.0), mass=st.floats(20.0, 200.0),
       pendulum=st.booleans())
def test_nothing_passes_the_lower_support(speed_kmh, mass, pendulum):
    p = scenario('zipline', initial__position=570.0, body__mass=mass,
                 body__pendulum_length=1.0 if pendulum else 0.0, **{
                     k.replace('.', '__'): v for k, v in END_STOP_ONLY.items()})
    sim = Simulator(p)
    sim.set_velocity(speed_kmh / 3.6, 0.0)
    for _ in range(500):
        sim.step(0.01)
    s = sim.summary()
    assert all(math.isfinite(v) for v in sim.state.as_dict().values())
    assert s['max_position_m'] < p['cable.span']
    if s['end_stop_impact_speed_kmh'] is not None:
        assert s['devices']['end_stop']['max_stroke_m'] < p['end_stop.clearance']


def test_anchor_forces_are_the_tension_along_the_cable():
    sim = Simulator(scenario('zipline', **MASSLESS))
    for _ in range(30):
        sim.step(1.0)
        a, f = sim.state.a, sim.state.f
        force_a, force_b = sim.anchor_forces()
        tension = sim.tension
        span, h = sim.params['cable.span'], sim.params['cable.height_difference']
        to_trolley_a = np.array([a, 0.0, -f]) / math.hypot(a, f)
        to_trolley_b = np.array([a - span, 0.0, -(f - h)]) / math.hypot(a - span, f - h)
        assert np.allclose(force_a, tension * to_trolley_a, rtol=1e-12, atol=1e-9)
        assert np.allclose(force_b, tension * to_trolley_b, rtol=1e-12, atol=1e-9)


def rope_weight_estimate(p) -> float:
    """Return the rope's weight from the parabola of its install sag (not the catenary).

    Arc length of a parabola of mid-span sag d (vertical) on the chord c: c + 8 (d cos b)^2
    / (3 c); unstretched by the mean tension H / cos b with H = w s^2 / (8 d).
    """
    span, h = p['cable.span'], p['cable.height_difference']
    w = p['cable.mass_per_length'] * p['gravity']
    chord = math.hypot(span, h)
    cos_b = span / chord
    d = p['cable.install_sag_ratio'] * span
    arc = chord + 8.0 * (d * cos_b) ** 2 / (3.0 * chord)
    tension = w * span ** 2 / (8.0 * d) / cos_b
    return w * arc / (1.0 + tension / p['cable.axial_stiffness'])


def test_anchors_carry_the_weight_of_a_rider_at_rest():
    # At the start (static) and at the end of the default ride, held at rest by the arrest
    # device: the vertical anchor forces add up to the rider's and the rope's weight (the
    # rope's from the parabola of its installation sag, 3.4 kN), and the horizontal ones to
    # the device's pull (Newton's third law; the rope's weight is vertical).
    p = scenario('zipline')
    weight = (p['body.mass'] + p['trolley.mass']) * p['gravity'] + rope_weight_estimate(p)
    assert 3300.0 < rope_weight_estimate(p) < 3500.0  # 0.576 kg/m x 9.81 x ~604 m
    sim = Simulator(p)
    force_a, force_b = sim.anchor_forces()
    assert force_a[2] + force_b[2] == pytest.approx(-weight, rel=1e-3)
    sim = run(p, 90.0, 100.0)
    s = sim.summary()
    assert s['rest_time_s'] is not None
    force_a, force_b = sim.anchor_forces()
    assert force_a[2] + force_b[2] == pytest.approx(-weight, rel=2e-3)
    held = sim.device_readings()['arrest']
    assert held.engaged
    assert force_a[0] + force_b[0] == pytest.approx(held.force_x, abs=0.02 * weight)


def test_the_default_ride_ends_at_rest_in_the_landing_zone():
    p = scenario('zipline')
    assert p['cable.mass_per_length'] > 0.0  # the shipped line has a real rope
    s = run(p, 90.0, 100.0).summary()
    json.dumps(s)  # the summary is JSON as it stands
    arrest = s['devices']['arrest']
    assert s['first_device'] == 'arrest' and 40.0 < s['first_device_entry_speed_kmh'] < 70.0
    assert 0.0 < arrest['max_stroke_m'] < arrest['stroke_available_m']
    assert s['devices']['ead']['entry_time_s'] is None and s['end_stop_impact_speed_kmh'] is None
    assert s['rest_time_s'] is not None and s['rest_time_s'] < 85.0
    assert s['landing_rest_time_s'] == s['rest_time_s'] and s['ends_in_landing_zone']
    assert p['arrest.engage_position'] < s['final_position_m'] < p['ead.position']
    assert max(abs(s['theta_min_rad']), abs(s['theta_max_rad'])) < 1.5
    assert s['rider_peak_acceleration_g'] < 2.0 and s['criteria_pass']
    assert s['energy_drift_rel'] < 1e-7
    assert s['cable_safety_factor'] == pytest.approx(100500.0 / s['max_tension_n'])
    assert s['cable_safety_factor'] >= 5.0


def test_failed_arrest_device_the_ead_catches():
    # On the rope the loaded path's low point (~525 m) lies before the EAD at 565 m: the
    # rider climbs 40 m of rope into it and enters at ~31 km/h (62 km/h at 505 m).
    s = run(scenario('zipline_arrest_failed'), 90.0, 100.0).summary()
    assert s['devices']['arrest']['entry_time_s'] is None
    ead = s['devices']['ead']
    assert 20.0 < ead['entry_speed_kmh'] < 45.0 and not ead['bottomed_out']
    assert s['end_stop_impact_speed_kmh'] is None
    assert s['energy_drift_rel'] < 1e-7


def test_late_and_weakened_devices():
    nominal = run(scenario('zipline'), 45.0, 100.0).summary()['devices']['arrest']
    late = run(scenario('zipline', arrest__fault='late', arrest__fault_distance=5.0), 45.0,
               100.0).summary()['devices']['arrest']
    weak = run(scenario('zipline', arrest__fault='weakened', arrest__fault_factor=0.5), 45.0,
               100.0).summary()['devices']['arrest']
    assert late['position_m'] == nominal['position_m'] + 5.0
    assert late['entry_time_s'] > nominal['entry_time_s']
    assert weak['max_stroke_m'] > 1.3 * nominal['max_stroke_m']
    assert weak['peak_force_n'] < nominal['peak_force_n']


def test_every_device_active_conserves_energy():
    # A 150 kg rider through a weak magnetic brake, a nearly failed arrest device, a soft
    # bungee and a weakened EAD into the end stop: every device does work in one run.
    # On the massless cable: on the rope, the rider stops short of the end stop (it climbs).
    p = scenario('zipline_rider_150kg', **MASSLESS, magnetic_brake__enabled=True,
                 magnetic_brake__start=440.0, magnetic_brake__end=500.0,
                 magnetic_brake__peak_force=150.0, arrest__fault='weakened',
                 arrest__fault_factor=0.02, arrest__stroke=100.0, arrestor__enabled=True,
                 arrestor__position=560.0, arrestor__stiffening=2.0, arrestor__stiffness=5.0,
                 arrestor__damping=5.0, arrestor__stroke=40.0, ead__stroke=35.0,
                 ead__fault='weakened', ead__fault_factor=0.05)
    sim = Simulator(p)
    e0 = sim.energy()
    worst = 0.0
    for k in range(6000):
        sim.step((k + 1) * 0.01 - sim.t)
        worst = max(worst, abs(sim.energy() + sim.dissipated_work() - e0))
    s = sim.summary()
    for name in dev.DEVICE_NAMES:
        assert s['devices'][name]['work_j'] > 100.0, name
    assert s['end_stop_impact_speed_kmh'] > 20.0
    assert not s['criteria']['end_stop_impact']['pass']
    assert worst / s['energy_scale_j'] < 1e-7


def test_devices_off_leave_the_equations_untouched():
    p = scenario('paper_long_pendulum')
    assert not any(p[n + '.enabled'] for n in dev.DEVICE_NAMES)
    y = Simulator(p).y.copy()
    y[dyn.Y_U] = 30.0
    out = np.empty((dev.N_DEV, dev.N_R))
    dev.device_readings(y[dyn.Y_A], y[dyn.Y_U], y[dyn.Y_V], dyn.pack(p), out)
    assert not out.any()


def test_brake_faults():
    p = scenario('zipline', brake__time_constant=0.2, brake__fault_time=1.0)
    for kind, expect in (('stuck_zero', lambda f1: f1 * math.exp(-1.0 / 0.2)),
                         ('stuck_last', lambda f1: f1),
                         ('lag', None)):
        sim = Simulator(p.replace({'brake.fault': kind}))
        sim.step(1.0, 1000.0)
        f1 = sim.brake_force
        sim.step(1.0, 1000.0)
        if kind == 'lag':  # tau 0.2 s times 10: the force approaches 1000 N at 1/2 s
            assert sim.brake_force == pytest.approx(1000.0 + (f1 - 1000.0) * math.exp(-0.5))
        else:
            assert sim.brake_force == pytest.approx(expect(f1), rel=1e-9)


def test_read_outs_for_the_node():
    sim = Simulator(scenario('zipline'))
    readings = sim.device_readings()
    assert tuple(readings) == dev.DEVICE_NAMES
    assert all(not r.engaged for r in readings.values())
    while sim.state.a < 510.0:
        sim.step(0.01)
    r = sim.device_readings()['arrest']
    assert r.engaged and r.force_x < 0.0 and r.stroke == pytest.approx(sim.state.a - 505.0)
    assert r.power > 0.0 and r.stroke_available == 55.0
    acc = sim.body_acceleration()
    assert acc.shape == (3,) and acc[1] == 0.0 and np.all(np.isfinite(acc))
    force_a, force_b = sim.anchor_forces()
    assert force_a.shape == force_b.shape == (3,)


def test_a_device_off_the_line_is_refused():
    with pytest.raises(ParameterError, match='arrest.engage_position'):
        scenario('zipline', arrest__engage_position=700.0)
    with pytest.raises(ParameterError, match='magnetic_brake.end'):
        scenario('zipline', magnetic_brake__enabled=True, magnetic_brake__start=500.0,
                 magnetic_brake__end=400.0)
