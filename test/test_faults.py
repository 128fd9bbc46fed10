"""Controller-facing faults (core/faults.py): seeded, exact delays, rates, truth untouched."""

from conftest import scenario
import numpy as np
import pytest

from slide_sim.core.faults import CommandFaults, StateFaults, active_faults


def test_state_delay_is_exact_and_the_truth_is_not_touched():
    faults = StateFaults([0.0, 0.0], delay_steps=3, seed=1)
    truth = [np.array([float(k), -float(k)]) for k in range(10)]
    seen = [faults.observe(v) for v in truth]
    for k, v in enumerate(seen):
        assert np.array_equal(v, truth[max(0, k - 3)])
    assert np.array_equal(truth[9], [9.0, -9.0])  # inputs unchanged


def test_state_noise_is_seeded_and_has_its_standard_deviation():
    std = [0.5, 0.0, 2.0]
    a = StateFaults(std, seed=7)
    b = StateFaults(std, seed=7)
    c = StateFaults(std, seed=8)
    xa = np.array([a.observe([1.0, 2.0, 3.0]) for _ in range(20000)])
    xb = np.array([b.observe([1.0, 2.0, 3.0]) for _ in range(20000)])
    xc = np.array([c.observe([1.0, 2.0, 3.0]) for _ in range(20000)])
    assert np.array_equal(xa, xb) and not np.array_equal(xa, xc)  # bit-identical per seed
    assert np.all(xa[:, 1] == 2.0)  # no noise where the std is 0
    # Sample std of 20000 normal draws: within 3 % (its standard error is 0.5 %).
    assert np.std(xa[:, 0]) == pytest.approx(0.5, rel=0.03)
    assert np.std(xa[:, 2]) == pytest.approx(2.0, rel=0.03)
    assert np.mean(xa[:, 0]) == pytest.approx(1.0, abs=0.02)


def test_command_delay_and_drops():
    delayed = CommandFaults(delay_steps=2, seed=0)
    out = [delayed.receive(float(k)) for k in range(6)]
    assert out == [None, None, 0.0, 1.0, 2.0, 3.0]
    lossy = CommandFaults(drop_rate=0.25, seed=4)
    got = [lossy.receive(1.0) for _ in range(20000)]
    lost = sum(v is None for v in got)
    assert lost == lossy.dropped
    assert lost / 20000 == pytest.approx(0.25, abs=0.015)  # 4.9 standard errors
    again = CommandFaults(drop_rate=0.25, seed=4)
    assert [again.receive(1.0) for _ in range(20000)] == got
    assert CommandFaults(drop_rate=1.0).receive(5.0) is None
    assert CommandFaults().receive(None) is None


def test_from_params_and_the_record_of_what_was_on():
    p = scenario('zipline')
    assert active_faults(p) == {}
    assert not StateFaults.from_params(p, ['m', 'm/s']).enabled
    assert not CommandFaults.from_params(p).enabled
    q = p.replace({'faults.velocity_noise': 0.2, 'faults.command_drop_rate': 0.1,
                   'faults.seed': 5})
    assert active_faults(q) == {'faults.velocity_noise': 0.2, 'faults.command_drop_rate': 0.1,
                                'faults.seed': 5}
    state = StateFaults.from_params(q, ['m', 'm/s', 'N'])
    assert list(state.noise_std) == [0.0, 0.2, 0.0] and state.enabled


@pytest.mark.parametrize('make', [lambda: StateFaults([-1.0]),
                                  lambda: StateFaults([1.0], delay_steps=-1),
                                  lambda: CommandFaults(drop_rate=1.5),
                                  lambda: CommandFaults(delay_steps=-2)])
def test_bad_fault_settings_are_refused(make):
    with pytest.raises(ValueError, match='allowed'):
        make()
