"""The cable with weight against references outside the core.

References, each implemented here from its source and sharing no code with
``slide_sim/core/catenary.py``:

* the elastic catenary in closed form, ``x(s)``, ``f(s)`` in terms of the horizontal tension
  ``H`` and the vertical support reaction ``V`` (Irvine, *Cable Structures*, MIT Press 1981,
  ch. 2, "the elastic catenary"; supports at different levels), solved with scipy;
* the same closed form, piecewise, with a point load (Irvine, ch. 2, point loads on the
  elastic catenary), where the frictionless wheel makes the tension continuous;
* a discrete chain of 300 elastic links whose potential energy is minimised with scipy;
* the two limits of Mungan & Lipscombe (2011): a light rider rides the
  unloaded catenary, a heavy one the ellipse ``L1 + L2 = L`` of the massless cable;
* the thermal strain ``L(T) = L_ref (1 + alpha (T - T_ref))``; conservation of ``E + W``.
"""

import math

from conftest import scenario
import numpy as np
import pytest
from scipy.optimize import brentq, fsolve, minimize

from slide_sim.core import cable_readout, installation
from slide_sim.core import catenary as cat
from slide_sim.core import dynamics as dyn
from slide_sim.core.initial_conditions import InitialConditionError, solve_initial
from slide_sim.core.params import ParameterError, Params
from slide_sim.core.run import run
from slide_sim.core.simulator import Simulator

MU = 0.55  # kg/m, a 12 mm steel wire rope


def paper_line(**overrides):
    """Return the paper's line and sliding mass (L = 603.2 m, 150 kg, g = 10), cable heavy."""
    return scenario('paper_long_mass', cable__mass_per_length=MU, **overrides)


def constants(p, length=None):
    return (p['cable.span'], p['cable.height_difference'],
            p['cable.length'] if length is None else length, p['cable.axial_stiffness'],
            p['cable.mass_per_length'] * p['gravity'])


# --- Irvine's elastic catenary, f DOWN, V the upward vertical force at the piece's start ---

def irvine_piece(s, H, V, w, ea):
    """Return (x, f) of the point at unstretched coordinate s (Irvine ch. 2, f down)."""
    x = H * s / ea + H / w * (math.asinh(V / H) - math.asinh((V - w * s) / H))
    f = (V * s - 0.5 * w * s * s) / ea + (math.hypot(H, V) - math.hypot(H, V - w * s)) / w
    return x, f


def irvine_unloaded(span, h, length, ea, w):
    """Return (H, V) of the unloaded cable from A (0, 0) to B (span, h)."""
    def eqs(u):
        H, V = u
        x, f = irvine_piece(length, H, V, w, ea)
        return [x - span, f - h]
    sol = fsolve(eqs, [1e4, 0.5 * w * length], xtol=1e-13)
    assert max(abs(r) for r in eqs(sol)) < 1e-9  # metres: converged
    return sol


def irvine_height(span, h, length, ea, w, x_at):
    """Return the unloaded cable's f at horizontal position x_at."""
    H, V = irvine_unloaded(span, h, length, ea, w)
    s = brentq(lambda s: irvine_piece(s, H, V, w, ea)[0] - x_at, 0.0, length, xtol=1e-14)
    return irvine_piece(s, H, V, w, ea)[1]


