"""Physics checks that do not depend on the paper: conservation, limits, an independent model."""

import math

from conftest import scenario
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from slide_sim.core.initial_conditions import InitialConditionError, solve_initial
from slide_sim.core.params import Params
from slide_sim.core.run import run
from slide_sim.core.simulator import Simulator

# The shipped zipline line with the massless cable it had before it got its rope (603.2 m,
# EA 6 MN): for the laws of a massless cable (straight segments, eq. 12).
MASSLESS = dict(cable__mass_per_length=0.0, cable__diameter=0.0,
                cable__install_sag_ratio=0.0, cable__length=603.2, cable__axial_stiffness=6.0e6)


def _energy_run(params, duration=60.0, rate=100.0):
    energies = []
    sim = run(params, duration, rate, on_sample=lambda s: energies.append(
        s.energy() + s.dissipated_work()))
    return sim, np.array(energies)


@pytest.mark.parametrize('lp, k, mt', [
    (0.0, 0.0, 0.0),   # the paper's sliding mass
    (0.0, 0.0, 5.0),   # sliding mass with a trolley
    (1.0, 1.0, 0.0),   # the paper's pendulum (k = Lp, massless trolley)
    (1.0, 0.3, 5.0),   # a rider (k = 0.3 m) on a 5 kg trolley
    (1.0, 0.0, 5.0),   # point mass pendulum on a trolley
])
def test_energy_is_conserved_without_resistance(lp, k, mt):
    params = scenario('paper_long_mass', body__pendulum_length=lp,
                      body__radius_of_gyration=k, trolley__mass=mt)
    sim, energies = _energy_run(params)
    scale = sim.summary()['energy_scale_j']
    assert sim.summary()['arrival_time_s'] is not None  # the run includes the reflection
    assert np.max(np.abs(energies - energies[0])) / scale < 1e-7
    assert sim.dissipated_work() == 0.0


def test_energy_lost_equals_the_dissipated_work():
    params = scenario('zipline', resistance__viscous=8.0, resistance__wind_speed=-4.0,
                      brake__time_constant=0.2)
    brake = 40.0  # below the 83 N downhill pull: the rider keeps moving
    sim = Simulator(params)
    e0 = sim.energy()
    times, power = [0.0], [sim.rates()['power']]
    for _ in range(6000):
        sim.step(0.01, brake)
        times.append(sim.t)
        power.append(sim.rates()['power'])
    lost = e0 - sim.energy()
    assert lost > 1e4  # resistance did real work
    # The books balance to the integrator's accuracy ...
    assert abs(lost - sim.dissipated_work()) / lost < 1e-7
    # ... and the work equals the integral of the dissipated power, sampled independently.
    quadrature = np.trapezoid(power, times)
    assert quadrature == pytest.approx(sim.dissipated_work(), rel=2e-3)


def test_tailwind_can_add_energy():
    params = scenario('zipline', resistance__rolling=0.0, resistance__wind_speed=30.0)
    sim = run(params, 5.0, 100.0)
    assert sim.dissipated_work() < 0.0  # a 30 m/s tailwind pushes the slow rider


def paper_five_state(t, z, span, h, length, ea, m, g):
    """Evaluate the paper's eq. (10), corrected as in docs/model.md: T is a state."""
    a, f, u, v, tension = z
    l1 = math.hypot(a, f)
    l2 = math.hypot(span - a, f - h)
    du = tension / m * ((span - a) / l2 - a / l1)
    dv = g - tension / m * (f / l1 + (f - h) / l2)
    dl1 = (a * u + f * v) / l1
    dl2 = ((a - span) * u + (f - h) * v) / l2
    return [u, v, du, dv, ea / length * (dl1 + dl2)]


