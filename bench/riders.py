"""Two riders on one line against one rider's ride: wall time, side by side.

The default line (config/zipline.yaml, the heavy rope) ridden to its end, as ``slide_sim
simulate`` rides it (open loop, in stretches): one rider, then two riders 60 s apart (the
second's whole ride on the line too) and 8 s apart (the heavy one catching the light one, a
run of contacts). The target: two riders at most 2.5x one rider's ride of the same duration.

    .venv/bin/python bench/riders.py --repeat 5
"""

import argparse
import os
import statistics
import time

from slide_sim.core.params_file import params_from_sources
from slide_sim.core.run import Run
from slide_sim.core.scenarios import resolve

CASES = {
    'one rider': [],
    'two riders, 60 s apart': ['dispatch.count=2', 'dispatch.interval_s=60'],
    'two riders, 8 s apart, 40 then 90 kg, 4 m/s headwind': [
        'dispatch.count=2', 'dispatch.interval_s=8', 'dispatch.masses=[40.0, 90.0]',
        'wind.speed=4', 'wind.direction=180'],
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeat', type=int, default=5)
    parser.add_argument('--duration', type=float, default=150.0)
    args = parser.parse_args()
    sets = {name: params_from_sources([resolve('zipline')],
                                      [*extra, f'sim.duration={args.duration}'])
            for name, extra in CASES.items()}
    for params in sets.values():   # the kernels compiled and loaded before any timing
        Run(params.replace({'sim.duration': 1.0})).run_to_end()
    walls = {name: [] for name in CASES}
    for _ in range(args.repeat):
        for name, params in sets.items():   # side by side, interleaved
            start = time.perf_counter()
            Run(params).run_to_end()
            walls[name].append(time.perf_counter() - start)
    base = statistics.median(walls['one rider'])
    print(f'load average {os.getloadavg()[0]:.2f}; {args.duration:g} s simulated, median of '
          f'{args.repeat}')
    print('| case | wall (s) | ratio to one rider |')
    print('|---|---|---|')
    for name, w in walls.items():
        m = statistics.median(w)
        print(f'| {name} | {m:.3f} | {m / base:.2f}x |')


if __name__ == '__main__':
    main()
