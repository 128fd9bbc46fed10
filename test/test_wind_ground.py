"""The rope's load in a gusty crosswind, the ground under the line and the wind limit's reasons.

Each reference is computed here from its closed form, without the core's code: the EOG's
shape from IEC 61400-1's formula, the blowout of a taut rope under a uniform lateral load
(``atan(q / w)``, the anchors carrying the whole load), and the feet's height above a ground
profile from a tick-sampled trajectory.
"""

import math

from conftest import scenario
import numpy as np
import pandas as pd
import pytest
from scipy.optimize import minimize_scalar

from slide_sim.campaign import wind_limit
from slide_sim.core import wind
from slide_sim.core.params import ParameterError, Params
from slide_sim.core.run import Run
from slide_sim.core.simulator import Simulator

LEVEL = {'cable.span': 200.0, 'cable.height_difference': 0.0, 'cable.length': 200.5,
         'cable.axial_stiffness': 6e6, 'body.mass': 80.0, 'body.pendulum_length': 1.0,
         'body.radius_of_gyration': 0.3, 'trolley.mass': 5.0, 'initial.position': 100.0,
         'resistance.drag_area': 0.5, 'resistance.air_density': 1.2, 'integrator.rtol': 1e-10}
RHO, CD, D, MU, G = 1.2, 1.2, 0.02, 0.5, 9.81


def iec_shape(u):
    """IEC 61400-1 ed. 3 (6.3.2.2): V(t) = V - 0.37 V_gust sin(3 pi u) (1 - cos 2 pi u)."""
    return -0.37 * math.sin(3 * math.pi * u) * (1 - math.cos(2 * math.pi * u))


def gust_speed_class_b(v):
    return 3.3 * 0.14 * (0.75 * v + 5.6)   # V_gust = 3.3 sigma_1, sigma_1 = I_ref (0.75 V + b)


def heavy(v, gust_direction, **more):
    return {**LEVEL, 'cable.mass_per_length': MU, 'cable.diameter': D,
            'cable.drag_coefficient': CD, 'wind.speed': v, 'wind.direction': 90.0,
            'wind.gust': 'eog', 'wind.gust_direction': gust_direction,
            'wind.turbulence_class': 'B', **more}


def test_the_ropes_crosswind_load_is_the_eogs_strongest_across_wind():
    # Gust along the mean wind: its peak, V + 0.74 V_gust, loads the rope.
    v = 8.0
    vg = gust_speed_class_b(v)
    peak = max(iec_shape(u) for u in np.linspace(0, 1, 10001))
    assert peak == pytest.approx(0.74)
    q = 0.5 * RHO * CD * D * (v + peak * vg) ** 2
    assert wind.cable_load(Params(heavy(v, 90.0))) == pytest.approx(q, rel=1e-12)
    # Gust against the mean wind: its dip (about -0.27) adds to the mean, and that is larger.
    dip = minimize_scalar(iec_shape, bounds=(0.0, 0.5), method='bounded',
                          options={'xatol': 1e-12}).fun
    assert dip == pytest.approx(-0.27, abs=0.005)
    q_against = 0.5 * RHO * CD * D * (v - dip * vg) ** 2
    assert wind.cable_load(Params(heavy(v, 270.0))) == pytest.approx(q_against, rel=1e-9)
    # No gust: the mean wind alone; a gust along the line adds nothing across.
    mean_only = 0.5 * RHO * CD * D * v * v
    assert wind.cable_load(Params({**heavy(v, 90.0), 'wind.gust': 'none'})) == pytest.approx(
        mean_only)
    assert wind.cable_load(Params(heavy(v, 0.0))) == pytest.approx(mean_only)


def test_a_rope_in_a_gusty_crosswind_blows_out_by_atan_of_the_gust_peaks_load_over_w():
    # Before the gust reaches the rider (it comes at t = 1000 s), the rope already carries the
    # gust's peak quasi-statically: at rest the trolley's offset over its depth below the
    # chord is q_peak / w (the blowout of a taut rope under a uniform lateral load) and the
    # anchors carry q_peak L + F across. The rider's side area is chosen so that the load at
    # the trolley has the rope's load's direction, as in a uniformly loaded rope.
    v = 8.0
    vg = gust_speed_class_b(v)
    q = 0.5 * RHO * CD * D * (v + 0.74 * vg) ** 2
    w, m, mt = MU * G, 80.0, 5.0
    force = q / w * (m + mt) * G
    p = Params(heavy(v, 90.0, **{'wind.gust_time': 1000.0,
                                 'resistance.side_drag_area': force / (0.5 * RHO * v * v),
                                 'resistance.viscous': 300.0,
                                 'initial.lateral_angle': math.atan(force / (m * G))}))
    sim = Simulator(p)
    for i in range(1, 151):
        sim.step_to(i * 1.0)
    y = sim.y
    assert math.hypot(y[3], y[9]) < 1e-6                                 # at rest
    assert math.atan2(y[7], y[1]) == pytest.approx(math.atan(q / w), abs=1e-6)
    a_force, b_force = sim.anchor_forces()
    length = sim.summary()['cable_length_m']
    assert a_force[1] + b_force[1] == pytest.approx(q * length + force, rel=1e-6)
    # Against the mean wind's load alone, the blowout is markedly larger (not a rounding).
    assert math.atan(q / w) - math.atan(0.5 * RHO * CD * D * v * v / w) > 0.2


