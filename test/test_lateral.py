"""The line in three dimensions: checks against references outside the code.

* an independent solution: the equations of motion derived here from the Lagrangian with
  sympy (the trolley on the elastic spheroid, the rigid rider on a spherical pendulum, the
  drag of a crosswind as a generalised force), integrated with scipy, against the core;
* small lateral swings under a trolley that cannot move: the compound pendulum's frequency
  ``sqrt(g Lp / (Lp^2 + k^2))``;
* a steady crosswind: the hanger and the loaded cable tilt by ``atan(F_wind / W)``;
* E + W over 60 s with crosswind, a gust, turbulence and every device;
* with nothing across the line, the 3D model is the planar one (1e-9);
* the gust's shape (IEC 61400-1's formula) and the turbulence's spectrum (Kaimal's).
"""

import csv
import json
import math
import os
import subprocess

from conftest import bin_dir, scenario
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import welch

from slide_sim.core import wind
from slide_sim.core.params import ParameterError, Params
from slide_sim.core.run import Run
from slide_sim.core.simulator import Simulator

# The shipped zipline line with the massless cable it had before it got its rope (603.2 m,
# EA 6 MN): for the laws of a massless cable (straight segments, eq. 12).
MASSLESS = dict(cable__mass_per_length=0.0, cable__diameter=0.0,
                cable__install_sag_ratio=0.0, cable__length=603.2, cable__axial_stiffness=6.0e6)

# A level line, 200 m span, a stiff cable: the trolley near mid-span, the rider of the default.
LEVEL = {'cable.span': 200.0, 'cable.height_difference': 0.0, 'cable.length': 200.5,
         'cable.axial_stiffness': 6e6, 'initial.position': 100.0, 'gravity': 9.81,
         'body.mass': 80.0, 'trolley.mass': 5.0, 'body.pendulum_length': 1.0,
         'body.radius_of_gyration': 0.3, 'resistance.air_density': 1.2,
         'integrator.rtol': 1e-10, 'integrator.atol': 1e-11}


def worst_energy_residual(sim, ticks: int, dt: float) -> float:
    """Step ``sim`` ``ticks`` times by ``dt``; return the largest |E + W - E0| seen, J."""
    e0 = sim.energy()
    worst = 0.0
    for i in range(1, ticks + 1):
        sim.step_to(i * dt)
        worst = max(worst, abs(sim.energy() + sim.dissipated_work() - e0))
    return worst


