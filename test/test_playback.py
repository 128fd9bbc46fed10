"""The replay's ROS-free core (recording/playback.py): what it plays, and when, without DDS.

A real recording (a headless run, the node's own emitter) read back by the mcap package's
own reader as the reference; the schedule driven by a hand-moved clock.
"""

from conftest import scenario
from mcap.reader import make_reader
import pytest

from slide_sim.core.params import ParameterError
from slide_sim.recording import bag
from slide_sim.recording.headless import record_run
from slide_sim.recording.playback import Playback

SECOND = 10**9


class Clock:
    """A wall clock the test moves by hand."""

    def __init__(self):
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def options(path, **kw) -> dict:
    base = {'file': str(path), 'rate': 1.0, 'loop': False, 'start': 0.0, 'topics': '',
            'remap': '', 'clock': True, 'start_paused': False}
    base.update(kw)
    return base


@pytest.fixture(scope='module')
def recording(tmp_path_factory):
    path = tmp_path_factory.mktemp('playback') / 'run.mcap'
    result = record_run(scenario('zipline', sim__rate=100.0, sim__duration=0.2), str(path))
    assert result.recording_error is None
    return path


def reference(path) -> list[tuple[str, int, bytes]]:
    """Every message of the file in log-time order, as the mcap package reads it."""
    with open(path, 'rb') as stream:
        return [(channel.topic, message.log_time, message.data) for _, channel, message
                in make_reader(stream).iter_messages(log_time_order=True)]


def played_topics(playback) -> set:
    return {channel.topic for channel, _, _ in playback.channels()}


def test_one_pass_is_the_file_in_order_from_start_and_only_what_is_played(recording):
    ref = reference(recording)
    playback = Playback(options(recording))
    played = played_topics(playback)
    assert '/clock' not in played                      # made from the log times instead
    got = [(t, ns, bytes(d)) for t, ns, d, _ in playback.one_pass(played)]
    assert got == [m for m in ref if m[0] in played]
    # /clock ticks once per log time, at its first message.
    ticks = [ns for _, ns, _, tick in Playback(options(recording)).one_pass(played) if tick]
    assert ticks == sorted({ns for _, ns, _ in got})
    # From start on, and only the topics asked for.
    first = ref[0][1]
    part = Playback(options(recording, start=0.1, topics='trolley/pose'))
    chosen = played_topics(part)
    assert len(chosen) == 1 and next(iter(chosen)).endswith('trolley/pose')
    got = [(t, ns) for t, ns, _, _ in part.one_pass(chosen)]
    assert got == [(t, ns) for t, ns, _ in ref if t in chosen and ns >= first + SECOND // 10]
    assert got and part.passes == 1


def test_the_schedule_follows_log_time_scaled_by_rate_and_pauses_do_not_count(recording):
    clock = Clock()
    playback = Playback(options(recording, rate=2.0), clock=clock)
    messages = playback.one_pass(played_topics(playback))
    _, ns0, _, _ = next(messages)
    assert playback.remaining(ns0) == 0.0
    later = ns0 + SECOND // 10                          # 0.1 s of log time
    assert playback.remaining(later) == pytest.approx(0.05)      # at x2: 0.05 s of wall
    clock.now += 0.02
    assert playback.remaining(later) == pytest.approx(0.03)
    playback.pause(True)
    assert playback.remaining(later) is None
    clock.now += 5.0                                   # paused 5 s: not counted
    assert playback.remaining(later) is None
    playback.pause(False)
    assert playback.remaining(later) == pytest.approx(0.03)
    playback.set_rate(1.0)                             # live: the position stays where it is
    assert playback.remaining(later) == pytest.approx(0.06)
    assert playback.options['rate'] == 1.0


def test_a_step_while_paused_plays_the_next_message_now_and_the_schedule_goes_on(recording):
    clock = Clock()
    playback = Playback(options(recording, start_paused=True), clock=clock)
    messages = playback.one_pass(played_topics(playback))
    _, ns0, _, _ = next(messages)
    assert playback.remaining(ns0) is None             # started paused
    assert playback.request_step()
    clock.now += 1.0
    assert playback.remaining(ns0) == 0.0              # the step: due at once
    later = ns0 + SECOND // 10
    clock.now += 3.0
    assert playback.remaining(later) is None           # still paused after the step
    playback.pause(False)
    assert playback.remaining(later) == pytest.approx(0.1)  # counted from the stepped one
    assert not playback.request_step()                 # not paused: no step


def test_options_that_do_not_fit_the_file_are_refused_by_name(recording, tmp_path):
    with pytest.raises(ParameterError, match='start'):
        Playback(options(recording, start=5.0))
    with pytest.raises(ParameterError, match='topics'):
        Playback(options(recording, topics='no/such/topic'))
    with pytest.raises(ParameterError, match='remap'):
        Playback(options(recording, remap='trolley/pose'))
    with pytest.raises(ParameterError, match='file'):
        Playback(options(recording, file=''))
    renamed = Playback(options(recording, remap='trolley/pose:=replay/pose'))
    assert any(name == 'replay/pose' for _, _, name in renamed.channels())
    looped = Playback(options(recording, loop=True, clock=False))
    assert looped.loop and '/clock' in played_topics(looped)
    junk = tmp_path / 'junk.mcap'
    junk.write_bytes(b'not a recording')
    with pytest.raises(bag.BagError):
        Playback(options(junk))
