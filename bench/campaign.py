"""Benchmark: design-campaign throughput, side by side in one run; medians of N repeats.

* the core alone: one 60 s ride of the paper's massless line (no controller), in-process, at
  the shipped 100 Hz tick and at a 10 Hz tick, and with the example controller in-process;
* rides/s of a campaign on a local pool of 1 and of 2 workers (the scaling), 60 s rides;
* a Dask LocalCluster (2 worker processes) against the local pool (2 workers) on 10 000 cases;
* ``spec4000``: the 4 100-case spec of the default line (``config/zipline.yaml``, 90 s rides,
  masses 40-150 kg by 1.1, winds +-8 m/s by 0.4) on 2 workers: the rides/s target;
* ``profile``: where one ride of the default line goes: the kernels' calls counted in plain
  Python (``SLIDE_SIM_DISABLE_JIT=1``, in a subprocess) times each kernel's compiled cost.

Each campaign is timed twice: the rides (from the executor's start, pool or cluster start-up
included, to the last row in the journal) and the whole ``slide_sim.campaign.run`` (checks,
the probe ride, the rides, the tables, the plots and the report).  Run:
``.venv/bin/python bench/campaign.py [--repeat N] [--cases N] [--dask-cases N]``.
"""

import argparse
import math
import os
import platform
import resource
import shutil
import statistics
import sys
import tempfile
import time

from slide_sim import campaign
from slide_sim.campaign.ride import run_case
from slide_sim.control.braking_curve import for_ride
from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file
from slide_sim.core.run import Run
from slide_sim.core.scenarios import resolve

CPU_PER_CASE: dict[str, list[float]] = {}
CONTROLLER = {'callable': 'slide_sim.control.braking_curve:for_ride',
              'settings': {'zone.start': 300.0, 'zone.stop': 560.0}}


def spec(cases: int, rate: float, controller: bool = False) -> campaign.CampaignSpec:
    doc = {'name': f'bench{cases}_{rate:g}_{controller}', 'base': 'paper_long_mass',
           'duration': 60.0,
           'stop_on_arrival': False,
           'overrides': {'resistance.drag_area': 0.5, 'sim.rate': rate,
                         'brake.max_force': 3000.0},
           'axes': {'body.mass': {'uniform': [40.0, 150.0]},
                    'resistance.wind_speed': {'uniform': [-8.0, 8.0]}},
           'samples': cases, 'seed': 1, 'criteria': {'arrival_speed': {}}}
    if controller:
        doc['controller'] = CONTROLLER
    return campaign.parse(doc)


def spec4000() -> campaign.CampaignSpec:
    """Return the 4 100 cases of the default line that the rides/s target is set on."""
    return campaign.parse({
        'name': 'bench4000', 'base': 'zipline', 'duration': 90.0, 'stop_on_arrival': False,
        'axes': {'body.mass': {'range': [40.0, 149.9, 1.1]},
                 'resistance.wind_speed': {'range': [-8.0, 8.0, 0.4]}},
        'criteria': {'line_criteria': {}}})


def core_ride(rate: float, controller: bool, n: int, ticks: bool = False,
              line: str = 'paper_long_mass', duration: float = 60.0, **more) -> float:
    values = load_params_file(resolve(line))
    if line == 'paper_long_mass':
        values.update({'resistance.drag_area': 0.5, 'brake.max_force': 3000.0})
    values.update({'sim.rate': rate, **more})
    params = Params(values)
    settings = CONTROLLER['settings']
    factory = for_ride if controller else None

    def ride():
        if ticks:  # as the node steps it
            Run(params.replace({'sim.duration': duration})).run_to_end(ticks=True).summary()
        else:
            run_case(params, duration, False, factory, settings)

    ride()  # warm
    times, cpu = [], []
    for _ in range(n):
        start, c0 = time.perf_counter(), time.process_time()
        ride()
        times.append(time.perf_counter() - start)
        cpu.append(time.process_time() - c0)
    return statistics.median(times), statistics.median(cpu)


def _cpu() -> float:
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)  # workers, once joined
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def campaign_time(s, **how) -> tuple[float, float]:
    """Return (rides phase, whole run) wall seconds; note the CPU seconds per case."""
    folder = tempfile.mkdtemp(prefix='slide_sim_bench_')
    try:
        c0 = _cpu()
        result = campaign.run(s, folder, progress=False, **how)
        CPU_PER_CASE.setdefault(repr(sorted(how.items())) + s.name, []).append(
            (_cpu() - c0) / s.n_cases)
        assert result.ran == s.n_cases and not result.table['error'].any()
        return result.ride_seconds, result.seconds
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def medians(pairs) -> tuple[float, float]:
    rides, whole = zip(*pairs, strict=True)
    return statistics.median(rides), statistics.median(whole)