@pytest.mark.parametrize('name', ['paper_long_mass', 'paper_short_mass'])
def test_algebraic_tension_equals_the_papers_five_state_form_while_taut(name):
    params = scenario(name)
    f0, t0 = solve_initial(params)
    rows = []
    run(params, 20.0, 100.0, on_sample=lambda s: rows.append(
        (s.t, s.state.a, s.state.f, s.tension)))
    rows = np.array(rows)
    assert np.all(rows[:, 3] > 0.0)  # taut throughout: the two forms must agree
    args = (600.0, 60.0, params['cable.length'], params['cable.axial_stiffness'],
            params['body.mass'], params['gravity'])
    ref = solve_ivp(paper_five_state, (0.0, 20.0), [params['initial.position'], f0, 0, 0, t0],
                    method='DOP853', rtol=1e-11, atol=1e-9, t_eval=rows[:, 0], args=args)
    assert ref.success
    assert np.max(np.abs(ref.y[0] - rows[:, 1])) < 1e-5
    assert np.max(np.abs(ref.y[1] - rows[:, 2])) < 1e-5
    assert np.max(np.abs(ref.y[4] - rows[:, 3])) / np.max(rows[:, 3]) < 1e-6


def test_stiff_cable_path_lies_on_the_ellipse():
    ea = 1e11
    params = scenario('paper_long_mass', cable__axial_stiffness=ea)
    rows = []
    run(params, 20.0, 100.0, on_sample=lambda s: rows.append((s.state.a, s.state.f)))
    a, f = np.array(rows).T
    total = np.hypot(a, f) + np.hypot(600.0 - a, f - 60.0)
    # Foci A and B, L1 + L2 = L: within 3e-4 m, 5e-7 of L (the stretch T L / EA with the
    # paper's EA = 6e6 N is about 1 m).
    assert np.max(np.abs(total - params['cable.length'])) < 3e-4
    assert a[-1] > 300.0  # it did travel


@pytest.mark.parametrize('lp, k, mt', [(0.0, 0.0, 0.0), (1.0, 0.3, 5.0)])
def test_heavy_damping_settles_at_the_analytic_equilibrium(lp, k, mt):
    # Inextensible limit: both segments make the same angle alpha with cos(alpha) = l / L.
    # Near the bottom the path is an ellipse arc of radius A^2/B ~ 11.7 km, a pendulum with
    # omega ~ sqrt(g / 11.7 km) ~ 0.03 rad/s; damping near critical (2 m omega) settles fastest.
    params = scenario('paper_long_mass', cable__axial_stiffness=1e10,
                      resistance__viscous=10.0, body__pendulum_length=lp,
                      body__radius_of_gyration=k, trolley__mass=mt)
    sim = run(params, 1500.0, 20.0)
    a, f = sim.state.a, sim.state.f
    cos1 = a / math.hypot(a, f)
    cos2 = (600.0 - a) / math.hypot(600.0 - a, f - 60.0)
    assert sim.state.speed < 1e-5
    assert cos1 == pytest.approx(cos2, abs=1e-9)
    # The elastic stretch T L / EA (< 1e-3 m) shifts cos(alpha) by less than 2e-6.
    assert cos1 == pytest.approx(600.0 / 603.2, abs=3e-6)


def test_initial_conditions_solve_the_papers_equations():
    for name, massless in (('paper_long_mass', {}), ('paper_short_mass', {}),
                           ('zipline', MASSLESS)):
        p = scenario(name, **massless)
        f0, t0 = solve_initial(p)
        a0, span, h, length, ea = (p['initial.position'], p['cable.span'],
                                   p['cable.height_difference'], p['cable.length'],
                                   p['cable.axial_stiffness'])
        l1, l2 = math.hypot(a0, f0), math.hypot(span - a0, f0 - h)
        weight = (p['body.mass'] + p['trolley.mass']) * p['gravity']
        assert t0 > 0.0
        assert l1 + l2 - length - t0 * length / ea == pytest.approx(0.0, abs=1e-9)  # (12)
        assert weight - t0 * f0 / l1 - t0 * (f0 - h) / l2 == pytest.approx(0.0, abs=1e-6)