def lagrangian_model(p):
    """Return ``rhs(t, x)`` for x = (q, q'), q = (a, y, f, theta, phi), derived with sympy.

    Written from the Lagrangian alone (no core code): T = 1/2 m_t |r'|^2 + 1/2 m |r_p'|^2 +
    1/2 m k^2 (theta'^2 + phi'^2), V = -m_t g f - m g f_p + EA/(2L) (L1 + L2 - L)^2 (f down),
    r_p = r + Lp (cos phi sin theta, sin phi, cos phi cos theta); the drag on the body,
    -1/2 rho |w| (CdA w_a, CdA_side w_y, CdA w_f) with w = r_p' - wind, enters as the
    generalised force G . d r_p / d q.
    """
    import sympy as sp
    t = sp.symbols('t')
    q = [sp.Function(n)(t) for n in ('a', 'y', 'f', 'th', 'ph')]
    a, y, f, th, ph = q
    dq = [sp.diff(c, t) for c in q]
    m, mt, lp, k, g = (p['body.mass'], p['trolley.mass'], p['body.pendulum_length'],
                       p['body.radius_of_gyration'], p['gravity'])
    span, h, length, ea = (p['cable.span'], p['cable.height_difference'], p['cable.length'],
                           p['cable.axial_stiffness'])
    r = sp.Matrix([a, y, f])
    n = sp.Matrix([sp.cos(ph) * sp.sin(th), sp.sin(ph), sp.cos(ph) * sp.cos(th)])
    rp = r + lp * n
    vr, vp = r.diff(t), rp.diff(t)
    kin = (sp.Rational(1, 2) * mt * vr.dot(vr) + sp.Rational(1, 2) * m * vp.dot(vp)
           + sp.Rational(1, 2) * m * k ** 2 * (dq[3] ** 2 + dq[4] ** 2))
    l1 = sp.sqrt(a ** 2 + y ** 2 + f ** 2)
    l2 = sp.sqrt((span - a) ** 2 + y ** 2 + (h - f) ** 2)
    pot = -mt * g * f - m * g * rp[2] + ea / (2 * length) * (l1 + l2 - length) ** 2
    lag = kin - pot
    # Generalised drag forces with symbols for the body's force components.
    gx, gy, gz = sp.symbols('gx gy gz')
    eqs = []
    for i in range(5):
        force = gx * sp.diff(rp[0], q[i]) + gy * sp.diff(rp[1], q[i]) + gz * sp.diff(rp[2], q[i])
        eqs.append(sp.diff(sp.diff(lag, dq[i]), t) - sp.diff(lag, q[i]) - force)
    # Linear in the accelerations: M qdd = rest.
    qs = sp.symbols('a y f th ph')
    vs = sp.symbols('va vy vf vth vph')
    accs = sp.symbols('aa ay af ath aph')
    subs = {}
    for i in range(5):
        subs[sp.diff(q[i], t, 2)] = accs[i]
    for i in range(5):
        subs[sp.diff(q[i], t)] = vs[i]
    for i in range(5):
        subs[q[i]] = qs[i]
    eqs = [e.subs(subs) for e in eqs]
    mass = sp.Matrix([[sp.diff(e, acc) for acc in accs] for e in eqs])
    rest = sp.Matrix([-(e.subs({acc: 0 for acc in accs})) for e in eqs])
    mass_f = sp.lambdify([qs, vs], mass, 'numpy')
    rest_f = sp.lambdify([qs, vs, (gx, gy, gz)], rest, 'numpy')
    body_v = sp.lambdify([qs, vs], sp.Matrix(vp).subs(subs), 'numpy')
    rho, cda, side = (p['resistance.air_density'], p['resistance.drag_area'],
                      p['resistance.side_drag_area'])
    w_mean = wind.mean_wind(p)

    def rhs(_, x):
        qv, vv = x[:5], x[5:]
        ub = np.asarray(body_v(qv, vv), float).ravel()
        w = ub - np.asarray(w_mean)
        speed = math.sqrt(w @ w)
        drag = (-0.5 * rho * speed * cda * w[0], -0.5 * rho * speed * side * w[1],
                -0.5 * rho * speed * cda * w[2])
        acc = np.linalg.solve(np.asarray(mass_f(qv, vv), float),
                              np.asarray(rest_f(qv, vv, drag), float).ravel())
        return np.concatenate((vv, acc))

    return rhs


def test_a_ride_in_a_crosswind_matches_an_independent_lagrangian_solution():
    p = Params({**LEVEL, 'cable.height_difference': 10.0, 'initial.position': 20.0,
                'resistance.drag_area': 0.5, 'resistance.side_drag_area': 0.8,
                'wind.speed': 6.0, 'wind.direction': 60.0, 'initial.lateral_angle': 0.1,
                'initial.angle': -0.2})
    sim = Simulator(p)
    assert sim.lateral
    y = sim.y
    x0 = [y[0], y[7], y[1], y[2], y[8], y[3], y[9], y[4], y[5], y[10]]
    times = np.arange(1, 1201) * 0.01
    ref = solve_ivp(lagrangian_model(p), (0.0, times[-1]), x0, method='DOP853', t_eval=times,
                    rtol=1e-11, atol=1e-12)
    assert ref.success
    worst_pos = worst_ang = 0.0
    for k, t in enumerate(times):
        sim.step_to(t)
        y = sim.y
        worst_pos = max(worst_pos, abs(y[0] - ref.y[0, k]), abs(y[7] - ref.y[1, k]),
                        abs(y[1] - ref.y[2, k]))
        worst_ang = max(worst_ang, abs(y[2] - ref.y[3, k]), abs(y[8] - ref.y[4, k]))
    # The ride covers tens of metres, swings across by ~0.1 rad: both solutions agree to the
    # integrators' tolerance.
    assert abs(sim.y[7]) > 0.05 and abs(sim.y[8]) > 0.02 and sim.y[0] > 25.0
    assert worst_pos < 1e-6 and worst_ang < 1e-6, (worst_pos, worst_ang)