GROUND = '0 -30; 100 -36; 150 -27; 200 -40'   # a knoll at x = 150 m under a level 200 m line


def ground_z(x):
    xs, zs = zip(*[tuple(map(float, p.split())) for p in GROUND.split(';')], strict=True)
    return np.interp(x, xs, zs)


def test_the_ground_clearance_is_the_feet_above_the_ground_and_is_conservative():
    p = Params({**LEVEL, 'initial.position': 1.0, 'cable.height_difference': 10.0,
                'ground.profile': GROUND, 'body.feet_distance': 1.2})
    sim = Simulator(p)
    xs, zs = [], []
    for i in range(1, 3001):
        sim.step_to(i * 0.01)
        x, _, z = sim.state.world().body_position
        xs.append(x)
        zs.append(z)
    s = sim.summary()
    xs, zs = np.array(xs), np.array(zs)
    clear = zs - 1.2 - ground_z(xs)
    found = s['ground_clearance_min_m']
    width = 200.0 / 120
    # Never above the trajectory's own least clearance; below it by at most a bin's rise of
    # the steepest ground (0.26 per m) and the tick sampling.
    assert found <= clear.min() + 2e-3
    assert clear.min() - found < 0.26 * width + 2e-3
    assert abs(s['ground_clearance_at_x_m'] - xs[np.argmin(clear)]) < 2 * width
    assert s['criteria']['ground_clearance']['pass'] == (found >= 1.0)
    # Raise the ground by the clearance found plus 0.5 m: the criterion fails by 0.5 m (to the
    # integrator's tolerance: one stretch to 30 s steps otherwise than 3000 ticks).
    raised = '; '.join(f'{x!r} {z + found + 0.5!r}' for x, z in
                       [tuple(map(float, q.split())) for q in GROUND.split(';')])
    sim2 = Simulator(p.replace({'ground.profile': raised}))
    sim2.step_to(30.0)
    s2 = sim2.summary()
    assert s2['ground_clearance_min_m'] == pytest.approx(-0.5, abs=1e-6)
    assert s2['criteria']['ground_clearance']['pass'] is False


def test_a_level_ground_gives_the_lowest_feet_exactly():
    p = scenario('zipline', ground__profile='0 -90; 600 -90', sim__duration=40.0)
    run = Run(p)
    run.run_to_end()
    s = run.sim.summary()
    env = run.sim.clearance_envelope()
    assert s['ground_clearance_min_m'] == pytest.approx(
        min(env['z_min_m']) - p['body.feet_distance'] + 90.0, abs=1e-12)
    assert 'ground_clearance' in s['criteria']


@pytest.mark.parametrize('profile', ['0 -1', '0 -1; 0 -2', '0 -1; 5 x', '0 1 2; 3 4',
                                     '0 nan; 5 1'])
def test_a_bad_ground_profile_is_named(profile):
    with pytest.raises(ParameterError, match='ground.profile'):
        Params({'ground.profile': profile})


def test_the_summary_and_the_line_name_the_criterion_that_sets_each_limit():
    rows = []
    for d in (0.0, 90.0):
        for v in (0.0, 4.0, 8.0):
            swing = d == 90.0 and v >= 8.0
            rest = d == 0.0 and v >= 4.0
            rows.append({'wind.direction': d, 'wind.speed': v, 'error': '',
                         'lateral_swing': not swing, 'reaches_landing_zone': not rest,
                         'passed': not (swing or rest)})
    found = wind_limit.limits(pd.DataFrame(rows), 'wind.speed', 'wind.direction',
                              ['lateral_swing', 'reaches_landing_zone'])
    by = {x.direction_deg: x for x in found}
    assert by[0.0].as_dict()['set_by'] == 'reaches_landing_zone'
    assert by[90.0].as_dict()['set_by'] == 'lateral_swing'
    # Each criterion's own limit: what it alone would allow at that direction.
    assert by[90.0].as_dict()['by_criterion'] == {'lateral_swing': 4.0,
                                                  'reaches_landing_zone': 8.0}
    assert by[0.0].as_dict()['by_criterion'] == {'lateral_swing': 8.0,
                                                 'reaches_landing_zone': 0.0}
    text = wind_limit.line(found)
    assert '0 deg 0 m/s (reaches_landing_zone)' in text
    assert '90 deg 4 m/s (lateral_swing)' in text
    assert 'lowest 0 m/s at 0 deg, set by reaches_landing_zone' in text
