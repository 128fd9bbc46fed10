"""Benchmark: the cable with weight against the massless cable, side by side.

The paper's 60 s long-cable ride with the 1 m pendulum (``paper_long_pendulum``, through the
arrival and the turn around the support) and the default ride (``zipline``: 80 kg rider,
5 kg trolley, drag and rolling resistance, 60 s) at rtol 1e-8, with ``cable.mass_per_length``
0 and 0.55 kg/m, run alternately in this process: stepped as the node does (6000 ticks of 10 ms)
and in one call.  Target: the catenary ride costs at most 10x the massless one.

To say what bounds it, it also times the right-hand side alone over the recorded states of the
ride (warm-started as inside the integrator) and counts the Newton iterations per call.

Run: ``.venv/bin/python bench/catenary.py [--repeat N]``.
"""

import argparse
import os
import platform
import statistics
import time

import numpy as np

from slide_sim.core import catenary as cat
from slide_sim.core import dynamics as dyn
from slide_sim.core._jit import njit
from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file
from slide_sim.core.run import run
from slide_sim.core.scenarios import resolve
from slide_sim.core.simulator import Simulator

DURATION = 60.0
MU = 0.55


@njit
def rhs_sweep(states, P, U, dy, repeat):
    """Call the rhs on each state in turn, ``repeat`` times over; return a checksum."""
    acc = 0.0
    for _ in range(repeat):
        for i in range(states.shape[0]):
            acc += dyn.rhs(0.0, states[i], P, U, dy)
    return acc


@njit
def newton_counts(states, P, counts):
    """Newton iterations of each warm-started solve along the states."""
    w = P[dyn.P_MU] * P[dyn.P_G]
    for i in range(states.shape[0]):
        counts[i] = cat.solve(states[i, 0], states[i, 1], P[dyn.P_SPAN], P[dyn.P_H],
                              P[dyn.P_LEN], P[dyn.P_EA], w, P, dyn.P_WARM)


def ticks(params):
    sim = run(params, DURATION, 100.0, ticks=True)
    return sim.summary()


def one_call(params):
    sim = Simulator(params)
    sim.step(DURATION)
    return sim.summary()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeat', type=int, default=7)
    args = parser.parse_args()
    base = load_params_file(resolve('paper_long_pendulum'))
    cases = {'massless': Params({**base, 'cable.mass_per_length': 0.0}),
             'catenary': Params({**base, 'cable.mass_per_length': MU})}
    ride = load_params_file(resolve('zipline'))
    rides = {('paper_long_pendulum', 'massless'): cases['massless'],
             ('paper_long_pendulum', 'catenary'): cases['catenary'],
             ('zipline', 'massless'): Params({**ride, 'cable.mass_per_length': 0.0}),
             ('zipline', 'catenary'): Params({**ride, 'cable.mass_per_length': MU})}
    for p in rides.values():  # load the numba cache (or compile) before timing
        ticks(p)
        one_call(p)

    times = {(key, how): [] for key in rides for how in ('ticks', 'one')}
    summaries = {}
    for _ in range(args.repeat):
        # Alternate the cases, so that the machine's load falls on both alike.
        for key, p in rides.items():
            for how, func in (('ticks', ticks), ('one', one_call)):
                start = time.perf_counter()
                summaries[key, how] = func(p)
                times[(key, how)].append(time.perf_counter() - start)
    med = {k: statistics.median(v) for k, v in times.items()}

    # The rhs alone over the ride's states (sampled every 10 ms, in order).
    rhs_ns = {}
    iters = None
    for name, p in cases.items():
        rows = []
        run(p, DURATION, 100.0, on_sample=lambda sim, rows=rows: rows.append(sim.y.copy()))
        states = np.array(rows)
        P = dyn.pack(p)
        U = np.zeros(dyn.N_U)
        dy = np.empty(dyn.N_Y)
        rhs_sweep(states, P, U, dy, 1)
        reps = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            rhs_sweep(states, P, U, dy, 20)
            reps.append((time.perf_counter() - start) / (20 * len(states)) * 1e9)
        rhs_ns[name] = statistics.median(reps)
        if name == 'catenary':
            counts = np.zeros(len(states), dtype=np.int64)
            P = dyn.pack(p)
            newton_counts(states, P, counts)
            iters = counts

    print(f'machine: {platform.machine()}, {os.cpu_count()} cores, {platform.platform()}, '
          f'Python {platform.python_version()}')
    print(f'{DURATION:.0f} s rides, rtol {base["integrator.rtol"]:g}, mass per length 0 vs '
          f'{MU} kg/m, median of {args.repeat}, alternating')
    print(f'{"run":<46} {"massless s":>11} {"catenary s":>11} {"ratio":>7}')
    for scen in ('paper_long_pendulum', 'zipline'):
        for how, label in (('ticks', '6000 ticks of 10 ms'), ('one', 'one call of 60 s')):
            m, c = med[((scen, 'massless'), how)], med[((scen, 'catenary'), how)]
            print(f'{scen + ", " + label:<46} {m:>11.4f} {c:>11.4f} {c / m:>6.2f}x')
    m, c = rhs_ns['massless'], rhs_ns['catenary']
    print(f'{"paper_long_pendulum, one rhs call (ns), 10 ms":<46} {m:>11.1f} {c:>11.1f} '
          f'{c / m:>6.2f}x')
    for key, how in summaries:
        s = summaries[key, how]
        print(f"{key[0]}, {key[1]}, {how}: integrator steps {s['integrator_steps']}, rejected "
              f"{s['rejected_steps']}, energy drift {s['energy_drift_rel']:.2e}")
    hist = np.bincount(iters)
    print('Newton iterations per warm-started solve, states 10 ms apart: '
          + ', '.join(f'{k}: {n}' for k, n in enumerate(hist) if n)
          + '  (inside the integrator the states are closer, so fewer)')


if __name__ == '__main__':
    main()
