"""Benchmark: a ride in 3D against the planar one, side by side in the core.

Target: a 3D ride costs at most 2x a planar one in the core, and planar scenarios
keep their speed (the planar model's code path is unchanged: ``rhs`` branches on the state's
length once per call).

Cases, each 60 s of ``zipline`` (80 kg rider, 5 kg trolley, devices) at rtol 1e-8, run
alternately in this process, stepped as the node does (6000 ticks of 10 ms) and in one call:

* ``planar``: the shipped ride (no wind across, the 7-state model);
* ``3D, no wind``: the same with ``model.lateral = on`` (the 11-state model, nothing across);
* ``3D, crosswind``: 8 m/s across the line toward +y (side area 0.6 m^2);
* ``3D, gust + turbulence``: the crosswind with an EOG and 15 % Kaimal turbulence;
* the heavy cable (``real_12mm_rope``) planar and in the 8 m/s crosswind with the rope's load.

Run: ``.venv/bin/python bench/lateral.py [--repeat N]`` on a quiet machine (load < 1).
"""

import argparse
import os
import platform
import statistics
import time

from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file
from slide_sim.core.run import run
from slide_sim.core.scenarios import resolve
from slide_sim.core.simulator import Simulator

DURATION = 60.0
CROSS = {'wind.speed': 8.0, 'wind.direction': 90.0}
GUSTY = {**CROSS, 'wind.gust': 'eog', 'wind.gust_time': 20.0, 'wind.gust_direction': 90.0,
         'wind.turbulence_intensity': 0.15}


def ticks(params):
    return run(params, DURATION, 100.0, ticks=True).summary()


def one_call(params):
    sim = Simulator(params)
    sim.step(DURATION)
    return sim.summary()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeat', type=int, default=9)
    args = parser.parse_args()
    ride = load_params_file(resolve('zipline'))
    rope = load_params_file(resolve('real_12mm_rope'))
    cases = {
        'zipline planar': Params({**ride, 'sim.duration': DURATION}),
        'zipline 3D, no wind': Params({**ride, 'model.lateral': 'on'}),
        'zipline 3D, crosswind 8 m/s': Params({**ride, **CROSS}),
        'zipline 3D, crosswind + EOG + 15 % turbulence': Params({**ride, **GUSTY}),
        'real_12mm_rope planar': Params(rope),
        'real_12mm_rope 3D, crosswind 8 m/s': Params({**rope, **CROSS}),
    }
    for p in cases.values():  # load the numba cache (or compile) before timing
        ticks(p)
        one_call(p)
    times = {(k, how): [] for k in cases for how in ('ticks', 'one')}
    summaries = {}
    for _ in range(args.repeat):
        for key, p in cases.items():  # alternated: the machine's load falls on all alike
            for how, func in (('ticks', ticks), ('one', one_call)):
                start = time.perf_counter()
                summaries[key, how] = func(p)
                times[key, how].append(time.perf_counter() - start)
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f'machine: {platform.machine()}, {os.cpu_count()} cores, {platform.platform()}, '
          f'Python {platform.python_version()}; load average before: {LOAD_BEFORE}, after: '
          f'{os.getloadavg()[0]:.2f}')
    print(f'{DURATION:.0f} s rides, median of {args.repeat}, alternated; ratio against the '
          'planar ride of the same line')
    print(f'{"case":<48} {"6000 ticks s":>12} {"ratio":>6} {"one call s":>11} {"ratio":>6}'
          f' {"steps":>6} {"drift":>9}')
    for key in cases:
        base = 'real_12mm_rope planar' if key.startswith('real') else 'zipline planar'
        t, o = med[key, 'ticks'], med[key, 'one']
        s = summaries[key, 'one']
        print(f'{key:<48} {t:>12.4f} {t / med[base, "ticks"]:>5.2f}x {o:>11.4f} '
              f'{o / med[base, "one"]:>5.2f}x {s["integrator_steps"]:>6} '
              f'{s["energy_drift_rel"]:>9.1e}')


LOAD_BEFORE = f'{os.getloadavg()[0]:.2f}'

if __name__ == '__main__':
    main()
