"""Benchmark: what one 10 ms tick costs at each layer of the core, in microseconds.

Four loops of 6000 ticks (a 60 s ride of ``paper_long_mass`` at 100 Hz, no devices):
- ``kernel``: the compiled tick (``integrator.tick``) called straight, as the simulator does;
- ``Simulator.step_to``: the same ticks through the simulator (checks, clamp, brake fault);
- ``Run.step``: through the run (events, command faults, the stale policy, the stop rules);
- ``Run.step + controller``: with the example braking-curve law in-process, as a campaign
  ride with a controller runs.

The differences between the rows are the Python of each layer.  Each figure is the least of
``--repeat`` loops: on this shared machine the median swings by +-40 % between runs, the
least much less.  Compare two trees by running this once in each, alternated
(``PYTHONPATH=TREE python -P bench/ticks.py``).
"""

import argparse
import os
import time

import slide_sim
from slide_sim.campaign.ride import make_brake
from slide_sim.control.braking_curve import for_ride
from slide_sim.core import integrator as itg
from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file
from slide_sim.core.run import Run
from slide_sim.core.scenarios import resolve
from slide_sim.core.simulator import Simulator

TICKS = 6000
SETTINGS = {'zone.start': 300.0, 'zone.stop': 560.0}


def params() -> Params:
    values = load_params_file(resolve('paper_long_mass'))
    values.update({'resistance.drag_area': 0.5, 'sim.rate': 100.0, 'brake.max_force': 3000.0,
                   'sim.duration': 60.0})
    return Params(values)


def kernel(p):
    sim = Simulator(p)
    ctl = sim._ctl
    start = time.perf_counter()
    for k in range(1, TICKS + 1):
        ctl[itg.C_T_END] = k * 0.01
        itg.tick(sim._y, sim._P, sim._U, ctl, sim._K, sim._ext, sim._dy)
    return time.perf_counter() - start


def step_to(p):
    sim = Simulator(p)
    start = time.perf_counter()
    for k in range(1, TICKS + 1):
        sim.step_to(k * 0.01, 0.0)
    return time.perf_counter() - start


def run_step(p):
    run = Run(p)
    start = time.perf_counter()
    for _ in range(TICKS):
        run.step()
    return time.perf_counter() - start


def run_step_controller(p):
    run = Run(p, controller=make_brake(for_ride, p, SETTINGS))
    start = time.perf_counter()
    for _ in range(TICKS):
        run.step()
    return time.perf_counter() - start


ROWS = [('kernel', kernel), ('Simulator.step_to', step_to), ('Run.step', run_step),
        ('Run.step + controller', run_step_controller)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeat', type=int, default=9)
    args = parser.parse_args()
    p = params()
    print(f'# {slide_sim.__file__}; load average {os.getloadavg()[0]:.2f} at start; '
          f'least of {args.repeat} loops of {TICKS} ticks')
    times = {name: [] for name, _ in ROWS}
    for _, fn in ROWS:
        fn(p)  # the kernels load
    for _ in range(args.repeat):  # interleaved, so a slow spell hits every row
        for name, fn in ROWS:
            times[name].append(fn(p))
    for name, _ in ROWS:
        print(f'{name}: {min(times[name]) / TICKS * 1e6:.2f} us per tick')
    print(f'# load average {os.getloadavg()[0]:.2f} at the end')


if __name__ == '__main__':
    main()