def irvine_point_load(span, h, length, ea, w, a0, weight):
    """Return (f0, s_star, H_A, H_B, T_A, T_B, T_load) for a frictionless wheel held at a0.

    Only the weight balances vertically; the horizontal force Px that holds the wheel at a0
    is an unknown, and so is the material point s* under the wheel; the frictionless wheel
    gives one more equation: |T| the same on both sides.
    """
    def pieces(u):
        H_a, V_a, s_star, px = u
        x1, f1 = irvine_piece(s_star, H_a, V_a, w, ea)
        H_b = H_a + px
        V_b = V_a - w * s_star - weight  # the load takes W off the upward force
        x2, f2 = irvine_piece(length - s_star, H_b, V_b, w, ea)
        return x1, f1, x1 + x2, f1 + f2, H_b, V_b

    def eqs(u):
        H_a, V_a, s_star, _ = u
        x1, _, xe, fe, H_b, V_b = pieces(u)
        t_left = math.hypot(H_a, V_a - w * s_star)
        t_right = math.hypot(H_b, V_b)
        return [xe - span, fe - h, x1 - a0, (t_left - t_right) / 1e3]

    guess = [1e4, 0.5 * (w * length + weight), length * a0 / span, 0.0]
    sol = fsolve(eqs, guess, xtol=1e-13)
    assert max(abs(r) for r in eqs(sol)) < 1e-9  # metres (and kN): converged
    H_a, V_a, s_star, px = sol
    _, f0, _, _, H_b, V_b = pieces(sol)
    t_b = math.hypot(H_b, V_b - w * (length - s_star))
    return f0, s_star, H_a, H_b, math.hypot(H_a, V_a), t_b, math.hypot(H_b, V_b)


# --- a discrete chain of elastic links, minimised with scipy ------------------------------

def chain_static(span, h, length, ea, w, a0, weight, n1, n2):
    """Return (f0, s1, T_first_link, T_last_link) of a chain of n1 + n2 elastic links.

    Unknowns: the interior nodes (x, f), the wheel's f (its x is held at a0) and s1, the
    unstretched length on A's side (the wheel lets the cable slide).  Potential energy:
    sum EA/(2 l) (d - l)^2 per link, minus w l f_mid per link (a straight uniform link's
    centre of mass is its midpoint), minus W f at the wheel.
    """
    n = n1 + n2
    m1, m2 = n1 - 1, n2 - 1

    def unpack(u):
        x = np.empty(n + 1)
        f = np.empty(n + 1)
        x[0], f[0], x[n], f[n] = 0.0, 0.0, span, h
        x[1:n1] = u[0:m1]
        f[1:n1] = u[m1:2 * m1]
        x[n1], f[n1] = a0, u[2 * m1]
        k = 2 * m1 + 1
        x[n1 + 1:n] = u[k:k + m2]
        f[n1 + 1:n] = u[k + m2:k + 2 * m2]
        return x, f, u[-1]

    def energy_grad(u):
        x, f, s1 = unpack(u)
        ell = np.where(np.arange(n) < n1, s1 / n1, (length - s1) / n2)
        dx, df = np.diff(x), np.diff(f)
        d = np.hypot(dx, df)
        fmid = 0.5 * (f[:-1] + f[1:])
        energy = np.sum(ea / (2 * ell) * (d - ell) ** 2) - w * np.sum(ell * fmid) \
            - weight * f[n1]
        tens = ea * (d - ell) / ell  # dU/dd
        gx = np.zeros(n + 1)
        gf = np.zeros(n + 1)
        gx[:-1] -= tens * dx / d
        gx[1:] += tens * dx / d
        gf[:-1] -= tens * df / d
        gf[1:] += tens * df / d
        gf[:-1] -= 0.5 * w * ell
        gf[1:] -= 0.5 * w * ell
        gf[n1] -= weight
        du_dell = -ea * (d * d - ell * ell) / (2 * ell * ell) - w * fmid
        g_s1 = np.sum(du_dell[:n1]) / n1 - np.sum(du_dell[n1:]) / n2
        k = 2 * m1 + 1
        grad = np.empty_like(u)
        grad[0:m1] = gx[1:n1]
        grad[m1:2 * m1] = gf[1:n1]
        grad[2 * m1] = gf[n1]
        grad[k:k + m2] = gx[n1 + 1:n]
        grad[k + m2:k + 2 * m2] = gf[n1 + 1:n]
        grad[-1] = g_s1
        return energy, grad

    def hess(u):
        step = 1e-5
        cols = []
        for i in range(u.size):
            e = np.zeros_like(u)
            e[i] = step
            cols.append((energy_grad(u + e)[1] - energy_grad(u - e)[1]) / (2 * step))
        hm = np.array(cols)
        return 0.5 * (hm + hm.T)

    # Start: straight links to a point 25 m below the chord, the massless split.
    f_guess = a0 * h / span + 25.0
    l1, l2 = math.hypot(a0, f_guess), math.hypot(span - a0, h - f_guess)
    s1 = length * l1 / (l1 + l2)
    t1 = np.arange(1, n1) / n1
    t2 = np.arange(1, n2) / n2
    u0 = np.concatenate([a0 * t1, f_guess * t1, [f_guess],
                         a0 + (span - a0) * t2, f_guess + (h - f_guess) * t2, [s1]])
    res = minimize(energy_grad, u0, jac=True, hess=hess, method='trust-exact',
                   options={'gtol': 1e-6, 'maxiter': 200})
    # Converged: every node in balance to 0.01 N (trust-exact may stop at rounding level
    # with "failure to predict improvement", which is not a failure to converge).
    assert np.max(np.abs(res.jac)) < 1e-2, res.message
    x, f, s1 = unpack(res.x)
    ell = np.where(np.arange(n) < n1, s1 / n1, (length - s1) / n2)
    d = np.hypot(np.diff(x), np.diff(f))
    tens = ea * (d - ell) / ell
    return f[n1], s1, tens[0], tens[-1]


