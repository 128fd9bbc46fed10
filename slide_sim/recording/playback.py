"""What a replay plays, and when: a recording's messages in order, paced, paused, stepped, looped.

The ROS-free core of ``zipline_replay`` (:mod:`slide_sim.ros.zipline_replay`, which
publishes what this hands it, as :class:`slide_sim.core.run.Run` is the core of
``zipline_sim``). :class:`Playback` opens a recording and checks the options against it
(``start`` within its length, ``topics`` among its topics, ``remap`` rules), says which
channels to play under which names, yields one pass of messages at a time (from ``start``,
only the topics the caller plays, with whether ``/clock`` should tick), and says how long to
wait before each: log times scaled by ``rate``, paused time not counted, ``~/step`` playing
the next message at once. ``rate`` and ``loop`` may change while playing.
"""

import re
import time
from typing import Callable, Iterator

from slide_sim.core.params import ParameterError
from slide_sim.recording import bag
from slide_sim.topic_names import CLOCK, TROLLEY_POSE, rider_name

SLIDE_SIM_TOPIC = TROLLEY_POSE  # a file without it is not a slide_sim recording
RIDER_0_TOPIC = rider_name(TROLLEY_POSE, 0, 2)  # ... or without this one (several riders)


def parse_topics(text: str) -> set[str] | None:
    """Return the topics named in ``text`` (spaces or commas), without slashes; None: all."""
    return {t.strip('/') for t in re.split(r'[\s,]+', text) if t} or None


def parse_remap(text: str) -> dict[str, str]:
    """Return ``FROM:=TO`` rules (space-separated) as a dict; refuse a malformed one."""
    remap = {}
    for rule in text.split():
        source, sep, target = rule.partition(':=')
        if not sep or not source or not target:
            raise ParameterError('remap', rule, 'FROM:=TO, for example '
                                 'trolley/pose:=replay/trolley/pose')
        remap[source.strip('/')] = target
    return remap


def names(run: bag.RunFile, channel) -> set[str]:
    """Every name a user may give a channel: as recorded, without the slash, the code's."""
    return {channel.topic, channel.topic.strip('/'), run.topic_of(channel).strip('/')}


class Playback:
    """One recording played back: its channels, its passes and the schedule of each message.

    ``options`` are the replay's parameters (``file``, ``rate``, ``loop``, ``start``,
    ``topics``, ``remap``, ``clock``, ``start_paused``); ``rate`` and ``loop`` are read live
    from it. Raises :class:`ParameterError` (an option that does not fit the file) and
    :class:`slide_sim.recording.bag.BagError` (not a readable slide_sim recording).
    ``clock`` is the wall clock the schedule counts on (s).
    """

    def __init__(self, options: dict, clock: Callable[[], float] = time.perf_counter):
        self.options = options
        self._clock = clock
        path = options['file']
        if not path:
            raise ParameterError('file', '', 'the path of an MCAP recording to play')
        self.wanted = parse_topics(options['topics'])
        self.remap = parse_remap(options['remap'])
        # A first pass finds the channels (and whether the file is whole) before any publish.
        run = self.run = bag.RunFile(path)
        first = last = None
        self.messages = 0
        for _, ns, _, _ in bag.messages(run):
            self.messages += 1
            first = ns if first is None else first
            last = ns if last is None else max(last, ns)
        local = {run.topic_of(c): c for c in run.channels.values()}
        if SLIDE_SIM_TOPIC not in local and RIDER_0_TOPIC not in local:
            raise bag.BagError(f'{path} has no slide_sim topics (no {SLIDE_SIM_TOPIC}); '
                               f'it has: {run.topic_list()}')
        if first is not None and options['start'] * 1e9 > last - first:
            raise ParameterError('start', options['start'], f'at most the length of {path}, '
                                 f'{(last - first) * 1e-9:.3f} s')
        if self.wanted is not None:
            unknown = sorted(t for t in self.wanted if not any(
                t in names(run, c) for c in run.channels.values()))
            if unknown:
                raise ParameterError('topics', ' '.join(unknown), f'topics of {path}: '
                                     f'{run.topic_list()}')
        self.problem = run.problem  # the file is incomplete: what it holds is played
        self.paused = bool(options['start_paused'])
        self.passes = 0
        self._step_requested = False
        self._origin = None      # (wall time, log time) the schedule counts from
        self._held_since = None  # wall time the schedule was last held by a pause

    def channels(self) -> Iterator[tuple[object, str, str]]:
        """Yield ``(channel, schema name, name to publish on)`` for each channel to play.

        Not the recorded ``/clock`` when ``/clock`` is made from the log times; only the
        ``topics`` asked for; the first ``remap`` rule that names the channel renames it.
        """
        run = self.run
        for channel in run.channels.values():
            if channel.topic == CLOCK and self.options['clock']:
                continue
            known = names(run, channel)
            if self.wanted is not None and not known & self.wanted:
                continue
            name = next((self.remap[n] for n in sorted(known) if n in self.remap),
                        channel.topic)
            yield channel, run.schemas[channel.schema_id].name, name

    def one_pass(self, played) -> Iterator[tuple[str, int, bytes, bool]]:
        """Yield ``(topic, log ns, bytes, tick)`` for one pass over the file, in order.

        From ``start`` on, only topics in ``played`` (the channels the caller publishes);
        ``tick`` is True when ``/clock`` should advance to this message's time (once per
        log time). The schedule restarts at the first message of the pass.
        """
        self.passes += 1
        self._origin = None
        self._held_since = None
        epoch = start_ns = last_clock = None
        for topic, ns, data, _ in bag.messages(bag.RunFile(self.options['file']),
                                               recorded=True):
            if epoch is None:
                epoch = ns
                start_ns = epoch + int(self.options['start'] * 1e9)
            if ns < start_ns or topic not in played:
                continue
            if self._origin is None:
                self._origin = (self._clock(), ns)
            tick = last_clock is None or ns > last_clock
            if tick:
                last_clock = ns
            yield topic, ns, data, tick

    def remaining(self, ns: int) -> float | None:
        """Return the wall seconds until the message at log time ``ns`` is due (<= 0: now).

        None while paused (ask again later); a step asked for while paused makes this message
        due now, and the schedule goes on from it. Paused time does not count.
        """
        now = self._clock()
        self._release(now)
        if self.paused:
            self._held_since = now
            if self._step_requested:
                self._step_requested = False
                self._origin = (now, ns)
                return 0.0
            return None
        wall, log = self._origin
        return wall + (ns - log) * 1e-9 / self.options['rate'] - now

    def _release(self, now: float) -> None:
        """Move the schedule on by the time it was held by a pause, up to ``now``."""
        if self._held_since is not None:
            wall, log = self._origin
            self._origin = (wall + now - self._held_since, log)
            self._held_since = now if self.paused else None

    def pause(self, paused: bool) -> None:
        self.paused = bool(paused)

    def request_step(self) -> bool:
        """Ask for the next message while paused; False (nothing asked) when playing."""
        if not self.paused:
            return False
        self._step_requested = True
        return True

    def set_rate(self, rate: float) -> None:
        """Change the rate, keeping the playback position continuous."""
        if self._origin is not None and rate != self.options['rate']:
            now = self._clock()
            self._release(now)
            wall, log = self._origin
            self._origin = (now, log + int((now - wall) * self.options['rate'] * 1e9))
        self.options['rate'] = rate

    @property
    def loop(self) -> bool:
        return bool(self.options['loop'])
