"""Realtime stepping under a flood of brake commands: state rate and command latency.

    flood.py                     # the issue's table: 10 runs, realtime 100 Hz, a flood of
                                 # invalid commands as fast as rclpy publishes (~25 000/s)
    flood.py --runs 3 --sweep    # floods of 1 000, 10 000 and 50 000/s (mixed: 1 in 10
                                 # invalid, valid ones carry their send time), each alone
                                 # and with the example controller at 100 Hz alongside

The simulator runs in this process (its executor as ``sim.executor`` says), the flooder in
another (bench/flooder.py), each run on a DDS domain of its own. The state rate is the steps
taken per wall second while the flood lasted (from the first step on); a command's latency
is from its publish to the start of the step that holds it (valid commands only; "latest
wins", so most are overtaken before a step and never held). With the controller: the states
it answered and how many of its answers the simulator took (the flood is invalid then, so a
valid command is an answer).
Machine-speed figures: bench/RESULTS.md, never asserted in tests.
"""

import argparse
import os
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
from slide_sim.ros.domains import free_domain
from slide_sim.ros.serve import make_executor
from slide_sim.ros.zipline_sim import ZiplineSim

HERE = os.path.dirname(os.path.abspath(__file__))
RATE_HZ = 100.0


def _matched(sim) -> bool:
    return sim._command_sub.get_publisher_count() > 0


def one_run(flood_rate: float, seconds: float, controller: bool, mode: str) -> dict:
    """One realtime run with a flooder (``flood_rate`` 0: as fast as it can); its figures."""
    domain = free_domain()
    ctx = Context()
    rclpy.init(context=ctx, args=['flood'], domain_id=domain)
    proc = None
    try:
        values = {**load_params_file(resolve('paper_long_mass')), 'sim.time_mode': 'realtime',
                  'sim.rate': RATE_HZ, 'sim.duration': seconds + 1.5, 'record.enabled': False,
                  'brake.command_timeout': 0.0}
        sim = ZiplineSim(context=ctx, parameter_overrides=[
            Parameter(k, value=SPEC_BY_NAME[k].coerce(v)) for k, v in values.items()])
        ex = make_executor(ctx, sim.simulation.params['sim.executor'])
        ex.add_node(sim)
        ctl = None
        answers = []
        if controller:
            ctl = BrakeController(context=ctx, parameter_overrides=[
                Parameter('use_sim_time', value=True), Parameter('zone.start', value=0.0)])
            publish = ctl._publish

            def counted(force):
                answers.append(force)
                publish(force)
            ctl._publish = counted
            ex.add_node(ctl)
        run = sim.simulation
        steps, taken = [], []
        step, offer = run.step, run.offer_command

        def timed_step():
            steps.append((time.perf_counter(), run.brake.value))
            step()

        def counted_offer(value):
            ok = offer(value)
            if ok:
                taken.append(value)
            return ok
        run.step, run.offer_command = timed_step, counted_offer
        proc = subprocess.Popen(
            [sys.executable, os.path.join(HERE, 'flooder.py'), str(flood_rate), str(seconds),
             '0.0', mode], stdout=subprocess.PIPE, text=True,
            env={**os.environ, 'ROS_DOMAIN_ID': str(domain)})
        deadline = time.monotonic() + 60.0
        while not _matched(sim) and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        sim.run(ex)
        out = proc.communicate(timeout=60)[0].split('\n')
        sent = int(out[0].split()[1])
        start, end = (float(v) for v in out[1].split()[1:3])
        # From the later of the flood's start and the first step: the node starts its clock
        # (after a garbage collection) once the flooder has matched, and the flood at once.
        start = max(start, steps[0][0]) if steps else start
        inside = [t for t, _ in steps if start <= t <= end]
        latencies, held = [], None
        if mode == 'mixed':
            for t, value in steps:
                if value != held and value > 1.0:  # a send time: the first step that holds it
                    latencies.append(t - value)
                held = value
        row = {'sent': sent, 'flood_s': end - start, 'sent_per_s': sent / (end - start),
               'state_per_s': len(inside) / (end - start), 'steps': len(steps),
               'refused': run.brake.rejected, 'load1': os.getloadavg()[0]}
        if latencies:
            q = statistics.quantiles(latencies, n=100) if len(latencies) > 1 else latencies * 99
            row.update(latency_p50_ms=statistics.median(latencies) * 1e3,
                       latency_p99_ms=q[98] * 1e3, held=len(latencies))
        if controller:
            row.update(answered=len(answers), answers_taken=len(taken), steps_total=run.k)
        if ctl is not None:
            ctl.destroy_node()
        ex.shutdown()
        sim.destroy_node()
        return row
    finally:
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()
        rclpy.try_shutdown(context=ctx)