# --- the massless limit --------------------------------------------------------------------

def test_catenary_kernel_at_zero_weight_is_the_straight_elastic_cable():
    # The catenary formulas hold at w = 0, where they must be the massless model's segments.
    p = scenario('paper_long_mass')
    P = dyn.pack(p)
    span, h, length, ea, _ = constants(p)
    ws = cat.cold_warm_start()
    for a, f in [(0.1, 3.0), (150.0, 45.0), (300.0, 62.0), (599.0, 61.0)]:
        t_ref, fa_ref, ff_ref, _, _, _ = dyn.cable_force(a, f, P)
        t, fa, ff = cat.trolley_force(a, f, span, h, length, ea, 0.0, ws, 0)
        assert t == pytest.approx(t_ref, rel=1e-9)
        assert fa == pytest.approx(fa_ref, rel=1e-9, abs=1e-9 * t_ref)
        assert ff == pytest.approx(ff_ref, rel=1e-9)


def test_mass_zero_is_exactly_the_massless_model():
    # Mass per length 0 takes the massless kernel: the paper's run is bit-identical to one
    # with the new parameters at their defaults written out explicitly.
    base = scenario('paper_long_mass')
    explicit = scenario('paper_long_mass', cable__mass_per_length=0.0,
                        cable__temperature=20.0, cable__reference_temperature=20.0)
    a = run(base, 30.0, 100.0).summary()
    b = run(explicit, 30.0, 100.0).summary()
    assert a == b
    assert a['cable_length_m'] == base['cable.length']


def test_results_approach_the_massless_ones_smoothly_as_the_weight_goes_to_0():
    ref = run(scenario('paper_long_mass'), 30.0, 100.0, stop_on_arrival=True).summary()
    diffs = []
    for mu in (1e-6, 1e-5, 1e-4):
        s = run(scenario('paper_long_mass', cable__mass_per_length=mu), 30.0, 100.0,
                stop_on_arrival=True).summary()
        diffs.append(abs(s['arrival_time_s'] - ref['arrival_time_s']) / ref['arrival_time_s'])
        assert s['max_speed_kmh'] == pytest.approx(ref['max_speed_kmh'], rel=200 * mu)
    # Linear in mu: each decade of mu is a decade of difference (smooth, no jump at 0).
    assert diffs[0] < 1e-6
    ratios = np.array(diffs[1:]) / np.array(diffs[:-1])
    assert np.all((ratios > 5.0) & (ratios < 20.0))


# --- the unloaded cable ------------------------------------------------------------------

