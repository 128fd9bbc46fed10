"""Benchmark the zipline_sim node: max-mode real-time factor, realtime lateness, lockstep RTF.

* ``max``: the node in this process, 60 s at 100 Hz; median of N runs, without a subscriber
  (a topic nobody reads is not published) and with a listener process subscribed to every
  state topic, matched before the run starts; then one profiled run (cProfile) to show what
  bounds the figure.
* ``realtime``: 60 s at 100 Hz; step lateness p50/p99 and the drift of simulated against wall
  time at the end.
* ``lockstep``: 60 s at 100 Hz against ``test/scripted_controller.py`` in another process.
* ``record``: ``max`` with and without MCAP recording, alternated run by run in this process;
  the real-time factor of each and their ratio.
* ``bytes``: the per-step encoding alone (``slide_sim.recording.emitter``), without DDS: a
  step's state bytes, and the MarkerArray from its template against the schema-driven
  encoder, alternated, on a massless and a heavy cable; the bytes are checked equal.
* ``riders``: the per-step emit with 1, 2 and 3 riders on one line, alternated.

Run: ``.venv/bin/python bench/node.py max|realtime|lockstep|record|bytes|riders|all`` with
AMENT_PREFIX_PATH set
(``make bench`` does).
"""

import argparse
import cProfile
import os
import platform
import pstats
import statistics
import subprocess
import sys
import time

import rclpy
from rclpy.context import Context
from rclpy.parameter import Parameter

from slide_sim.ros.serve import EXECUTORS, make_executor
from slide_sim.ros.zipline_sim import ZiplineSim

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')
LISTENER = os.path.join(HERE, 'listener.py')
CONTROLLER = os.path.join(REPO, 'test', 'scripted_controller.py')


def run_node(mode, duration=60.0, extra=None, profile=False, readers=False):
    """Run the node in this process; return (wall seconds of the loop, node summary).

    ``readers``: first wait until every state topic has a reader (the listener process):
    a state topic nobody reads is not published, so a run that starts before discovery is
    done would time the publishes to nobody.
    """
    ctx = Context()
    rclpy.init(context=ctx, args=['bench', '--ros-args', '--params-file', CONFIG])
    try:
        values = {'sim.time_mode': mode, 'sim.duration': duration, 'record.enabled': False,
                  **(extra or {})}
        node = ZiplineSim(context=ctx, parameter_overrides=[
            Parameter(k, value=v) for k, v in values.items()])
        ex = make_executor(ctx, node.simulation.params['sim.executor'])
        ex.add_node(node)
        if readers:
            deadline = time.monotonic() + 30.0
            while not all(p.get_subscription_count() for p in node._out.state):
                assert time.monotonic() < deadline, 'the listener did not match every topic'
                ex.spin_once(timeout_sec=0.01)
        profiler = cProfile.Profile() if profile else None
        start = time.perf_counter()
        if profiler:
            profiler.enable()
        node.run(ex)
        if profiler:
            profiler.disable()
        summary = node.summary()
        # From step 0: after the kernel load and, in lockstep, the wait for the controller.
        wall = summary['wall_time_s'] if mode == 'lockstep' else time.perf_counter() - start
        node.close()
        ex.shutdown()
        node.destroy_node()
        return wall, summary, profiler
    finally:
        rclpy.try_shutdown(context=ctx)


def bench_record(repeat):
    import tempfile
    off, on = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeat):
            off.append(run_node('max')[0])
            path = os.path.join(tmp, f'run{i}.mcap')
            on.append(run_node('max', extra={'record.enabled': True, 'record.path': path})[0])
            size = os.path.getsize(path)
    m_off, m_on = statistics.median(off), statistics.median(on)
    print(f'max, 100 Hz, 60 s, recording off: median wall {m_off:.3f} s -> real-time factor '
          f'{60.0 / m_off:.0f}')
    print(f'max, 100 Hz, 60 s, recording on (zstd, every topic): median wall {m_on:.3f} s -> '
          f'real-time factor {60.0 / m_on:.0f}; file {size / 1e6:.2f} MB')
    print(f'cost of recording: wall time x{m_on / m_off:.2f} (medians of {repeat} alternated '
          'runs)')


def bench_max(repeat):
    walls = [run_node('max')[0] for _ in range(repeat)]
    listener = subprocess.Popen([sys.executable, LISTENER], stdout=subprocess.PIPE, text=True)
    time.sleep(2.0)  # let it start and discover
    try:
        walls_sub = [run_node('max', readers=True)[0] for _ in range(repeat)]
    finally:
        listener.terminate()
        received = listener.communicate(timeout=30)[0].strip()
    rtf = 60.0 / statistics.median(walls)
    rtf_sub = 60.0 / statistics.median(walls_sub)
    print(f'max, 100 Hz, 60 s, no subscriber:        median wall {statistics.median(walls):.3f}'
          f' s -> real-time factor {rtf:.0f}  (runs: {", ".join(f"{w:.3f}" for w in walls)})')
    print(f'max, 100 Hz, 60 s, listener on all state: median wall '
          f'{statistics.median(walls_sub):.3f} s -> real-time factor {rtf_sub:.0f}  '
          f'(listener: {received})')
    _, _, profiler = run_node('max', profile=True)
    stats = pstats.Stats(profiler)
    print('profile of one max run (tottime, top 12):')
    stats.sort_stats('tottime').print_stats(12)


def bench_realtime():
    wall, s, _ = run_node('realtime')
    print(f'realtime, 100 Hz, 60 s: wall {wall:.4f} s, drift {(wall - 60.0) / 60.0 * 100:+.4f} %'
          f', step lateness p50 {s["step_lateness_p50_s"] * 1e3:.3f} ms, p99 '
          f'{s["step_lateness_p99_s"] * 1e3:.3f} ms')


