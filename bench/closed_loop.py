"""Benchmark: a 60 s descent in lockstep at 100 Hz with the example brake controller.

In-process (the controller node in the simulator's executor) and in a separate process
(``brake_controller``); the paper's line with an 80 kg rider; recording off; median of N.

``connect``: the lockstep handshake against discovery timing. The simulator and a controller
process that brakes from the first state, started in each order (``ORDERS``), N times each:
every run must have no lockstep timeout and the same trajectory to the bit
(test/test_node_connect.py runs a few of each in CI).

Run: ``.venv/bin/python bench/closed_loop.py [--repeat N]`` or
``bench/closed_loop.py connect [--repeat 20]``, with AMENT_PREFIX_PATH set.
"""

import argparse
import os
import platform
import re
import signal
import statistics
import subprocess
import sys
import time

import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter

from slide_sim.core.params import SPEC_BY_NAME
from slide_sim.core.params_file import load_params_file
from slide_sim.core.scenarios import resolve
from slide_sim.ros.brake_controller import BrakeController
from slide_sim.ros.serve import EXECUTORS, make_executor
from slide_sim.ros.zipline_sim import ZiplineSim

CONTROLLER = {'rider.mass': 85.0, 'gravity': 10.0}


def scenario():
    values = load_params_file(resolve('paper_long_mass'))
    values.update({'body.mass': 80.0, 'trolley.mass': 5.0, 'body.pendulum_length': 1.0,
                   'body.radius_of_gyration': 0.3, 'brake.max_force': 3000.0,
                   'brake.time_constant': 0.1, 'sim.time_mode': 'lockstep',
                   'sim.duration': 60.0, 'sim.lockstep_timeout': 10.0,
                   'record.enabled': False})
    return [Parameter(k, value=SPEC_BY_NAME[k].coerce(v)) for k, v in values.items()]


def once(separate: bool, kind: str) -> float:
    ctx = Context()
    rclpy.init(context=ctx, args=['bench'])
    process = None
    try:
        sim = ZiplineSim(context=ctx, parameter_overrides=scenario())
        ex = make_executor(ctx, kind)
        ex.add_node(sim)
        if separate:
            args = [os.path.join(os.path.dirname(sys.executable), 'brake_controller'),
                    '--ros-args', '-p', 'use_sim_time:=true']
            for k, v in CONTROLLER.items():
                args += ['-p', f'{k}:={v}']
            process = subprocess.Popen(args, stdout=subprocess.DEVNULL,
                                       stderr=subprocess.DEVNULL)
            # Let it start and connect; the lockstep wait then begins at step 0.
            while sim.count_publishers('brake/command') == 0:
                ex.spin_once(timeout_sec=0.05)
        else:
            ctl = BrakeController(context=ctx, parameter_overrides=[
                Parameter('use_sim_time', value=True),
                *[Parameter(k, value=v) for k, v in CONTROLLER.items()]])
            ex.add_node(ctl)
        sim.run(ex)
        wall = sim.summary()['wall_time_s']  # from step 0, after the connect wait
        assert sim.lockstep.timeouts == 0, 'the controller missed steps'
        ex.shutdown()
        sim.destroy_node()
        return wall
    finally:
        if process is not None:
            process.terminate()
            process.wait(timeout=10)
        rclpy.try_shutdown(context=ctx)


HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')
SCRIPTED = os.path.join(REPO, 'test', 'scripted_controller.py')
# The controller relative to the simulator: started 0.5 s before it, at the same instant,
# 0.5 s after it, and only after the simulator gave up waiting and published state 0.
ORDERS = ('before', 'same', 'after', 'late')


def _bin(name: str) -> str:
    from ament_index_python.packages import get_package_prefix
    return os.path.join(get_package_prefix('slide_sim'), 'lib', 'slide_sim', name)


def _first_clock(timeout: float) -> bool:
    """Wait (in a context of our own) until the simulator has published its state 0."""
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock
    ctx = Context()
    rclpy.init(context=ctx, args=['connect_probe'])
    try:
        node = Node('connect_probe', context=ctx)
        seen = []
        node.create_subscription(Clock, '/clock', seen.append, 10)
        ex = make_executor(ctx, 'single_threaded')
        ex.add_node(node)
        deadline = time.monotonic() + timeout
        while not seen and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        ex.shutdown()
        node.destroy_node()
        return bool(seen)
    finally:
        rclpy.try_shutdown(context=ctx)