@pytest.mark.parametrize('h', [60.0, -30.0, 0.0])
def test_unloaded_cable_matches_irvines_closed_form(h):
    span, length, ea, w = 600.0, 603.2, 6.0e6, MU * 9.81
    H_ref, V_ref = irvine_unloaded(span, h, length, ea, w)
    H, V0, n = cat.unloaded(span, h, length, ea, w)
    assert n > 0
    assert H == pytest.approx(H_ref, rel=1e-9)
    assert -V0 == pytest.approx(V_ref, rel=1e-9)  # V0: force on A, z up; V: reaction, up
    # End tensions: T_A and T_B differ by about the weight of the height difference.
    t_a = math.hypot(H, V0)
    t_b = math.hypot(H, V0 + w * length)
    assert t_a == pytest.approx(math.hypot(H_ref, V_ref), rel=1e-9)
    assert t_b == pytest.approx(math.hypot(H_ref, V_ref - w * length), rel=1e-9)
    f_mid = irvine_height(span, h, length, ea, w, 0.5 * span)
    sag = installation.mid_span_sag(span, h, length, ea, w)
    assert sag == pytest.approx(f_mid - 0.5 * h, rel=1e-9)
    if h == 60.0:
        # The estimate for the paper's line: about 18 m of sag and 13 kN.
        assert 15.0 < sag < 21.0 and 10e3 < H < 16e3


# --- a load at rest ------------------------------------------------------------------------

@pytest.fixture(scope='module')
def held_rider():
    p = paper_line(initial__position=200.0)
    f0, t0 = solve_initial(p)
    P = dyn.pack(p)
    span, h, length, ea, w = constants(p)
    ws = cat.cold_warm_start()
    t, fa, ff = cat.trolley_force(200.0, f0, span, h, length, ea, w, ws, 0)
    return p, f0, t0, fa, ff, ws, P


def test_static_start_balances_the_weight(held_rider):
    p, f0, t0, fa, ff, ws, _ = held_rider
    weight = p['body.mass'] * p['gravity']
    assert -ff == pytest.approx(weight, rel=1e-10)
    assert t0 == pytest.approx(max(math.hypot(ws[cat.W_H1], ws[cat.W_V1]),
                                   math.hypot(ws[cat.W_H2], ws[cat.W_V2])), rel=1e-12)


def test_load_at_rest_matches_irvines_point_load(held_rider):
    p, f0, t0, fa, ff, ws, _ = held_rider
    weight = p['body.mass'] * p['gravity']
    ref = irvine_point_load(*constants(p), 200.0, weight)
    f_ref, s_ref, H_a, H_b, t_a, t_b, t_load = ref
    assert f0 == pytest.approx(f_ref, abs=1e-6)
    assert ws[cat.W_S1] == pytest.approx(s_ref, abs=1e-6)
    assert ws[cat.W_H1] == pytest.approx(H_a, rel=1e-8)
    assert -ws[cat.W_H2] == pytest.approx(H_b, rel=1e-8)
    assert math.hypot(ws[cat.W_H1], ws[cat.W_V1]) == pytest.approx(t_a, rel=1e-8)
    assert math.hypot(ws[cat.W_H2], ws[cat.W_V2]) == pytest.approx(t_b, rel=1e-8)
    # The cable pulls the wheel toward B by the jump in H (held there by a horizontal force).
    assert fa == pytest.approx(H_b - H_a, rel=1e-6)


def test_load_at_rest_matches_a_chain_of_300_elastic_links(held_rider):
    p, f0, t0, fa, ff, ws, _ = held_rider
    weight = p['body.mass'] * p['gravity']
    f_chain, s_chain, t_first, t_last = chain_static(*constants(p), 200.0, weight, 100, 200)
    assert f0 == pytest.approx(f_chain, abs=0.01)  # the 1 cm
    assert ws[cat.W_S1] == pytest.approx(s_chain, abs=0.01)
    assert math.hypot(ws[cat.W_H1], ws[cat.W_V1]) == pytest.approx(t_first, rel=1e-3)
    assert math.hypot(ws[cat.W_H2], ws[cat.W_V2]) == pytest.approx(t_last, rel=1e-3)


