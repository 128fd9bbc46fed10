"""Short CI versions of the reliability benchmarks in bench/reliability.py (same code).

CI checks behaviour only: every step taken, the command applied, nothing lost. The
machine-speed targets (step lateness p99, memory growth, real-time factor) depend on the load
of the machine; ``bench/reliability.py`` reports them against ``reliability.TARGETS``.
"""

import os
import sys

from conftest import REPO
from mcap.reader import make_reader
import pytest

sys.path.insert(0, os.path.join(REPO, 'bench'))
import reliability  # noqa: E402  (the benchmark module, run here with small sizes)


def test_command_flood_takes_every_step_and_applies_the_latest_valid_value():
    r = reliability.flood(seconds=2.0, rate=10000.0)
    assert r['held_command'] == r['final'] == r['applied_force']
    assert r['refused'] > 0                       # the invalid ones in the flood were refused
    assert r['sim_time'] == pytest.approx(5.0)    # the whole duration was simulated ...
    assert r['steps'] == round(5.0 * r['rate'])   # ... one step at a time, none skipped
    print(reliability.verdicts('flood', r))


def test_kill_9_at_random_moments_leaves_readable_files_at_most_1_s_behind():
    rows = reliability.kill(times=3, seed=11)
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
    r = reliability.long_max(minutes=3.0)
    assert r['finite'] and r['sim_s'] == pytest.approx(180.0)
    # One pose per step, plus the initial state: nothing lost between the node and the file.
    assert _poses(r['path']) == round(180.0 * r['rate']) + 1
    print(reliability.verdicts('long-max', r))


def test_realtime_with_a_controller_attached_takes_every_step_and_every_command():
    r = reliability.long_realtime(minutes=10.0 / 60.0)  # 10 s
    assert r['sim_s'] == pytest.approx(10.0)
    assert r['steps'] == round(10.0 * r['rate'])  # every step taken, late ones too
    # The controller's answers kept arriving to the end (the last within one step).
    assert r['last_command_s'] >= r['sim_s'] - 1.5 / r['rate']
    print(reliability.verdicts('long-realtime', r))