def table(runs: int, seconds: float) -> None:
    """Print the state rate per run: realtime 100 Hz, a max-rate flood of invalid commands."""
    print(f'realtime {RATE_HZ:g} Hz, flood of invalid brake/command as fast as rclpy '
          f'publishes, {seconds:g} s per run; load average before: {os.getloadavg()}')
    print('| run | commands sent | sent/s | state/s | within 100 ± 5 | load1 |')
    print('|---|---|---|---|---|---|')
    rates = []
    for i in range(runs):
        r = one_run(0.0, seconds, False, 'invalid')
        rates.append(r['state_per_s'])
        ok = abs(r['state_per_s'] - RATE_HZ) <= 5.0
        print(f'| {i + 1} | {r["sent"]} | {r["sent_per_s"]:.0f} | {r["state_per_s"]:.1f} | '
              f'{"yes" if ok else "NO"} | {r["load1"]:.2f} |', flush=True)
    inside = sum(1 for v in rates if abs(v - RATE_HZ) <= 5.0)
    print(f'{inside} of {runs} runs at 100 ± 5 states/s; median {statistics.median(rates):.1f}; '
          f'min {min(rates):.1f}; load average after: {os.getloadavg()}')


def sweep(runs: int, seconds: float) -> None:
    """Print floods of 1 000, 10 000, 50 000/s: alone (mixed), with the controller (invalid)."""
    print(f'realtime {RATE_HZ:g} Hz, {seconds:g} s per run, medians of {runs} runs; '
          f'load average before: {os.getloadavg()}')
    print('| flood/s asked | sent/s | controller | state/s | latency p50 ms | p99 ms | '
          'answered / taken / steps | load1 |')
    print('|---|---|---|---|---|---|---|---|')
    for rate in (1000.0, 10000.0, 50000.0):
        for controller in (False, True):
            rows = [one_run(rate, seconds, controller, 'invalid' if controller else 'mixed')
                    for _ in range(runs)]

            def med(key, rows=rows):
                vals = [r[key] for r in rows if key in r]
                return statistics.median(vals) if vals else float('nan')
            lat = ('-', '-') if controller else (f'{med("latency_p50_ms"):.2f}',
                                                 f'{med("latency_p99_ms"):.2f}')
            ans = ('; '.join(f'{r["answered"]}/{r["answers_taken"]}/{r["steps_total"]}'
                             for r in rows) if controller else '-')
            print(f'| {rate:.0f} | {med("sent_per_s"):.0f} | {"yes" if controller else "no"} | '
                  f'{med("state_per_s"):.1f} | {lat[0]} | {lat[1]} | {ans} | '
                  f'{med("load1"):.2f} |', flush=True)
    print(f'load average after: {os.getloadavg()}')


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--runs', type=int, default=10)
    parser.add_argument('--seconds', type=float, default=5.0)
    parser.add_argument('--sweep', action='store_true')
    args = parser.parse_args()
    (sweep if args.sweep else table)(args.runs, args.seconds)


if __name__ == '__main__':
    main()