def test_support_forces_carry_the_rider_and_the_cable(held_rider):
    p, f0, t0, fa, ff, ws, P = held_rider
    y = np.zeros(dyn.N_Y)
    y[dyn.Y_A], y[dyn.Y_F] = 200.0, f0
    f_a, f_b = cable_readout.support_forces(y, P)
    weight = p['body.mass'] * p['gravity']
    cable_weight = p['cable.mass_per_length'] * p['gravity'] * p['cable.length']
    # Cable in equilibrium: anchors + trolley + own weight = 0 (x toward B, z up).
    assert f_a[0] + f_b[0] == pytest.approx(-fa, rel=1e-9)
    assert f_a[2] + f_b[2] == pytest.approx(-weight - cable_weight, rel=1e-9)
    assert f_a[1] == f_b[1] == 0.0
    assert f_a[0] > 0.0 > f_b[0]  # each anchor is pulled toward the span
    # The massless cable: each anchor takes T along its straight segment.
    pm = scenario('paper_long_mass', initial__position=200.0)
    f0m, t0m = solve_initial(pm)
    y[dyn.Y_F] = f0m
    ga, gb = cable_readout.support_forces(y, dyn.pack(pm))
    assert np.linalg.norm(ga) == pytest.approx(t0m, rel=1e-12)
    assert np.linalg.norm(gb) == pytest.approx(t0m, rel=1e-12)
    assert ga[2] + gb[2] == pytest.approx(-pm['body.mass'] * pm['gravity'], rel=1e-9)


def test_shape_points_follow_the_closed_form(held_rider):
    p, f0, t0, fa, ff, ws, P = held_rider
    y = np.zeros(dyn.N_Y)
    y[dyn.Y_A], y[dyn.Y_F] = 200.0, f0
    pts = cable_readout.shape_points(y, P, 40)
    assert pts.shape == (81, 3)
    assert np.allclose(pts[0], [0.0, 0.0, 0.0], atol=1e-6)
    assert np.allclose(pts[40], [200.0, 0.0, -f0])
    assert np.allclose(pts[-1], [600.0, 0.0, -60.0], atol=1e-6)
    assert np.all(np.diff(pts[:, 0]) > 0.0)
    # A point of segment 1 against Irvine's piece from A with the solved H and V.
    span, h, length, ea, w = constants(p)
    x, f = irvine_piece(0.5 * ws[cat.W_S1], ws[cat.W_H1], -ws[cat.W_V1], w, ea)
    assert pts[20, 0] == pytest.approx(x, rel=1e-9)
    assert -pts[20, 2] == pytest.approx(f, rel=1e-9)
    # Below the chord everywhere, and the two segments kink at the trolley.
    assert np.all(-pts[1:-1, 2] > pts[1:-1, 0] * h / span)


def test_force_is_minus_the_gradient_of_the_cable_energy():
    # The envelope theorem behind E + W: checked by central differences of the energy.
    p = paper_line()
    span, h, length, ea, w = constants(p)
    ws = cat.cold_warm_start()
    for a, f in [(50.0, 20.0), (300.0, 55.0), (550.0, 70.0), (300.0, 40.0)]:
        _, fa, ff = cat.trolley_force(a, f, span, h, length, ea, w, ws, 0)
        d = 1e-4

        def energy(x, z):
            return cat.cable_energy(x, z, span, h, length, ea, w, ws, 0)

        ga = (energy(a + d, f) - energy(a - d, f)) / (2 * d)
        gf = (energy(a, f + d) - energy(a, f - d)) / (2 * d)
        scale = math.hypot(fa, ff)
        assert fa == pytest.approx(-ga, abs=1e-6 * scale)
        assert ff == pytest.approx(-gf, abs=1e-6 * scale)


# --- Mungan & Lipscombe's limits ------------------------------------------------------------

