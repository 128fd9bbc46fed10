"""DDS domains for killed nodes: valid, never the caller's, never one in use; the suite at 150.

A user whose own ROS_DOMAIN_ID was 133 or more broke the kill -9 tests (the caller's domain +
100 is above Fast DDS's 232), and a fixed range could land on someone's domain.
"""

import os
import subprocess
import sys

from conftest import REPO, killable_env
import pytest
from rosutil import start

from slide_sim.ros import domains


def test_free_domain_is_valid_and_never_the_callers(monkeypatch):
    for own in ('0', '21', '132', '133', '150', '232'):
        monkeypatch.setenv('ROS_DOMAIN_ID', own)
        for seed in range(0, 400, 37):
            d = domains.free_domain(seed=seed)
            assert domains.FIRST_PRIVATE <= d <= domains.MAX_DOMAIN and d != int(own)
        assert int(killable_env()['ROS_DOMAIN_ID']) not in (int(own),)
        assert int(killable_env()['ROS_DOMAIN_ID']) <= domains.MAX_DOMAIN


def test_free_domain_skips_a_domain_a_live_node_is_on():
    # A real participant on a domain of ours: the probe must see its discovery port.
    taken = domains.free_domain()
    assert not domains.in_use(taken)
    proc = start('zipline_sim', '--ros-args', '-p', 'sim.time_mode:=realtime',
                 '-p', 'sim.duration:=0.0', '-p', 'record.enabled:=false',
                 env={**os.environ, 'ROS_DOMAIN_ID': str(taken)})
    try:
        import time
        deadline = time.monotonic() + 60
        while not domains.in_use(taken):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, 'the node never bound its discovery port'
            time.sleep(0.2)
        # A scan that would start at that very domain goes past it.
        start_at = taken - domains.FIRST_PRIVATE
        assert domains.free_domain(seed=start_at) != taken
    finally:
        proc.terminate()
        proc.communicate(timeout=60)


def test_free_domain_says_when_none_is_left(monkeypatch):
    monkeypatch.setattr(domains, 'in_use', lambda d: True)
    with pytest.raises(RuntimeError, match='no free DDS domain'):
        domains.free_domain()


@pytest.mark.timeout(900)
def test_the_kill_9_and_recover_tests_pass_for_a_user_on_domain_150():
    # The real tests, in a pytest of their own with the user's domain set to 150 (the case
    # that failed on the colcon route: 150 + 100 is no domain).
    env = {**os.environ, 'ROS_DOMAIN_ID': '150'}
    env.pop('PYTEST_ADDOPTS', None)  # colcon's (its junit file, -q) are the outer run's
    for name in [n for n in env if n.startswith('PYTEST_XDIST')]:
        env.pop(name)               # those of an xdist worker running this test
    out = subprocess.run(
        [sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
         'test/test_recording.py::test_kill_9_leaves_a_file_readable_up_to_its_last_flush',
         'test/test_recover.py'],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=840)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-2000:]
    assert ' passed' in out.stdout and 'failed' not in out.stdout, out.stdout[-2000:]
    assert 'Unknown config option: timeout' not in out.stdout + out.stderr  # timeouts on