def connect(order: str, steps: int = 50, brake: float = 300.0, timeout: float = 8.0) -> dict:
    """One lockstep run of ``steps`` steps with the controller started ``order``.

    Returns the states the controller answered before the last (hex-exact rows ``t u w``;
    each of them was answered, or the simulator would not have stepped on), the simulator's
    lockstep timeouts (from its summary line) and both exit codes.
    """
    if order not in ORDERS:
        raise ValueError(f'order {order!r}: one of {ORDERS}')
    sim_cmd = [_bin('zipline_sim'), '--ros-args', '--params-file', CONFIG,
               '-p', 'sim.time_mode:=lockstep', '-p', f'sim.duration:={steps / 100.0}',
               '-p', f'sim.lockstep_timeout:={timeout}', '-p', 'body.pendulum_length:=0.0',
               '-p', 'record.enabled:=false']
    ctl_cmd = [sys.executable, SCRIPTED, str(steps + 1), str(brake)]

    def popen(cmd):
        return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True)
    procs = []
    try:
        if order in ('before', 'same'):
            procs.append(popen(ctl_cmd))
            if order == 'before':
                time.sleep(0.5)
            procs.insert(0, popen(sim_cmd))
        else:
            procs.append(popen(sim_cmd))
            if order == 'after':
                time.sleep(0.5)
            elif not _first_clock(60.0):
                raise RuntimeError('the simulator published no state 0 within 60 s')
            procs.append(popen(ctl_cmd))
        sim, ctl = procs
        sim_out, sim_err = sim.communicate(timeout=120)
        try:
            ctl_out, _ = ctl.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            # The last state can be lost as the simulator exits (nothing waits for its
            # answer); the controller then waits for it: stop it, it prints what it had.
            ctl.send_signal(signal.SIGINT)
            try:
                ctl_out, _ = ctl.communicate(timeout=30)
            except subprocess.TimeoutExpired:
                # It has printed its rows (in its finally) and hangs on its way out (seen
                # once, with a benchmark beside the tests): kill it; communicate keeps them.
                ctl.kill()
                ctl_out, _ = ctl.communicate()
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.communicate()
    log = sim_out + sim_err
    found = re.search(r'lockstep timeouts: (\d+)', log)
    return {'order': order, 'sim_code': sim.returncode, 'controller_code': ctl.returncode,
            'timeouts': int(found.group(1)) if found else None,
            'rows': [tuple(float.fromhex(v) for v in line.split())
                     for line in ctl_out.splitlines()][:steps], 'log': log}


def connect_bench(repeat: int) -> bool:
    """Run every order ``repeat`` times; print the verdict of each; True if all held."""
    reference = None
    ok = True
    for order in ORDERS:
        bad = 0
        for _ in range(repeat):
            r = connect(order)
            reference = reference or r['rows']
            if r['sim_code'] != 0 or r['timeouts'] != 0 or r['rows'] != reference:
                bad += 1
        ok = ok and bad == 0
        print(f'controller started {order:<6}: {repeat - bad} of {repeat} runs with no '
              'lockstep timeout and the reference trajectory')
    return ok


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('what', nargs='?', choices=('speed', 'connect'), default='speed')
    parser.add_argument('--repeat', type=int)
    args = parser.parse_args()
    print(f'machine: {platform.machine()}, {os.cpu_count()} cores, {platform.platform()}, '
          f'Python {platform.python_version()}')
    if args.what == 'connect':
        sys.exit(0 if connect_bench(args.repeat or 20) else 1)
    args.repeat = args.repeat or 3
    for separate in (False, True):
        walls = {kind: [] for kind in EXECUTORS}
        for _ in range(args.repeat):
            for kind in EXECUTORS:  # alternated: the machine's load hits both alike
                walls[kind].append(once(separate, kind))
        where = 'in another process' if separate else 'in-process'
        for kind, values in walls.items():
            median = statistics.median(values)
            runs = ', '.join(f'{w:.3f}' for w in values)
            print(f'lockstep 60 s at 100 Hz, controller {where}, simulator on the {kind} '
                  f'executor: median wall {median:.3f} s -> real-time factor '
                  f'{60.0 / median:.1f} (runs: {runs})')


if __name__ == '__main__':
    main()
