"""The figures a designer signs with: the rider's accelerometer, the swing, a stranded rider.

The accelerometer is checked against physics outside the code: a rider hanging at rest reads
g in z and nothing else; a point mass on a massless hanger without air resistance feels only
the hanger's pull, along the hanger, so it reads 0 in x and y at every instant while z
varies (in the plane and in 3D). A stranded rider is checked against the loaded line's low
point, where it settles: the least energy of the line at rest (the static solve of the paper's
(12)-(13b) at each position), which on an elastic cable is where the two segments pull at equal
angles (checked against that closed condition).
"""

import math

from conftest import scenario
import pytest

from slide_sim import summary_text
from slide_sim.core.devices import DEVICE_NAMES
from slide_sim.core.initial_conditions import solve_initial
from slide_sim.core.run import Run
from slide_sim.core.simulator import rest_point
from slide_sim.core.units import STANDARD_GRAVITY


def _ride(params, duration):
    return Run(params.replace({'sim.duration': duration})).run_to_end().summary()


@pytest.mark.parametrize('rope', [True, False])
def test_a_rider_hanging_at_rest_reads_one_g_up_the_body(rope):
    # The default line without its devices (they act near its low point), on its rope or on
    # a massless cable: the rider put at the loaded line's rest point, hanging straight down,
    # stays there.
    params = scenario('zipline', initial__angle=0.0)
    params = params.replace({f'{d}.enabled': False for d in DEVICE_NAMES})
    if not rope:
        params = params.replace({'cable.mass_per_length': 0.0, 'cable.install_sag_ratio': 0.0,
                                 'cable.length': 603.2})
    low = rest_point(params, tolerance=1e-7)
    if not rope:
        # The elastic string's rest point: its two segments make equal angles with the
        # horizontal (the pulley's classic condition).
        f0, _ = solve_initial(params.replace({'initial.position': low}))
        l1, l2 = math.hypot(low, f0), math.hypot(params['cable.span'] - low,
                                                 f0 - params['cable.height_difference'])
        assert low / l1 == pytest.approx((params['cable.span'] - low) / l2, abs=1e-8)
    s = _ride(params.replace({'initial.position': low}), 10.0)
    one_g = params['gravity'] / STANDARD_GRAVITY
    for side in ('min', 'max'):
        assert s[f'rider_accel_z_{side}_g'] == pytest.approx(one_g, abs=1e-6)
        assert s[f'rider_accel_x_{side}_g'] == pytest.approx(0.0, abs=1e-6)
        assert s[f'rider_accel_y_{side}_g'] == 0.0
    assert f'{s["rider_accel_z_max_g"]:.2f}' == '1.00'


@pytest.mark.parametrize('lateral', [0.0, 0.3])
def test_a_point_mass_without_drag_feels_only_its_hanger(lateral):
    # The paper's line, no resistance; a point mass (k = 0) on a 1 m hanger under a trolley.
    params = scenario('paper_short_pendulum', initial__angle=0.4, body__radius_of_gyration=0.0,
                      trolley__mass=5.0, initial__lateral_angle=lateral)
    s = _ride(params, 20.0)
    for axis in 'xy':
        assert abs(s[f'rider_accel_{axis}_min_g']) < 1e-6
        assert abs(s[f'rider_accel_{axis}_max_g']) < 1e-6
    assert s['rider_accel_z_max_g'] - s['rider_accel_z_min_g'] > 0.1
    assert s['lateral_model'] == (lateral != 0.0)


def test_a_rider_with_drag_in_a_crosswind_reads_sideways():
    s = _ride(scenario('zipline', wind__speed=10.0, wind__direction=90.0), 20.0)
    assert s['lateral_model']
    assert max(abs(s['rider_accel_y_min_g']), abs(s['rider_accel_y_max_g'])) > 1e-3
    assert 'lateral_swing' in s['criteria'] and 'rider_lateral_offset' in s['criteria']


def test_the_swing_along_the_line_is_judged():
    ok = _ride(scenario('zipline'), 60.0)
    assert ok['swing_angle_max_rad'] == max(abs(ok['theta_min_rad']), abs(ok['theta_max_rad']))
    assert ok['criteria']['swing_angle']['pass']
    # The EAD's catch on the massless line (the shipped line before its rope: a faster entry)
    # swings the rider up to 84 degrees.
    caught = _ride(scenario('zipline_arrest_failed', cable__mass_per_length=0.0,
                            cable__install_sag_ratio=0.0, cable__length=603.2), 60.0)
    assert caught['swing_angle_max_rad'] > 1.4
    assert 'swing_angle' in caught['criteria_failed']
    assert 'rider max swing along the line' in summary_text.table(caught)


def test_a_rider_who_stops_short_is_stranded():
    # A light rider in a strong headwind stops short of the landing zone.
    params = scenario('zipline', body__mass=40.0, resistance__wind_speed=-10.0)
    s = _ride(params, 300.0)
    stranded = s['stranded']
    assert stranded['position_m'] is not None and stranded['time_s'] is not None
    assert stranded['position_m'] == s['rest_position_m'] < params['landing.start']
    assert stranded['furthest_m'] < params['landing.start']
    assert stranded['distance_to_lower_support_m'] == pytest.approx(
        params['cable.span'] - stranded['position_m'])
    # Where it settles once the wind drops: the loaded line's rest point.
    assert stranded['low_point_m'] == pytest.approx(rest_point(params), abs=1e-2)
    assert 'reaches_landing_zone' in s['criteria_failed']
    assert s['criteria']['reaches_landing_zone']['value'] == stranded['position_m']
    assert 'stranded at' in summary_text.table(s)
    # A rider who arrives is not stranded.
    assert _ride(scenario('zipline'), 60.0)['stranded']['position_m'] is None


def test_an_arrival_speed_of_a_rider_who_never_arrives_fails():
    params = scenario('paper_long_mass', resistance__drag_area=0.5,
                      resistance__wind_speed=-8.0, body__mass=40.0)
    s = _ride(params, 300.0)
    assert s['arrival_time_s'] is None
    assert s['criteria']['arrival_speed']['value'] is None
    assert not s['criteria']['arrival_speed']['pass']
    assert 'reaches_platform' in s['criteria_failed']
    assert s['stranded']['position_m'] is not None


def test_a_massless_line_says_its_loads_leave_out_the_rope():
    light = _ride(scenario('paper_long_pendulum'), 2.0)
    assert light['cable_model'] == 'massless cable: rope weight not included'
    assert 'rope weight not included' in summary_text.table(light)
    heavy = _ride(scenario('zipline'), 2.0)
    assert heavy['cable_model'] == 'heavy cable: rope weight included'