@pytest.mark.parametrize('name, mass, has_compression_root', [
    ('paper_short_mass', 150.0, False),  # shorter than the chord: only tension (paper Fig. 2b)
    ('paper_long_mass', 150.0, False),
    ('paper_long_mass', 1.0, True),      # a light body on a slack cable: compression root too
])
def test_the_solver_returns_the_one_tension_root(name, mass, has_compression_root):
    from scipy.optimize import fsolve

    p = scenario(name, body__mass=mass, initial__position=300.0)
    a0, span, h, length, ea = (p['initial.position'], 600.0, 60.0, p['cable.length'],
                               p['cable.axial_stiffness'])
    w = p['body.mass'] * p['gravity']

    def eqs(x):
        f, t = x
        l1, l2 = math.hypot(a0, f), math.hypot(span - a0, f - h)
        return [l1 + l2 - length - t * length / ea, w - t * f / l1 - t * (f - h) / l2]

    found = set()
    for f_start in np.linspace(-40.0, 80.0, 61):
        for t_start in (-3000.0, -30.0, 30.0, 3000.0):
            x, _, ok, _ = fsolve(eqs, [f_start, t_start], full_output=True, xtol=1e-12)
            if ok == 1 and max(abs(v) for v in eqs(x)) < 1e-6:
                found.add((round(float(x[0]), 4), round(float(x[1]), 3)))
    tension_roots = {r for r in found if r[1] > 0}
    assert len(tension_roots) == 1, found
    f0, t0 = solve_initial(p)
    (f_ref, t_ref), = tension_roots
    assert f0 == pytest.approx(f_ref, abs=1e-3) and t0 == pytest.approx(t_ref, rel=1e-4)
    assert any(r[1] < 0 for r in found) == has_compression_root, found


def test_brake_slows_and_follows_its_lag():
    params = scenario('zipline', brake__time_constant=0.5)
    free = run(params, 20.0, 100.0)
    braked = run(params, 20.0, 100.0, brake=lambda t, s: 400.0)
    assert braked.state.a < free.state.a - 50.0
    sim = Simulator(params)
    sim.step(0.5, 1000.0)
    assert sim.brake_force == pytest.approx(1000.0 * (1.0 - math.exp(-1.0)), rel=1e-12)
    before = sim.brake_force
    sim.step(0.01, 1e9)  # clamped to brake.max_force: the lag runs toward 3000 N, not 1e9 N
    target = params['brake.max_force']
    assert target == 3000.0
    expected = target + (before - target) * math.exp(-0.01 / 0.5)  # first-order lag, exact
    assert sim.brake_force == pytest.approx(expected, rel=1e-12)
    unclamped = 1e9 + (before - 1e9) * math.exp(-0.01 / 0.5)
    assert abs(sim.brake_force - unclamped) > 1e6


@pytest.mark.parametrize('bad', [math.nan, math.inf, -1.0])
def test_invalid_brake_command_is_refused_and_leaves_the_state(bad):
    sim = Simulator(Params())
    before = sim.state.as_dict()
    with pytest.raises(ValueError, match='brake command'):
        sim.step(0.01, bad)
    assert sim.state.as_dict() == before and sim.t == 0.0


def test_the_body_hangs_where_the_cable_points():
    # With the pendulum at rest at theta0 = 0 the trolley starts at the static equilibrium.
    params = scenario('paper_long_pendulum')
    rates = Simulator(params).rates()
    assert abs(rates['dv_dt']) < 1e-9  # (13b): no vertical acceleration at the start
    assert rates['du_dt'] > 0.0         # and it starts downhill


def test_a_valid_parameter_set_without_a_static_start_is_refused_with_the_reason():
    # The default line's massless cable with a near-weightless body (W = 1e-12 N, every
    # value inside its range): the cable's elongation at the root, W L / (EA S) ~ 1e-16 m,
    # is below the resolution of a 603 m length (~1e-13 m), so T0 = EA e / L rounds to 0 N.
    # A cable cannot push: the solver refuses instead of starting from a zero-tension state.
    params = scenario('zipline', body__mass=1e-6, gravity=1e-6, trolley__mass=0.0,
                      **MASSLESS)
    with pytest.raises(InitialConditionError) as info:
        solve_initial(params)
    text = str(info.value)
    assert 'the initial tension is not positive' in text and 'T0 = 0.0 N' in text
    assert 'a0 = 1.0 m' in text and 'a cable cannot push' in text
    with pytest.raises(InitialConditionError):
        Simulator(params)
    # With the shipped 5 kg trolley (W = 5e-6 N, e ~ 1e-9 m) the same body has a root again.
    f0, t0 = solve_initial(scenario('zipline', body__mass=1e-6, gravity=1e-6, **MASSLESS))
    assert t0 > 0.0 and math.isfinite(f0)