def test_slow_rider_path_tends_to_the_catenary_and_to_the_ellipse():
    # A nearly inextensible cable (EA = 1e12 N), so that the massless limit is the ellipse
    # L1 + L2 = L with foci at the supports (the paper's Fig. 6, Mungan & Lipscombe).  A
    # slacker cable than the paper's: on a near-taut one the ellipse's width is so sensitive
    # to L that even this EA's stretch under 1e5 kg would show.
    span, h, length, ea = 600.0, 60.0, 620.0, 1e12
    grid = [60.0, 200.0, 300.0, 450.0, 560.0]
    f_cat = [irvine_height(span, h, length, ea, MU * 9.81, a) for a in grid]

    def ellipse(a):
        return brentq(lambda f: math.hypot(a, f) + math.hypot(span - a, h - f) - length,
                      a * h / span, a * h / span + 100.0, xtol=1e-12)

    f_ell = [ellipse(a) for a in grid]
    to_cat, to_ell = [], []
    masses = [1e-3, 1e-1, 10.0, 1e3, 1e4, 1e5]
    for m in masses:
        f_slow = []
        for a in grid:
            p = Params({'cable.axial_stiffness': ea, 'cable.mass_per_length': MU,
                        'cable.length': length,
                        'body.mass': m, 'initial.position': a})
            f_slow.append(solve_initial(p)[0])
        to_cat.append(np.max(np.abs(np.array(f_slow) - f_cat)))
        to_ell.append(np.max(np.abs(np.array(f_slow) - f_ell)))
    # Light rider: on the unloaded catenary; heavy rider: on the ellipse; monotone between.
    assert to_cat[0] < 1e-3 and to_ell[-1] < 5e-3
    assert np.all(np.diff(to_cat) > 0.0)
    assert np.all(np.diff(to_ell) < 0.0)
    # The unloaded catenary itself is far from the ellipse: the limits are distinct.
    assert np.max(np.abs(np.array(f_cat) - f_ell)) > 5.0


# --- temperature and installation ---------------------------------------------------------

@pytest.mark.parametrize('temperature', [-20.0, 0.0, 20.0, 40.0, 60.0])
def test_temperature_expands_the_cable_and_its_catenary(temperature):
    p = paper_line(cable__temperature=temperature)
    alpha = p['cable.thermal_expansion']
    expanded = 603.2 * (1.0 + alpha * (temperature - 20.0))
    sim = Simulator(p)
    assert sim.summary()['cable_length_m'] == pytest.approx(expanded, rel=1e-15)
    span, h, _, ea, w = constants(p)
    H, V0, _ = cat.unloaded(span, h, sim.summary()['cable_length_m'], ea, w)
    assert H == pytest.approx(irvine_unloaded(span, h, expanded, ea, w)[0], rel=1e-9)
    sag = installation.mid_span_sag(span, h, sim.summary()['cable_length_m'], ea, w)
    assert sag == pytest.approx(irvine_height(span, h, expanded, ea, w, 300.0) - 30.0,
                                rel=1e-9)
    # The loaded start equals the one on a cable of the expanded length at T_ref.
    same = paper_line(cable__length=expanded)
    assert solve_initial(p)[0] == pytest.approx(solve_initial(same)[0], rel=1e-12)


def test_a_warmer_cable_sags_more_and_pulls_less():
    sags, tensions = [], []
    for temperature in (-20.0, 20.0, 60.0):
        p = paper_line(cable__temperature=temperature)
        length = dyn.pack(p)[dyn.P_LEN]
        span, h, _, ea, w = constants(p)
        sags.append(installation.mid_span_sag(span, h, length, ea, w))
        tensions.append(cat.unloaded(span, h, length, ea, w)[0])
    assert sags[0] < sags[1] < sags[2]
    assert tensions[0] > tensions[1] > tensions[2]


def test_installation_by_sag_and_by_tension():
    p = paper_line(cable__install_sag=15.0, cable__temperature=-20.0)
    span, h, _, ea, w = constants(p)
    length_ref = installation.reference_length(p)
    f_mid = irvine_height(span, h, length_ref, ea, w, 300.0)
    assert f_mid - 30.0 == pytest.approx(15.0, rel=1e-9)  # the sag at installation
    assert dyn.pack(p)[dyn.P_LEN] == pytest.approx(length_ref * (1.0 - 40.0 * 1.2e-5),
                                                   rel=1e-15)
    q = paper_line(cable__install_tension=2.0e4)
    H_ref, _ = irvine_unloaded(span, h, installation.reference_length(q), ea, w)
    assert H_ref == pytest.approx(2.0e4, rel=1e-9)
    # Massless, by tension: the straight cable, T = EA (chord - L)/L and H = T span / chord.
    m = scenario('paper_long_mass', cable__install_tension=2.0e4)
    chord = math.hypot(span, h)
    length = installation.reference_length(m)
    assert ea * (chord - length) / length * span / chord == pytest.approx(2.0e4, rel=1e-12)