def test_small_lateral_swings_under_a_still_trolley_are_a_compound_pendulum():
    # A trolley of 1000 t barely moves: the rider's reaction on it is 1e-4 of its weight, and
    # the coupling shifts the rider's frequency by about that (1e-4; 100 t: 4e-4).
    lp, k, g = 1.0, 0.3, 9.81
    p = Params({**LEVEL, 'trolley.mass': 1e6, 'initial.lateral_angle': 0.01})
    sim = Simulator(p)
    ts, phis = [], []
    for i in range(1, 2001):
        sim.step_to(i * 0.005)
        ts.append(sim.t)
        phis.append(sim.y[8])
    phis = np.array(phis)
    ups = [ts[i] - phis[i] * (ts[i] - ts[i - 1]) / (phis[i] - phis[i - 1])
           for i in range(1, len(ts)) if phis[i - 1] < 0.0 <= phis[i]]
    period = (ups[-1] - ups[0]) / (len(ups) - 1)
    expected = 2.0 * math.pi / math.sqrt(g * lp / (lp * lp + k * k))
    assert len(ups) >= 4
    assert period == pytest.approx(expected, rel=2e-4)


def test_a_steady_crosswind_tilts_the_hanger_and_the_cable_by_atan_f_over_w():
    # Held at rest: viscous damping on the trolley; the rider starts at the expected tilt.
    # The rider's swing is damped by the drag itself (rho CdA V = 19 N s/m, 8 s), the trolley's
    # by 300 N s/m (about critical on the cable's lateral stiffness).
    v, side, rho, m, mt, g = 8.0, 2.0, 1.2, 80.0, 5.0, 9.81
    force = 0.5 * rho * side * v * v
    p = Params({**LEVEL, 'wind.speed': v, 'wind.direction': 90.0,
                'resistance.side_drag_area': side, 'resistance.viscous': 300.0,
                'initial.lateral_angle': math.atan(force / (m * g))})
    sim = Simulator(p)
    for i in range(1, 121):
        sim.step_to(i * 1.0)
    y = sim.y
    assert math.hypot(y[3], y[9]) < 1e-6 and abs(y[10]) < 1e-6      # at rest
    assert y[8] == pytest.approx(math.atan(force / (m * g)), abs=1e-6)   # the hanger
    # The cable: the trolley hangs in the plane of the chord and the resultant load, so its
    # lateral offset over its depth below the chord is F / W, W the whole weight.
    depth = y[1] - y[0] * p['cable.height_difference'] / p['cable.span']
    assert math.atan2(y[7], depth) == pytest.approx(math.atan(force / ((m + mt) * g)),
                                                    abs=1e-6)


def test_energy_balance_with_wind_gusts_turbulence_and_devices_over_60_s():
    p = scenario('zipline', arrestor__enabled=True, arrestor__position=550.0,
                 **{'wind.speed': 6.0, 'wind.direction': 120.0, 'wind.gust': 'eog',
                    'wind.gust_time': 20.0, 'wind.gust_direction': 90.0,
                    'wind.turbulence_intensity': 0.15, 'resistance.side_drag_area': 0.7,
                    'integrator.rtol': 1e-10})
    sim = Simulator(p)
    assert sim.lateral
    worst = worst_energy_residual(sim, 6000, 0.01)
    s = sim.summary()
    assert s['devices']['arrest']['work_j'] > 100.0 and s['lateral_swing_max_rad'] > 0.05
    assert worst / s['energy_scale_j'] < 1e-7


@pytest.mark.parametrize('name, stop', [('zipline', False), ('zipline_arrest_failed', False),
                                        ('paper_long_pendulum', True)])