# The kernels a ride's time goes to, counted in plain Python and timed compiled.
PROFILED = ('rhs', '_stages', '_error_norm', '_dense_prepare', 'dense_eval', 'gauge',
            '_values', '_fold_values', 'push_step', '_window', '_refine', '_onset')


def _count_calls() -> None:
    """Print each profiled kernel's calls in one ride of the default line (plain Python)."""
    import cProfile
    import json
    import pstats
    params = Params(load_params_file(resolve('zipline')))
    prof = cProfile.Profile()
    prof.enable()
    run = Run(params).run_to_end()
    prof.disable()
    calls = {name: 0 for name in PROFILED}
    for (_, _, name), (_, n, _, _, _) in pstats.Stats(prof).stats.items():
        if name in calls:
            calls[name] += n
    s = run.summary()
    calls['steps'] = s['integrator_steps'] + s['rejected_steps']
    print(json.dumps(calls))


def profile() -> None:
    """Print where a ride of the default line goes: calls times each kernel's cost."""
    import json
    import subprocess
    import sys

    import numpy as np

    from slide_sim.core import dense, dynamics, extremes
    from slide_sim.core import devices as dev
    from slide_sim.core._jit import njit

    env = {**os.environ, 'SLIDE_SIM_DISABLE_JIT': '1'}
    out = subprocess.run([sys.executable, __file__, '--count-calls'], env=env, check=True,
                         capture_output=True, text=True).stdout
    calls = json.loads(out.splitlines()[-1])
    params = Params(load_params_file(resolve('zipline')))
    run = Run(params.replace({'sim.duration': 30.0})).run_to_end()
    sim = run.sim
    y, P, U = sim.y.copy(), sim.packed, sim._U
    dy = np.empty(len(y))
    starts = np.empty(dev.N_DEV)
    dev.device_starts(P, starts)
    vals, extra = np.empty(extremes.NV), np.empty(extremes.N_EXTRA)
    F = np.zeros((7, len(y)))
    out_y = np.empty(len(y))

    @njit
    def rhs_loop(n, y, P, U, dy):
        for _ in range(n):
            y[0] += 1e-9
            dynamics.rhs(0.0, y, P, U, dy)

    @njit
    def values_loop(n, y, dy, P, starts, vals, extra):
        for _ in range(n):
            extremes._values(y, dy, 1000.0, P, starts, vals, extra)

    @njit
    def dense_loop(n, y, F, out):
        for i in range(n):
            dense.dense_eval(i / n, y, F, out)

    cost = {}
    for name, loop, a in (('rhs', rhs_loop, (y, P, U, dy)),
                          ('_values', values_loop, (y, dy, P, starts, vals, extra)),
                          ('dense_eval', dense_loop, (y, F, out_y))):
        loop(10, *a)
        best = math.inf
        for _ in range(5):
            start = time.perf_counter()
            loop(20000, *a)
            best = min(best, (time.perf_counter() - start) / 20000)
        cost[name] = best
    t_ride, c_ride = core_ride(100.0, False, 9, line='zipline', duration=90.0)
    rhs_int = 12 * calls['steps']   # the stages and the derivative at each step's end
    rhs_dense = 3 * calls['_dense_prepare']
    rhs_fold = calls['rhs'] - rhs_int - rhs_dense
    print(f'profile, one 90 s ride of the default line: {calls["steps"]} steps tried; '
          f'CPU {c_ride * 1e3:.2f} ms')
    print(f'  rhs {cost["rhs"] * 1e6:.2f} us: integration {rhs_int} calls '
          f'{rhs_int * cost["rhs"] * 1e3:.2f} ms, dense outputs {rhs_dense} '
          f'{rhs_dense * cost["rhs"] * 1e3:.2f} ms, read-outs {rhs_fold} '
          f'{rhs_fold * cost["rhs"] * 1e3:.2f} ms')
    print(f'  _values {cost["_values"] * 1e6:.2f} us x {calls["_values"]}: '
          f'{calls["_values"] * cost["_values"] * 1e3:.2f} ms; dense_eval '
          f'{cost["dense_eval"] * 1e6:.3f} us x {calls["dense_eval"]}: '
          f'{calls["dense_eval"] * cost["dense_eval"] * 1e3:.2f} ms; peaks located '
          f'{calls["_refine"]}, onset windows {calls["_onset"]}')


