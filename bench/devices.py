"""Benchmark: what the braking devices cost, against the core before they existed.

Times a 60 s ride stepped as the node does (6000 ticks of 10 ms), and in one integrator call,
with the installed core and with the core of an earlier revision (``--base``, default the
commit before the devices), exported by ``git archive`` into a temporary folder and run in a
subprocess; the two alternate, so that machine load hits both alike.  The clock is the
process's CPU time, which the other processes of a shared machine disturb less than wall time.
Cases:

* ``paper_long_pendulum`` (devices off): the cost of the device code when it is off;
* ``zipline``: the default ride, with its arrest device, EAD and end stop in this revision,
  against the same line without any device in the base revision (where the rider runs past
  the lower support).

Run: ``.venv/bin/python bench/devices.py [--base REV] [--repeat N]``.
"""

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BASE = 'a58cf78'
CACHES: dict[str, str] = {}

# Run in a subprocess with the core on PYTHONPATH: load, warm up, then time N rides.
TIMER = r"""
import sys, time, json
from slide_sim.core.params import Params
try:
    from slide_sim.core.params_file import load_params_file
except ImportError:  # the tree before the reader had its own module
    from slide_sim.core.params import load_params_file
from slide_sim.core.simulator import Simulator, run
config, repeat, mode = sys.argv[1], int(sys.argv[2]), sys.argv[3]
params = Params(load_params_file(config))
run(params, 1.0, 100.0)  # numba cache load or compile
times = []
for _ in range(repeat):
    start = time.process_time()
    if mode == 'ticks':
        sim = run(params, 60.0, 100.0, ticks=True)
    else:  # the integrator alone, one call: no per-tick Python overhead
        sim = Simulator(params)
        sim.step(60.0)
    times.append(time.process_time() - start)
s = sim.summary()
print(json.dumps({'times': times, 'steps': s['integrator_steps'],
                  'rejected': s['rejected_steps']}))
"""


def export(rev: str, folder: str) -> str:
    """Export slide_sim/ and config/ of ``rev`` into ``folder``; return its path."""
    archive = subprocess.run(['git', '-C', REPO, 'archive', rev, 'slide_sim', 'config'],
                             check=True, capture_output=True).stdout
    subprocess.run(['tar', '-x', '-C', folder], input=archive, check=True)
    return folder


def timed(tree: str, config: str, repeat: int, mode: str = 'ticks') -> dict:
    import json
    # A fresh numba cache per tree and per bench run: numba keys a cached kernel on its own
    # file only, so a kernel cached before an edit of a module it calls would be stale.
    env = {**os.environ, 'PYTHONPATH': tree, 'NUMBA_CACHE_DIR': CACHES[tree]}
    out = subprocess.run([sys.executable, '-c', TIMER, config, str(repeat), mode], env=env,
                         cwd=tree, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--base', default=BASE, help='revision before the devices')
    parser.add_argument('--repeat', type=int, default=5, help='rides per round')
    parser.add_argument('--rounds', type=int, default=3, help='alternating rounds')
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix='slide_sim_base_') as base_tree:
        export(args.base, base_tree)
        CACHES[base_tree] = os.path.join(base_tree, 'numba_cache')
        CACHES[REPO] = os.path.join(base_tree, 'numba_cache_this_revision')
        print(f'machine: {platform.machine()}, {os.cpu_count()} cores, {platform.platform()}, '
              f'Python {platform.python_version()}')
        print(f'60 s rides, 6000 ticks of 10 ms; median and min over {args.rounds} '
              f'alternating rounds of {args.repeat}; base = {args.base}')
        print(f'{"case":<30} {"base s":>8} {"devices s":>10} {"ratio":>6} '
              f'{"min base":>9} {"min dev":>8} {"ratio":>6} {"steps base/dev":>15}')
        for case, mode in (('paper_long_pendulum', 'ticks'), ('zipline', 'ticks'),
                           ('paper_long_pendulum', 'one call'), ('zipline', 'one call')):
            base_t, dev_t = [], []
            for _ in range(args.rounds):
                b = timed(base_tree, os.path.join(base_tree, 'config', case + '.yaml'),
                          args.repeat, mode)
                d = timed(REPO, os.path.join(REPO, 'config', case + '.yaml'), args.repeat, mode)
                base_t += b['times']
                dev_t += d['times']
            mb, md = statistics.median(base_t), statistics.median(dev_t)
            # The minimum is the least disturbed run: on a shared machine it is the steadier
            # estimate of the cost itself (as timeit advises); the median shows the load.
            nb, nd = min(base_t), min(dev_t)
            print(f'{case + ", " + mode:<30} {mb:>8.4f} {md:>10.4f} {md / mb:>6.2f} '
                  f'{nb:>9.4f} {nd:>8.4f} {nd / nb:>6.2f} {b["steps"]:>7}/{d["steps"]:<7}')


if __name__ == '__main__':
    main()