def test_with_nothing_across_the_line_the_3d_model_is_the_planar_one(name, stop):
    # (The paper's pendulum up to its arrival: beyond, the rider loops around the support, a
    # motion so sensitive that rounding alone parts two runs by 1e-8 within the minute.)
    # Stepped in ticks, as the node steps: the open-loop path's long steps let the two
    # models' different rounding grow to a few 1e-9 by the end of a hard arrest.
    planar = Run(scenario(name, sim__stop_on_arrival=stop)).run_to_end(ticks=True).summary()
    lateral = Run(scenario(name, model__lateral='on',
                           sim__stop_on_arrival=stop)).run_to_end(ticks=True).summary()
    assert lateral['lateral_model'] and not planar['lateral_model']
    for key in ('max_speed_kmh', 'rider_max_speed_kmh', 'max_tension_n', 'final_position_m',
                'theta_max_rad', 'theta_min_rad', 'rider_peak_acceleration_g',
                'dissipated_work_j'):
        assert lateral[key] == pytest.approx(planar[key], rel=1e-9, abs=1e-9), key
    assert lateral['lateral_swing_max_rad'] == 0.0


def test_a_heavy_cable_in_a_steady_crosswind_blows_out_by_atan_q_over_w():
    # A cable under a load of one direction hangs in the plane of its chord and that
    # direction (an overhead line's blowout angle atan(q / w)). With the rider's drag chosen
    # so that the load at the trolley has the same direction, the whole line lies in that
    # plane: the trolley's offset over its depth below the chord is q / w, the hanger tilts by
    # atan(F / (m g)), and the anchors carry the whole load, the cable's included.
    v, rho, cd, d, mu, m, mt, g = 8.0, 1.2, 1.2, 0.02, 0.5, 80.0, 5.0, 9.81
    q, w = 0.5 * rho * cd * d * v * v, mu * g
    force = q / w * (m + mt) * g
    p = Params({**LEVEL, 'cable.mass_per_length': mu, 'cable.diameter': d,
                'cable.drag_coefficient': cd, 'wind.speed': v, 'wind.direction': 90.0,
                'resistance.side_drag_area': force / (0.5 * rho * v * v),
                'resistance.viscous': 300.0, 'initial.lateral_angle': math.atan(force / (m * g))})
    sim = Simulator(p)
    assert wind.cable_load(p) == pytest.approx(q)
    for i in range(1, 151):
        sim.step_to(i * 1.0)
    y = sim.y
    assert math.hypot(y[3], y[9]) < 1e-6 and abs(y[10]) < 1e-6      # at rest
    assert y[8] == pytest.approx(math.atan(force / (m * g)), abs=1e-6)   # the hanger
    assert math.atan2(y[7], y[1]) == pytest.approx(math.atan(q / w), abs=1e-6)
    a_force, b_force = sim.anchor_forces()
    length = sim.summary()['cable_length_m']
    assert a_force[1] + b_force[1] == pytest.approx(q * length + force, rel=1e-6)
    assert a_force[2] + b_force[2] == pytest.approx(-(w * length + (m + mt) * g), rel=1e-6)
    # The shape: every point of both segments lies in the tilted plane through the chord.
    pts = sim.cable_shape(20)
    assert np.allclose(pts[:, 1] * w, -pts[:, 2] * q, atol=1e-6)
    assert abs(pts[20, 1]) > 1.0


