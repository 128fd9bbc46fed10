"""Benchmark: what the integrator's tolerance buys: steps, CPU per ride, agreement between cuts.

For each ``integrator.rtol`` (atol a tenth of it), one ride of a line in one call, in 100 Hz
ticks and in 1 Hz ticks: the steps the one call took, its CPU time (least of N), and the
worst relative difference of any summary figure between the cuts (a component at a
magnitude's peak against the magnitude, as test/test_tick_independence.py compares).
Run: ``.venv/bin/python bench/tolerance.py [--line zipline] [--repeat N]``.
"""

import argparse
import math
import os
import sys
import time

from slide_sim.core.criteria import flatten
from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file
from slide_sim.core.run import Run
from slide_sim.core.scenarios import resolve

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'test'))
from test_tick_independence import AT_PEAK, CUT_DEPENDENT  # noqa: E402


def worst(a: dict, b: dict) -> tuple[float, str]:
    out = (0.0, '')
    for key, x in a.items():
        y = b[key]
        if key in CUT_DEPENDENT or not (isinstance(x, float) and isinstance(y, float)):
            continue
        if math.isnan(x) and math.isnan(y):
            continue
        scale = max(abs(x), abs(y), abs(a[AT_PEAK[key]]) if key in AT_PEAK else 0.0)
        d = abs(x - y) / scale if scale > 1e-9 else 0.0
        out = max(out, (d, key))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--line', default='zipline')
    parser.add_argument('--repeat', type=int, default=5)
    args = parser.parse_args()
    print(f'# {args.line}, load average {os.getloadavg()[0]:.1f} at start')
    base = Params(load_params_file(resolve(args.line)))
    for rtol in (1e-6, 1e-7, 1e-8, 1e-9, 1e-10):
        p = base.replace({'integrator.rtol': rtol, 'integrator.atol': rtol / 10.0})
        best = math.inf
        for _ in range(args.repeat):
            c0 = time.process_time()
            one = Run(p)
            one.STRETCH_S = 1e9
            one.run_to_end()
            best = min(best, time.process_time() - c0)
        a = flatten(one.summary())
        b = flatten(Run(p).run_to_end(ticks=True).summary())
        c = flatten(Run(p.replace({'sim.rate': 1.0})).run_to_end(ticks=True).summary())
        d = max(worst(a, b), worst(a, c))
        print(f'rtol {rtol:.0e}: {a["integrator_steps"]} steps (+{a["rejected_steps"]} '
              f'rejected), CPU {best * 1e3:.2f} ms, worst difference between cuts '
              f'{d[0]:.1e} ({d[1]}), energy drift {a["energy_drift_rel"]:.1e}')
    print(f'# load average {os.getloadavg()[0]:.1f} at the end')


if __name__ == '__main__':
    main()