@pytest.mark.parametrize('values, name, words', [
    ({'cable.install_sag': 10.0, 'cable.install_tension': 1e4, 'cable.mass_per_length': 0.5},
     'cable.install_tension', 'exactly one of'),
    ({'cable.install_sag': 10.0}, 'cable.install_sag', 'massless cable has no unloaded sag'),
    ({'cable.mass_per_length': -1.0}, 'cable.mass_per_length', '[0.0, 1000.0]'),
])
def test_bad_installations_are_refused_by_name(values, name, words):
    with pytest.raises(ParameterError) as err:
        Params(values)
    assert err.value.name == name
    assert words in str(err.value)


def test_real_rope_scenario_is_installed_by_sag():
    p = scenario('real_12mm_rope')
    ratio = p['cable.install_sag_ratio']
    assert p['cable.mass_per_length'] > 0.0 and ratio > 0.0
    length = installation.reference_length(p)
    span, h, _, ea, w = constants(p)
    sag = installation.mid_span_sag(span, h, length, ea, w)
    assert sag == pytest.approx(ratio * span, rel=1e-9)
    # The sag as a ratio of the span is the same installation as the sag in metres.
    in_metres = p.replace({'cable.install_sag_ratio': 0.0, 'cable.install_sag': ratio * span})
    assert installation.reference_length(in_metres) == length
    with pytest.raises(ParameterError, match='exactly one of cable.length'):
        p.replace({'cable.install_sag': 10.0})
    s = run(p, 60.0, 100.0, stop_on_arrival=True).summary()
    assert s['cable_length_m'] == pytest.approx(length, rel=1e-15)
    assert s['energy_drift_rel'] < 1e-6


# --- energy -----------------------------------------------------------------------------

def test_energy_is_conserved_over_60_s_with_a_pendulum_rider():
    # A level line, so that the rider swings to and fro for the whole minute.
    p = scenario('paper_long_pendulum', cable__mass_per_length=MU,
                 cable__height_difference=0.0, initial__position=100.0)
    s = run(p, 60.0, 100.0).summary()
    assert s['arrival_time_s'] is None and s['sim_time_s'] == pytest.approx(60.0)
    assert s['energy_drift_rel'] < 1e-7
    # And on the paper's line through the arrival and the turn around the support.
    s = run(scenario('paper_long_pendulum', cable__mass_per_length=MU), 60.0, 100.0).summary()
    assert s['arrival_time_s'] is not None
    assert s['energy_drift_rel'] < 1e-7


def test_dissipated_work_balances_the_energy_with_resistance_on():
    p = scenario('paper_long_pendulum', cable__mass_per_length=MU, resistance__rolling=0.005,
                 resistance__drag_area=0.5, resistance__viscous=5.0)
    sim = run(p, 60.0, 100.0)
    s = sim.summary()
    assert s['dissipated_work_j'] > 0.3 * s['energy_scale_j']  # resistance matters here
    assert s['energy_drift_rel'] < 1e-7


def test_reading_the_cable_between_ticks_does_not_change_the_ride():
    # The warm start lives in P: energy, support forces and shape work on a copy, so a node
    # that reads them every tick and a headless reproduction that does not stay identical.
    p = paper_line()
    quiet = run(p, 5.0, 100.0, ticks=True)  # tick by tick too, reading nothing

    def read(sim):
        sim.energy()
        sim.anchor_forces()
        sim.cable_shape()

    busy = run(p, 5.0, 100.0, on_sample=read)
    assert quiet.state.as_dict() == busy.state.as_dict()
    assert quiet.summary() == busy.summary()


@pytest.mark.parametrize('values, words', [
    ({'cable.install_sag': 0.001}, 'cable.install_sag = 0.001 m is out of reach'),
    ({'cable.install_tension': 5e9}, 'cable.install_tension = 5000000000.0 N is out of reach'),
])
def test_an_installation_out_of_reach_is_a_clear_error(values, words):
    with pytest.raises(InitialConditionError) as err:
        Simulator(paper_line(**{k.replace('.', '__'): v for k, v in values.items()}))
    assert words in str(err.value)