def test_a_heavy_cable_line_in_a_crosswind_keeps_its_energy_balance_and_its_planar_limit():
    # The shipped 12 mm rope in a crosswind with a gust, the rope's own wind load and the
    # arrest device: E + W (the load's potential included) holds over the ride; with nothing
    # across the line the 3D model is the planar catenary within 1e-9.
    p = scenario('real_12mm_rope', wind__speed=8.0, wind__direction=75.0, wind__gust='eog',
                 wind__gust_time=20.0, wind__gust_direction=90.0, cable__diameter=0.012,
                 integrator__rtol=1e-10)
    sim = Simulator(p)
    assert sim.lateral and sim.cable_has_weight
    worst = worst_energy_residual(sim, 600, 0.1)
    s = sim.summary()
    assert s['trolley_lateral_offset_max_m'] > 1.0
    assert s['devices']['arrest']['work_j'] > 100.0
    assert worst / s['energy_scale_j'] < 1e-7
    planar = Run(scenario('real_12mm_rope', sim__duration=40.0)).run_to_end()
    on = Run(scenario('real_12mm_rope', sim__duration=40.0, model__lateral='on')).run_to_end()
    assert on.sim.lateral and not planar.sim.lateral
    for i in range(7):
        assert on.sim.y[i] == pytest.approx(planar.sim.y[i], abs=1e-9 * max(1.0, abs(
            planar.sim.y[i])))


def test_the_gust_is_iecs_extreme_operating_gust():
    p = Params({**LEVEL, 'wind.speed': 10.0, 'wind.gust': 'eog', 'wind.gust_time': 5.0,
                'wind.turbulence_class': 'A'})
    block = wind.block(p)
    vg = 3.3 * 0.16 * (0.75 * 10.0 + 5.6)   # IEC 61400-1: 3.3 sigma_1, sigma_1 = I (0.75 V + b)
    assert wind.gust_speed(p) == pytest.approx(vg)
    big_p = np.concatenate((np.zeros(3), block))
    for tau in (0.0, 2.0, 5.25, 8.0, 10.5):
        expected = 10.0 - 0.37 * vg * math.sin(3 * math.pi * tau / 10.5) * (
            1 - math.cos(2 * math.pi * tau / 10.5))
        assert wind.wind_at(5.0 + tau, big_p, 3)[0] == pytest.approx(expected, abs=1e-12)
    assert wind.wind_at(4.0, big_p, 3)[0] == 10.0 and wind.wind_at(16.0, big_p, 3)[0] == 10.0


def test_turbulence_has_the_kaimal_spectrum_and_its_variance():
    p = Params({**LEVEL, 'wind.speed': 10.0, 'wind.turbulence_intensity': 0.2,
                'sim.duration': 3000.0, 'wind.turbulence_seed': 3})
    series = wind.turbulence(p)
    sigma = 0.2 * 10.0
    # The variance of the series is the spectrum's integral up to the sampling's Nyquist.
    length = p['wind.turbulence_length']
    freq = np.linspace(1.0 / 3000.0, 0.5 / wind.TURBULENCE_DT, 200000)
    psd = 4 * sigma ** 2 * (length / 10) / (1 + 6 * freq * length / 10) ** (5 / 3)
    assert np.var(series[:, 0]) == pytest.approx(np.trapezoid(psd, freq), rel=0.1)
    assert np.var(series[:, 1]) == pytest.approx(0.64 * sigma ** 2, rel=0.15)
    # The -5/3 slope of the inertial range, by Welch's estimate.
    f, s = welch(series[:, 0], fs=1.0 / wind.TURBULENCE_DT, nperseg=4096)
    band = (f > 0.5) & (f < 5.0)
    slope = np.polyfit(np.log(f[band]), np.log(s[band]), 1)[0]
    assert slope == pytest.approx(-5.0 / 3.0, abs=0.1)
    # Seeded: the same seed gives the same wind, another seed another.
    assert np.array_equal(series, wind.turbulence(p))
    assert not np.array_equal(series, wind.turbulence(p.replace({'wind.turbulence_seed': 4})))


