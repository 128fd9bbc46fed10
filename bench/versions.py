"""Side by side: the node's real-time factor in this tree and in another install of slide_sim.

    .venv/bin/python bench/versions.py --other /path/to/other/.venv/bin/python [--repeat 5]

Runs one case at a time in a fresh process of each interpreter, alternated (so the load of a
shared machine hits both alike), and prints the medians and their ratio. Cases: ``max``
without a subscriber, ``max`` recording every topic, ``lockstep`` with
``test/scripted_controller.py`` in another process, and the example ``brake_controller``
in lockstep on the paper's line (``bench/closed_loop.py``'s ride): ``inproc`` in the
simulator's executor, ``example`` in another process (the other install's own
``brake_controller``). The node's code is found by import, so the other install may be an
older layout (``slide_sim.zipline_sim``); the closed-loop cases need the layered one.
"""

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')
CONTROLLER = os.path.join(REPO, 'test', 'scripted_controller.py')

# Run inside the interpreter under test: one 60 s run, print the wall seconds from step 0.
ONE_RUN = r"""
import sys, time
import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter
try:
    from slide_sim.ros.zipline_sim import ZiplineSim
    from slide_sim.ros.serve import make_executor
except ImportError:  # the layout before the layered package
    from slide_sim.zipline_sim import ZiplineSim
    make_executor = None
from rclpy.executors import SingleThreadedExecutor
mode, config, record = sys.argv[1], sys.argv[2], sys.argv[3]
ctx = Context()
rclpy.init(context=ctx, args=['bench', '--ros-args', '--params-file', config])
values = {'sim.time_mode': mode, 'sim.duration': 60.0, 'sim.lockstep_timeout': 10.0,
          'record.enabled': record != '', 'record.path': record, 'record.overwrite': True}
node = ZiplineSim(context=ctx, parameter_overrides=[
    Parameter(k, value=v) for k, v in values.items()])
ex = (make_executor(ctx, node.simulation.params['sim.executor']) if make_executor
      else SingleThreadedExecutor(context=ctx))
ex.add_node(node)
start = time.perf_counter()
node.run(ex)
wall = time.perf_counter() - start
s = node.summary()
if mode == 'lockstep':  # from step 0, after the wait for the controller
    wall = s['wall_time_s'] if make_executor else time.perf_counter() - node.loop_started
print('WALL', wall, s['lockstep_timeouts'])
node.close()
node.destroy_node()
rclpy.try_shutdown(context=ctx)
"""

# The example controller's cases: bench/closed_loop.py's ride, in the interpreter under test.
ONE_CLOSED_LOOP = r"""
import sys
sys.path.insert(0, sys.argv[2])
import closed_loop
print('WALL', closed_loop.once(sys.argv[1] == 'example', 'events'), 0)
"""
CLOSED_LOOP = ('inproc', 'example')
# ``python -c`` puts the working directory first on sys.path: run from this repository, both
# interpreters would import this tree's slide_sim, not their own installs. -P leaves it out
# (and the runs start elsewhere besides).
ISOLATED = ('-P', '-c')
NEUTRAL = tempfile.gettempdir()


def one(python: str, mode: str, record: str, config: str = CONFIG) -> float:
    if mode in CLOSED_LOOP:
        out = subprocess.run([python, *ISOLATED, ONE_CLOSED_LOOP, mode, HERE],
                             capture_output=True, text=True, timeout=600, cwd=NEUTRAL)
        return _wall(python, mode, out)
    controller = None
    if mode == 'lockstep':
        controller = subprocess.Popen([python, CONTROLLER, '6001'], stdout=subprocess.DEVNULL)
    try:
        out = subprocess.run([python, *ISOLATED, ONE_RUN, mode, config, record],
                             capture_output=True, text=True, timeout=600, cwd=NEUTRAL)
    finally:
        if controller is not None:
            controller.wait(timeout=60)
    return _wall(python, mode, out)


def _wall(python: str, mode: str, out) -> float:
    line = [x for x in out.stdout.splitlines() if x.startswith('WALL')]
    if not line:
        raise RuntimeError(f'{python} {mode}: {out.stderr[-2000:]}')
    _, wall, timeouts = line[-1].split()
    if int(timeouts):
        raise RuntimeError(f'{python} {mode}: {timeouts} lockstep timeouts')
    return float(wall)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--other', required=True, help="the other install's python")
    parser.add_argument('--repeat', type=int, default=5)
    parser.add_argument('--cases', default='max,record,lockstep')
    parser.add_argument('--config', default=CONFIG,
                        help="the ride's params file for this tree (default: "
                             "config/zipline.yaml)")
    parser.add_argument('--other-config', default=None,
                        help="the ride's params file for the other install (an older tree may "
                             "not know this tree's parameters; default: --config)")
    args = parser.parse_args()
    print(f'load average before: {os.getloadavg()[0]:.2f}')
    print(f'machine: {platform.machine()}, {os.cpu_count()} cores, {platform.platform()}, '
          f'Python {platform.python_version()}')
    pythons = {'this': sys.executable, 'other': args.other}
    for name, python in pythons.items():  # the install each one runs, to be sure
        where = subprocess.run([python, *ISOLATED, 'import slide_sim; print(slide_sim.__file__)'],
                               capture_output=True, text=True, cwd=NEUTRAL).stdout.strip()
        print(f'{name}: {python} runs {os.path.dirname(where)}')
    configs = {'this': os.path.abspath(args.config),  # the runs start in the temp directory
               'other': os.path.abspath(args.other_config or args.config)}
    with tempfile.TemporaryDirectory() as tmp:
        for case in args.cases.split(','):
            mode = case if case in ('lockstep', *CLOSED_LOOP) else 'max'
            walls = {name: [] for name in pythons}
            for i in range(args.repeat):
                for name, python in pythons.items():
                    record = os.path.join(tmp, f'{name}{i}.mcap') if case == 'record' else ''
                    walls[name].append(one(python, mode, record, configs[name]))
            med = {name: statistics.median(v) for name, v in walls.items()}
            print(f'{case:<9} this: median {med["this"]:.3f} s -> RTF {60 / med["this"]:.1f}'
                  f' | other: median {med["other"]:.3f} s -> RTF {60 / med["other"]:.1f}'
                  f' | this/other speed x{med["other"] / med["this"]:.2f} '
                  f'(runs this {", ".join(f"{w:.3f}" for w in walls["this"])}; other '
                  f'{", ".join(f"{w:.3f}" for w in walls["other"])})', flush=True)
    print(f'load average after: {os.getloadavg()[0]:.2f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
