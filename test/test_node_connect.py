"""Lockstep is immune to discovery timing: no timeout, the same trajectory, whatever the order.

The simulator and a controller process that brakes from the very first state (so a lost
state 0 shows in the trajectory, not only in a count) are started in every order of
``bench/closed_loop.py``'s ``ORDERS``: the controller 0.5 s before the simulator, at the same
instant, 0.5 s after, and only after the simulator gave up waiting for it and published
state 0 to nobody. Every run must log ``lockstep timeouts: 0`` and answer the same states to
the bit. CI runs ``REPEAT`` of each; ``bench/closed_loop.py connect`` runs 20 of each.
"""

import os
import sys

from conftest import REPO
import pytest

sys.path.insert(0, os.path.join(REPO, 'bench'))
import closed_loop as bench  # noqa: E402  (the benchmark's runner, with CI's counts)

REPEAT = 2


@pytest.fixture(scope='module')
def reference():
    r = bench.connect('before')
    assert r['sim_code'] == 0 and r['timeouts'] == 0, r['log']
    assert len(r['rows']) == 50   # states 0..49, each answered once (50 ends the run)
    return r['rows']


@pytest.mark.timeout(600)
@pytest.mark.parametrize('order', bench.ORDERS)
def test_lockstep_has_no_timeout_and_one_trajectory_in_any_start_order(order, reference):
    for _ in range(REPEAT if order != 'late' else 1):
        r = bench.connect(order)
        assert r['sim_code'] == 0, r['log']
        assert r['timeouts'] == 0, r['log']
        assert r['rows'] == reference


def test_the_controller_brakes_from_state_0_so_a_lost_state_would_show(reference):
    # Unbraked, the first step would leave the trolley faster than braked by 300 N.
    unbraked = bench.connect('same', brake=0.0)
    assert unbraked['timeouts'] == 0
    assert unbraked['rows'][1][1] > reference[1][1]