def test_obstacle_clearance_and_the_clearance_envelope_follow_the_trajectory():
    # A tree beside the line in a crosswind that blows the rider toward it: the clearance is
    # the distance from the rider's centre of mass to the box, less the rider's reach, at its
    # least over the ride; checked against the tick samples of the trajectory.
    values = {'wind.speed': 8.0, 'wind.direction': 90.0, 'resistance.side_drag_area': 0.7,
              'obstacle1.enabled': True, 'obstacle1.x': 300.0, 'obstacle1.y': 4.0,
              'obstacle1.z': -40.0, 'obstacle1.size_x': 2.0, 'obstacle1.size_y': 2.0,
              'obstacle1.size_z': 30.0, 'sim.duration': 40.0}
    p = scenario('zipline', **{k.replace('.', '__'): v for k, v in values.items()})
    sim = Simulator(p)
    best, bins = math.inf, {}
    span = p['cable.span']
    for i in range(1, 4001):
        sim.step_to(i * 0.01)
        x, y, z = sim.state.world().body_position
        d = [max(abs(x - 300.0) - 1.0, 0.0), max(abs(y - 4.0) - 1.0, 0.0),
             max(abs(z + 40.0) - 15.0, 0.0)]
        best = min(best, math.sqrt(sum(c * c for c in d)) - 0.5)
        b = int(x / span * 120)
        lo, hi = bins.get(b, (math.inf, -math.inf))
        bins[b] = (min(lo, y), max(hi, y))
    s = sim.summary()
    assert s['clearance_min_m'] == pytest.approx(best, abs=2e-3)
    assert s['obstacles']['obstacle1']['at_x_m'] == pytest.approx(300.0, abs=3.0)
    assert 'clearance' in s['criteria']
    env = sim.clearance_envelope()
    width = span / 120
    for x, y_max in zip(env['x_m'], env['y_max_m'], strict=True):
        b = int(x / width)
        if b in bins:  # the integrator sees more points than the ticks: at least as far out
            assert y_max >= bins[b][1] - 1e-9
            assert y_max == pytest.approx(bins[b][1], abs=0.02)


def test_a_recorded_3d_run_reads_back_its_lateral_figures_and_energy_balance(tmp_path):
    # The analysis of a recording (slide_sim report, Python) rebuilds the 3D state from the
    # poses and twists: its lateral figures are the run's own at the ticks, its energy balance
    # closes with the lateral kinetic energy and the wind's work (read as a planar file, the
    # same recording leaves about a third of the energy unaccounted for).
    from slide_sim.analysis.load import load
    from slide_sim.recording.headless import record_run
    p = scenario('zipline', wind__speed=8.0, wind__direction=90.0,
                 resistance__side_drag_area=0.7, wind__gust='eog', wind__gust_time=12.0,
                 wind__gust_direction=90.0, sim__duration=30.0)
    path = str(tmp_path / 'cross.mcap')
    result = record_run(p, path)
    assert result.recording_error is None
    ride = result.run.summary()
    s = load(path).summary
    for key in ('lateral_swing_max_rad', 'rider_lateral_offset_max_m',
                'trolley_lateral_offset_max_m'):
        assert s[key] == pytest.approx(ride[key], rel=2e-3), key
        assert s[key] > 0.05, key
    assert s['rider_max_speed_kmh'] == pytest.approx(ride['rider_max_speed_kmh'], rel=1e-3)
    assert s['energy_balance_rel'] < 1e-4
    # The wind the rider met is recorded: the gust on the 8 m/s crosswind, V_gust 0.37-scaled.
    assert 8.5 < s['wind_max_mps'] < 8.0 + 0.37 * 2 * wind.gust_speed(p) + 1e-9


