"""Benchmark: the physics core against a straightforward scipy solve_ivp(DOP853) script.

Both integrate the paper's 60 s long-cable example with the 1 m pendulum (k = Lp, massless
trolley) at rtol = 1e-8, side by side in this process.  The baseline is what one would write
first: a numpy right-hand side that builds M(theta) and Q and calls numpy.linalg.solve.
Accuracy is compared against a reference run of the baseline at rtol = 1e-12: the top speed
and the final state of each.

Run: ``.venv/bin/python bench/physics.py [--repeat N]`` (``make bench`` runs it).
"""

import argparse
import os
import platform
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

from slide_sim.core.initial_conditions import solve_initial
from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file
from slide_sim.core.run import run
from slide_sim.core.scenarios import resolve
from slide_sim.core.simulator import Simulator

DURATION = 60.0
RTOL = 1e-8
ATOL = 1e-9


def baseline_rhs(t, y, p):
    """Write M q'' = Q out plainly with numpy (model.md), no resistance."""
    a, f, th, u, v, om = y
    span, h, length, ea, m, lp, k, mt, g = p
    r = np.array([a, f])
    d1 = np.array([0.0, 0.0]) - r
    d2 = np.array([span, h]) - r
    l1 = np.linalg.norm(d1)
    l2 = np.linalg.norm(d2)
    e = l1 + l2 - length
    tension = ea / length * max(e, 0.0)
    force = tension * (d1 / l1 + d2 / l2)
    s, c = np.sin(th), np.cos(th)
    mass = np.array([[mt + m, 0.0, m * lp * c],
                     [0.0, mt + m, -m * lp * s],
                     [m * lp * c, -m * lp * s, m * (lp * lp + k * k)]])
    q = np.array([force[0] + m * lp * om * om * s,
                  (mt + m) * g + force[1] + m * lp * om * om * c,
                  -m * g * lp * s])
    acc = np.linalg.solve(mass, q)
    return np.concatenate(([u, v, om], acc))


def baseline(params, rtol, atol):
    f0, _ = solve_initial(params)
    p = tuple(params[n] for n in (
        'cable.span', 'cable.height_difference', 'cable.length', 'cable.axial_stiffness',
        'body.mass', 'body.pendulum_length', 'body.radius_of_gyration', 'trolley.mass',
        'gravity'))
    y0 = [params['initial.position'], f0, params['initial.angle'], 0.0, 0.0, 0.0]
    sol = solve_ivp(baseline_rhs, (0.0, DURATION), y0, method='DOP853', rtol=rtol, atol=atol,
                    args=(p,), dense_output=False)
    assert sol.success, sol.message
    speed = np.hypot(sol.y[3], sol.y[4])
    return sol.y[:, -1], float(speed.max()) * 3.6, sol.nfev


def core_ticks(params):
    """Step the core as the node does: 6000 ticks of 10 ms, extremes kept inside."""
    sim = run(params, DURATION, 100.0, ticks=True)
    return np.array(sim.state.kinematics()[:6]), sim.summary()['trolley_max_speed_kmh']


def core_one_call(params):
    """Ask the core for the whole interval in one call (pure integrator speed)."""
    sim = Simulator(params)
    sim.step(DURATION)
    return np.array(sim.state.kinematics()[:6]), sim.summary()['trolley_max_speed_kmh']


def device_ride(params):
    """Step the default ride as the node does (arrest device, EAD, end stop when enabled)."""
    sim = run(params, DURATION, 100.0, ticks=True)
    return np.array(sim.state.kinematics()[:6]), sim.summary()['trolley_max_speed_kmh']


def timed(func, *args, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        result = func(*args)
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeat', type=int, default=5)
    args = parser.parse_args()
    params = Params({**load_params_file(resolve('paper_long_pendulum')),
                     'integrator.rtol': RTOL, 'integrator.atol': ATOL})

    start = time.perf_counter()
    core_ticks(params)  # first call: loads the numba cache (or compiles)
    warm = time.perf_counter() - start

    ref_y, ref_top, _ = baseline(params, 1e-12, 1e-12)
    t_base, (base_y, base_top, nfev) = timed(baseline, params, RTOL, ATOL, repeat=args.repeat)
    t_ticks, (tick_y, tick_top) = timed(core_ticks, params, repeat=args.repeat)
    t_one, (one_y, one_top) = timed(core_one_call, params, repeat=args.repeat)
    tight = params.replace({'integrator.rtol': RTOL / 10, 'integrator.atol': ATOL / 10})
    t_tight, (tight_y, tight_top) = timed(core_one_call, tight, repeat=args.repeat)

    # Devices side by side: the default zipline ride with its devices, and the same ride with
    # every device off (which runs past the lower support), and the massless paper case above.
    ride = Params(load_params_file(resolve('zipline')))
    bare = ride.replace({n + '.enabled': False for n in
                         ('magnetic_brake', 'arrest', 'arrestor', 'ead', 'end_stop')})
    t_dev, _ = timed(device_ride, ride, repeat=args.repeat)
    t_bare, _ = timed(device_ride, bare, repeat=args.repeat)

    def err(y):
        return float(np.max(np.abs(y - ref_y)[:2]))

    print(f'machine: {platform.machine()}, {os.cpu_count()} cores, {platform.platform()}, '
          f'Python {platform.python_version()}')
    print(f'scenario: paper_long_pendulum, {DURATION:.0f} s, rtol {RTOL:g}, atol {ATOL:g}, '
          f'median of {args.repeat}')
    print(f'first core call (numba cache load or compile): {warm:.3f} s')
    print(f'{"method":<34} {"wall s":>9} {"top km/h":>10} {"|final a,f - ref| m":>20} '
          f'{"speed-up":>9}')
    rows = [('scipy solve_ivp DOP853 (numpy rhs)', t_base, base_top, err(base_y)),
            ('slide_sim core, 6000 ticks of 10 ms', t_ticks, tick_top, err(tick_y)),
            ('slide_sim core, one call of 60 s', t_one, one_top, err(one_y)),
            ('core, one call, rtol 1e-9', t_tight, tight_top, err(tight_y))]
    for name, t, top, e in rows:
        print(f'{name:<34} {t:>9.4f} {top:>10.4f} {e:>20.3e} {t_base / t:>8.1f}x')
    print(f'zipline ride, 6000 ticks: devices on {t_dev:.4f} s, devices off {t_bare:.4f} s '
          f'(ratio {t_dev / t_bare:.2f}); against the massless paper ride {t_ticks:.4f} s '
          f'(ratio {t_dev / t_ticks:.2f})')
    print(f'reference (baseline at rtol 1e-12): top speed {ref_top:.4f} km/h; '
          f'baseline rhs calls at rtol 1e-8: {nfev}')


if __name__ == '__main__':
    main()