def main() -> None:
    if sys.argv[1:] == ['--count-calls']:
        _count_calls()
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeat', type=int, default=3)
    parser.add_argument('--cases', type=int, default=400, help='cases for the 1 vs 2 workers')
    parser.add_argument('--dask-cases', type=int, default=10_000)
    parser.add_argument('--dask-rate', type=float, default=10.0,
                        help='tick rate (Hz) of the 10 000-case comparison')
    parser.add_argument('--parts', default='core,pool,controller,dask,spec4000,profile',
                        help='which parts to run, comma-separated')
    args = parser.parse_args()
    parts = set(args.parts.split(','))
    print(f'# {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}'
          f', load average {os.getloadavg()[0]:.1f} at start; medians of {args.repeat}')
    if 'core' in parts:
        # A ride without a controller is one call; its figures fold the continuous ride.
        rows = [('paper_long_mass 60 s, no controller, one call', 100.0, False, {}),
                ('zipline 90 s, no controller, one call (a spec4000 case)', 100.0, False,
                 {'line': 'zipline', 'duration': 90.0}),
                ('paper_long_mass 60 s, no controller, 100 Hz ticks', 100.0, False,
                 {'ticks': True}),
                ('paper_long_mass 60 s, example controller in-process, 100 Hz ticks', 100.0,
                 True, {})]
        for what, rate, ctl, more in rows:
            t, c = core_ride(rate, ctl, 5 * args.repeat, **more)
            print(f'core, one ride, {what}: wall {t * 1e3:.2f} ms, CPU '
                  f'{c * 1e3:.2f} ms -> {1 / c:.0f} rides per CPU second')
    for rate in (100.0, 10.0) if 'pool' in parts else ():
        s = spec(args.cases, rate)
        one, two = [], []
        for _ in range(args.repeat):  # alternated, so load drifts hit both alike
            one.append(campaign_time(s, workers=1))
            two.append(campaign_time(s, workers=2))
        r1, w1 = medians(one)
        r2, w2 = medians(two)
        n = args.cases
        c1 = statistics.median(CPU_PER_CASE.pop("[('workers', 1)]" + s.name))
        c2 = statistics.median(CPU_PER_CASE.pop("[('workers', 2)]" + s.name))
        print(f'pool, {n} rides of 60 s at {rate:g} Hz, rides phase: 1 worker {r1:.2f} s '
              f'({n / r1:.0f} rides/s), 2 workers {r2:.2f} s ({n / r2:.0f} rides/s): scaling '
              f'x{r1 / r2:.2f}; whole run {w1:.2f} s vs {w2:.2f} s: x{w1 / w2:.2f}; CPU per '
              f'case (all processes) {c1 * 1e3:.2f} ms vs {c2 * 1e3:.2f} ms')
    if 'controller' in parts:
        n = args.cases // 2
        r, w = medians([campaign_time(spec(n, 100.0, controller=True), workers=2)
                        for _ in range(args.repeat)])
        print(f'pool x2, {n} rides of 60 s at 100 Hz with the controller in-process: rides '
              f'{r:.2f} s ({n / r:.0f} rides/s), whole run {w:.2f} s')
    if 'dask' in parts:
        s = spec(args.dask_cases, args.dask_rate)
        pool, dask = [], []
        for _ in range(args.repeat):
            pool.append(campaign_time(s, workers=2))
            dask.append(campaign_time(s, workers=2, dask='local'))
        rp, wp = medians(pool)
        rd, wd = medians(dask)
        n = args.dask_cases
        print(f'{n} rides of 60 s at {args.dask_rate:g} Hz, rides phase: pool x2 {rp:.2f} s '
              f'({n / rp:.0f} rides/s), Dask LocalCluster x2 {rd:.2f} s ({n / rd:.0f} rides/s): '
              f'Dask overhead {100 * (rd / rp - 1):+.1f} %; whole run {wp:.2f} s vs {wd:.2f} s: '
              f'{100 * (wd / wp - 1):+.1f} %')
    if 'spec4000' in parts:
        s = spec4000()
        runs = [campaign_time(s, workers=2) for _ in range(args.repeat)]
        r, w = medians(runs)
        n = s.n_cases
        cpu = statistics.median(CPU_PER_CASE.pop("[('workers', 2)]" + s.name))
        print(f'spec4000, {n} rides of 90 s of the default line, pool x2: rides {r:.2f} s '
              f'({n / r:.0f} rides/s; runs {", ".join(f"{x:.2f}" for x, _ in runs)} s), whole '
              f'run {w:.2f} s ({n / w:.0f} rides/s); CPU per case (all processes) '
              f'{cpu * 1e3:.2f} ms')
    if 'profile' in parts:
        profile()
    print(f'# load average {os.getloadavg()[0]:.1f} at the end')


if __name__ == '__main__':
    main()