def test_simulate_writes_the_clearance_envelope_table_and_plot(tmp_path):
    # `slide_sim simulate --clearance DIR`: the table is the core's envelope (the rider's
    # centre of mass, bins of x), the plot is written, a file in place of the folder is
    # refused before anything runs.
    folder = tmp_path / 'env'
    sets = ['wind.speed=8', 'wind.direction=90', 'sim.duration=30']
    cmd = [os.path.join(bin_dir(), 'slide_sim'), 'simulate', 'zipline', '--json',
           '--clearance', str(folder)] + [a for s in sets for a in ('--set', s)]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    assert summary['clearance_files'] == [str(folder / 'clearance.csv'),
                                          str(folder / 'clearance.png')]
    with open(folder / 'clearance.csv') as stream:
        rows = list(csv.DictReader(stream))
    p = scenario('zipline', wind__speed=8.0, wind__direction=90.0, sim__duration=30.0)
    env = Run(p).run_to_end().sim.clearance_envelope()
    assert len(rows) == len(env['x_m']) > 50
    for row, x, y_max, z_min in zip(rows, env['x_m'], env['y_max_m'], env['z_min_m'],
                                    strict=True):
        assert float(row['x_m']) == pytest.approx(x, abs=1e-4)
        assert float(row['y_max_m']) == pytest.approx(y_max, abs=1e-4)
        assert float(row['z_min_m']) == pytest.approx(z_min, abs=1e-4)
    assert max(float(r['y_max_m']) for r in rows) == pytest.approx(
        summary['rider_lateral_offset_max_m'], abs=1e-3)
    assert (folder / 'clearance.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    blocker = tmp_path / 'a_file'
    blocker.write_text('x')
    bad = subprocess.run(cmd[:4] + ['--clearance', str(blocker)], capture_output=True,
                         text=True, timeout=240)
    assert bad.returncode == 2 and '--clearance' in bad.stderr
    assert 'Traceback' not in bad.stderr


def test_the_cable_markers_swing_out_with_the_trolley():
    # The massless cable is two straight segments from the supports to the trolley, also
    # when the crosswind has pushed the trolley off the vertical plane (the markers of /tf's
    # swung cable).
    p = scenario('zipline', wind__speed=10.0, wind__direction=90.0, **MASSLESS)
    sim = Simulator(p)
    sim.step_to(20.0)
    n = 16
    pts = sim.cable_shape(n)
    trolley = sim.state.world().trolley_position
    assert abs(trolley[1]) > 0.3
    assert np.allclose(pts[n], trolley, atol=1e-9)
    assert np.allclose(pts[0], (0.0, 0.0, 0.0))
    assert np.allclose(pts[-1], (p['cable.span'], 0.0, -p['cable.height_difference']))
    assert np.allclose(pts[n // 2], 0.5 * np.asarray(trolley), atol=1e-9)


def test_a_head_or_tailwind_by_direction_stays_planar_and_a_live_crosswind_needs_the_3d_model():
    # 180 degrees is a headwind: no residue of sin(pi) across the line, so the planar model
    # (and a cable with weight) keeps running; it equals the along-line wind of the paper's
    # resistance.wind_speed to the bit.
    by_direction = Run(scenario('zipline', wind__speed=6.0, wind__direction=180.0,
                                sim__duration=20.0)).run_to_end()
    along = Run(scenario('zipline', resistance__wind_speed=-6.0,
                         sim__duration=20.0)).run_to_end()
    assert not by_direction.sim.lateral
    assert by_direction.summary()['final_position_m'] == along.summary()['final_position_m']
    heavy = scenario('real_12mm_rope', wind__speed=5.0, wind__direction=-360.0)
    assert not Run(heavy).sim.lateral
    # A live crosswind on a run that started planar is refused with what to do instead.
    run = Run(scenario('zipline', sim__duration=5.0))
    with pytest.raises(ParameterError, match='model.lateral = on and reset'):
        run.set_parameters({'wind.speed': 6.0, 'wind.direction': 90.0})
    run.set_parameters({'wind.speed': 6.0})       # along the line: live as before


def test_the_text_summary_names_the_lateral_figures_of_a_3d_run_only():
    from slide_sim import summary_text
    planar = Run(scenario('zipline', sim__duration=5.0)).run_to_end().summary()
    cross = Run(scenario('zipline', sim__duration=5.0, wind__speed=6.0,
                         wind__direction=90.0)).run_to_end().summary()
    tree = Run(scenario('zipline', sim__duration=5.0, wind__speed=6.0, wind__direction=90.0,
                        obstacle1__enabled=True, obstacle1__x=50.0,
                        obstacle1__y=5.0)).run_to_end().summary()
    assert 'across the line' not in summary_text.table(planar)
    assert 'across the line' in summary_text.table(cross)
    assert 'rider max offset across the line' in summary_text.line({**cross, 'wall_time_s': 1.0})
    assert 'obstacle' not in summary_text.table(cross)
    assert 'least clearance to an obstacle' in summary_text.table(tree)
