"""Benchmark: design-campaign throughput, side by side in one run; medians of N repeats.

* the core alone: one 60 s ride of the paper's massless line (no controller), in-process, at
  the shipped 100 Hz tick and at a 10 Hz tick, and with the example controller in-process;
* rides/s of a campaign on a local pool of 1 and of 2 workers (the scaling), 60 s rides;
* a Dask LocalCluster (2 worker processes) against the local pool (2 workers) on 10 000 cases.

Each campaign is timed twice: the rides (from the executor's start, pool or cluster start-up
included, to the last row in the journal) and the whole ``slide_sim.campaign.run`` (checks,
the probe ride, the rides, the tables, the plots and the report).  Run:
``.venv/bin/python bench/campaign.py [--repeat N] [--cases N] [--dask-cases N]``.
"""

import argparse
import os
import platform
import resource
import shutil
import statistics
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


def core_ride(rate: float, controller: bool, n: int, ticks: bool = False, **more) -> float:
    values = load_params_file(resolve('paper_long_mass'))
    values.update({'resistance.drag_area': 0.5, 'sim.rate': rate, 'brake.max_force': 3000.0,
                   **more})
    params = Params(values)
    settings = CONTROLLER['settings']
    factory = for_ride if controller else None

    def ride():
        if ticks:  # as the node steps it
            Run(params.replace({'sim.duration': 60.0})).run_to_end(ticks=True).summary()
        else:
            run_case(params, 60.0, False, factory, settings)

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeat', type=int, default=3)
    parser.add_argument('--cases', type=int, default=400, help='cases for the 1 vs 2 workers')
    parser.add_argument('--dask-cases', type=int, default=10_000)
    parser.add_argument('--dask-rate', type=float, default=10.0,
                        help='tick rate (Hz) of the 10 000-case comparison')
    parser.add_argument('--parts', default='core,pool,controller,dask',
                        help='which parts to run, comma-separated')
    args = parser.parse_args()
    parts = set(args.parts.split(','))
    print(f'# {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}'
          f', load average {os.getloadavg()[0]:.1f} at start; medians of {args.repeat}')
    if 'core' in parts:
        # A ride without a controller is one call; read out on the 100 Hz grid, and
        # on a 1 Hz grid: about the integration alone, the reference of the 2x target.
        rows = [('no controller, one call, figures sampled at 100 Hz', 100.0, False, {}),
                ('no controller, one call, figures sampled at 1 Hz', 100.0, False,
                 {'integrator.sample_rate': 1.0}),
                ('no controller, 100 Hz ticks', 100.0, False, {'ticks': True}),
                ('example controller in-process, 100 Hz ticks', 100.0, True, {})]
        for what, rate, ctl, more in rows:
            t, c = core_ride(rate, ctl, 5 * args.repeat, **more)
            print(f'core, one 60 s ride, {what}: wall {t * 1e3:.2f} ms, CPU '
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
    print(f'# load average {os.getloadavg()[0]:.1f} at the end')


if __name__ == '__main__':
    main()
