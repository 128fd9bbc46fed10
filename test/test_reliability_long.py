"""Short CI versions of the reliability benchmarks in bench/reliability.py (same code).

CI checks behaviour only: every step taken, the command applied, nothing lost. The
machine-speed targets (step lateness p99, memory growth, real-time factor) depend on the load
of the machine; ``bench/reliability.py`` reports them against ``reliability.TARGETS``.

Each benchmark runs in a process of its own (``reliability.py WHAT --json``), in a session
of its own: the node it floods or kills, and the participants that see it vanish, are not
this test process. A Fast DDS deadlock there (one was seen in ``rclpy.try_shutdown`` after
a flood) then fails that one test at its timeout instead of freezing the run.
"""

import json
import os
import signal
import subprocess
import sys

from conftest import REPO, killable_env
from mcap.reader import make_reader
import pytest

sys.path.insert(0, os.path.join(REPO, 'bench'))
import reliability  # noqa: E402  (the benchmark module: its targets and verdicts)

BENCH = os.path.join(REPO, 'bench', 'reliability.py')


def bench(what: str, *args: str, timeout: float = 240.0) -> dict | list:
    """Run ``reliability.py what args --json`` in its own process group; return its result."""
    # On a DDS domain of its own, too: what earlier tests killed on the session's domain
    # (shared-memory ports, discovery entries) must not stand between its node and flooder.
    proc = subprocess.Popen([sys.executable, BENCH, what, *args, '--json'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, env=killable_env())
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)   # the bench and whatever it started
        out, err = proc.communicate()
        pytest.fail(f'reliability.py {what} did not end within {timeout} s (a DDS hang?):\n'
                    f'{err[-3000:]}')
    assert proc.returncode == 0, err[-3000:]
    return json.loads(out.strip().splitlines()[-1])


def test_command_flood_takes_every_step_and_applies_the_latest_valid_value():
    r = bench('flood', '--seconds', '2', '--rate', '10000')
    assert r['held_command'] == r['final'] == r['applied_force'], repr(r)
    assert r['refused'] > 0                       # the invalid ones in the flood were refused
    assert r['sim_time'] == pytest.approx(5.0)    # the whole duration was simulated ...
    assert r['steps'] == round(5.0 * r['rate'])   # ... one step at a time, none skipped
    print(reliability.verdicts('flood', r))


def test_kill_9_at_random_moments_leaves_readable_files_at_most_1_s_behind():
    rows = bench('kill', '--times', '3', '--seed', '11')
    for row in rows:
        assert row['messages'] > 0
        # Chunks are flushed every wall second (the simulated flush interval is set huge).
        assert row['lost_s'] <= 1.0 + 0.05, row


def _poses(path):
    """Trolley poses in the file, counted by the mcap library (an independent reader)."""
    with open(path, 'rb') as stream:
        reader = make_reader(stream)
        channels = {c.id for c in reader.get_summary().channels.values()
                    if c.topic.lstrip('/') == 'trolley/pose'}
        return sum(1 for _, channel, _ in reader.iter_messages() if channel.id in channels)


def test_a_long_max_run_stays_finite_and_records_every_step():
    r = bench('long-max', '--minutes', '3')
    assert r['finite'] and r['sim_s'] == pytest.approx(180.0)
    # One pose per step, plus the initial state: nothing lost between the node and the file.
    assert _poses(r['path']) == round(180.0 * r['rate']) + 1
    print(reliability.verdicts('long-max', r))


def test_realtime_with_a_controller_attached_takes_every_step_and_every_command():
    r = bench('long-realtime', '--minutes', str(10.0 / 60.0))  # 10 s
    assert r['sim_s'] == pytest.approx(10.0)
    assert r['steps'] == round(10.0 * r['rate'])  # every step taken, late ones too
    # The controller's answers kept arriving to the end (the last within one step).
    assert r['last_command_s'] >= r['sim_s'] - 1.5 / r['rate']
    print(reliability.verdicts('long-realtime', r))