def bench_lockstep(repeat):
    walls = {kind: [] for kind in EXECUTORS}
    for _ in range(repeat):
        for kind in EXECUTORS:  # alternated, so that the machine's load hits both alike
            controller = subprocess.Popen([sys.executable, CONTROLLER, '6001'],
                                          stdout=subprocess.DEVNULL)
            try:
                wall, s, _ = run_node('lockstep', extra={'sim.lockstep_timeout': 10.0,
                                                         'sim.executor': kind})
            finally:
                controller.wait(timeout=60)
            assert s['lockstep_timeouts'] == 0, 'the controller missed steps'
            walls[kind].append(wall)
    for kind, values in walls.items():
        median = statistics.median(values)
        print(f'lockstep, 100 Hz, 60 s, scripted controller in another process, {kind} '
              f'executor: median wall {median:.3f} s -> real-time factor {60.0 / median:.1f} '
              f'(runs: {", ".join(f"{w:.3f}" for w in values)})')


def bench_bytes(repeat: int, steps: int = 2000) -> None:
    """Per-step encoding cost, the marker template against the schema encoder, alternated."""
    from slide_sim.core.params import Params
    from slide_sim.core.params_file import load_params_file
    from slide_sim.core.run import Run
    from slide_sim.core.scenarios import resolve
    from slide_sim.messages.markers import CableMarkers
    from slide_sim.recording import cdr
    from slide_sim.recording.emitter import StepEmitter
    for name in ('zipline', 'real_12mm_rope'):
        values = load_params_file(resolve(name))
        values['sim.duration'] = steps / values.get('sim.rate', 100.0)
        run = Run(Params(values))
        emitter = StepEmitter(run)
        reference = CableMarkers(values.get('frame_id', 'world'), run.sim)
        emitter.emit(run)
        state = emitter.state
        ns = state.fill(run.sim)
        poses = (emitter.values['trolley_pose'], emitter.values['payload_pose'])
        assert emitter._marker_bytes.encode(ns, *poses) == cdr.encode(reference.fill(state))
        timings = {'template': [], 'schema encoder': [], 'whole step (emit)': []}
        for _ in range(repeat):
            start = time.perf_counter()
            for _ in range(200):
                emitter._marker_bytes.encode(ns, *poses)
            timings['template'].append((time.perf_counter() - start) / 200)
            start = time.perf_counter()
            for _ in range(200):
                cdr.encode(reference.fill(state))
            timings['schema encoder'].append((time.perf_counter() - start) / 200)
            start = time.perf_counter()
            for _ in range(200):
                emitter.emit(run)
            timings['whole step (emit)'].append((time.perf_counter() - start) / 200)
        for what, values_s in timings.items():
            print(f'{name}: markers by {what}: median {statistics.median(values_s) * 1e6:.1f} '
                  f'us per call ({repeat} runs of 200)')


def bench_riders(repeat: int, calls: int = 500) -> None:
    """Time the per-step emit (state bytes and /tf, no marker step) with 1, 2 and 3 riders.

    Alternated run by run in this process, on the shipped line; the rider count's own part is
    the difference per added rider (its read-out, its share of the pack, its bytes).
    """
    from slide_sim.core.params import Params
    from slide_sim.core.params_file import load_params_file
    from slide_sim.core.scenarios import resolve
    from slide_sim.recording.emitter import StepEmitter
    from slide_sim.recording.riders_run import make_run
    emitters = {}
    for n in (1, 2, 3):
        values = load_params_file(resolve('zipline'))
        values['sim.duration'] = 1.0
        if n > 1:
            values['dispatch.count'] = n
        run = make_run(Params(values))
        run.step()  # k = 1: not a marker step
        emitters[n] = (run, StepEmitter(run, tf=True))
    timings = {n: [] for n in emitters}
    reads = {n: [] for n in emitters}
    for _ in range(repeat):
        for n, (run, emitter) in emitters.items():
            start = time.perf_counter()
            for _ in range(calls):
                emitter.emit(run)
            timings[n].append((time.perf_counter() - start) / calls)
            # The core's part: the read-out of every rider (one rider's is cached per state).
            start = time.perf_counter()
            for _ in range(calls):
                emitter._read(run.sim)
            reads[n].append((time.perf_counter() - start) / calls)
    medians = {n: statistics.median(t) for n, t in timings.items()}
    own = {n: medians[n] - statistics.median(reads[n]) for n in medians}
    for n, m in medians.items():
        print(f'riders: {n}: emit median {m * 1e6:.1f} us per step ({repeat} runs of {calls}), '
              f'of which the read-outs {(m - own[n]) * 1e6:.1f} us and the rest (pack, copy) '
              f"{own[n] * 1e6:.1f} us = {own[n] / own[1]:.2f}x one rider's")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('what', choices=('max', 'record', 'realtime', 'lockstep', 'bytes',
                                         'riders', 'all'))
    parser.add_argument('--repeat', type=int, default=5)
    args = parser.parse_args()
    print(f'machine: {platform.machine()}, {os.cpu_count()} cores, {platform.platform()}, '
          f'Python {platform.python_version()}')
    if args.what in ('max', 'all'):
        bench_max(args.repeat)
    if args.what in ('record', 'all'):
        bench_record(args.repeat)
    if args.what in ('lockstep', 'all'):
        bench_lockstep(max(1, args.repeat // 2))
    if args.what in ('realtime', 'all'):
        bench_realtime()
    if args.what in ('bytes', 'all'):
        bench_bytes(args.repeat)
    if args.what in ('riders', 'all'):
        bench_riders(args.repeat)


if __name__ == '__main__':
    main()
