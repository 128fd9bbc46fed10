"""The ``zipline_replay`` node: play a recorded run back into ROS.

    zipline_replay FILE.mcap [--rate R] [--loop] [--start S] [--topics T ...]
                   [--remap FROM:=TO ...] [--clock | --no-clock] [--start-paused]

Every recorded topic is republished with its recorded type and offered QoS, the recorded
bytes as they are, at the recorded log times scaled by ``--rate``.  ``/clock`` is published
from the log times (so ``use_sim_time`` nodes follow the recording); the recorded ``/clock``
is then not played.  On ``--loop`` each pass starts again at the first message, and
``/clock`` jumps back to it: subscribers with ``use_sim_time`` see a backward time jump, as
after ``ros2 bag play --loop`` (rclcpp and tf2 clear their buffers on it).  Services:
``~/pause`` (SetBool) and ``~/step`` (Trigger: the next message, while paused).  A file whose
writer died is read as a stream and played up to its last complete chunk, with a warning.
The options are also ROS parameters (``file``, ``rate``, ``loop``, ...) for launch files.
``rate`` and ``loop`` apply live (``ros2 param set``); the others are fixed at start and a set
is refused with the reason.  A value out of range is refused with the allowed range (exit 2
at start).  Topic names: a file records fully qualified names (older files the relative names
as the code has them); ``--topics`` and ``--remap`` take either.
"""

import argparse
import importlib
import sys

import rclpy
from rclpy.exceptions import InvalidParameterValueException, InvalidTopicNameException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock
from std_srvs.srv import SetBool, Trigger
import yaml

from slide_sim.core.params import ParameterError
from slide_sim.core.units import EXIT_BAD_INPUT, EXIT_OK, sim_time
from slide_sim.messages import qos
from slide_sim.recording import bag
from slide_sim.recording.playback import Playback
from slide_sim.ros import ros_params, usage
from slide_sim.ros.replay_specs import REPLAY_SPECS
from slide_sim.ros.serve import StopSignals, serve
from slide_sim.ros.sim_standard import ReplayStandard
from slide_sim.topic_names import CLOCK

RCLError = _rclpy.RCLError  # what rcl raises for a payload it cannot publish
SPEC = {spec.name: spec for spec in REPLAY_SPECS}
LIVE = frozenset(('rate', 'loop'))  # applied by the playing loop at once


def message_class(schema_name: str):
    """Import the message class of ``pkg/msg/Type``."""
    package, kind, name = schema_name.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def recorded_qos(channel) -> QoSProfile | None:
    """Return the first offered QoS profile of a channel (rosbag2 YAML, int or str enums).

    None when the channel's ``offered_qos_profiles`` cannot be read (a damaged file): the
    caller then plays it with the default state QoS and says so.
    """
    text = channel.metadata.get('offered_qos_profiles')
    try:
        entry = (yaml.safe_load(text) or [{}])[0] if text else {}

        def enum(kind, key, default):
            value = entry.get(key, default)
            return kind(value) if isinstance(value, int) else kind[str(value).upper()]
        history = enum(HistoryPolicy, 'history', 1)
        return QoSProfile(history=history, depth=max(1, int(entry.get('depth', 10))),
                          reliability=enum(ReliabilityPolicy, 'reliability', 1),
                          durability=enum(DurabilityPolicy, 'durability', 2))
    except (yaml.YAMLError, TypeError, ValueError, KeyError, AttributeError, IndexError):
        return None


class ZiplineReplay(Node):
    """Plays one recording; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('zipline_replay', **kwargs)
        try:
            p = ros_params.declare_all(self, REPLAY_SPECS)
        except InvalidParameterValueException as exc:  # a closed range rclpy enforces
            # Its message ends in ': <name>'; the value given is the override's.
            name = str(exc).rsplit(': ', 1)[-1]
            given = getattr(self, '_parameter_overrides', {}).get(name)
            raise ParameterError(name, given.value if given is not None else '?',
                                 _allowed(name)) from None
        for name, value in p.items():  # the open ends and non-finite values rclpy lets by
            SPEC[name].coerce(value)
        self._p = p
        self.playback = Playback(p)  # the file, its checks and the schedule (no ROS)
        if self.playback.problem:
            self.get_logger().warning(f'{p["file"]} is incomplete: {self.playback.problem}; '
                                      'playing what it holds')
        self.messages = self.playback.messages
        self._publishers_by_topic = {}
        for channel, schema_name, name in self.playback.channels():
            publisher = self._publisher(channel, schema_name, name)
            if publisher is not None:
                self._publishers_by_topic[channel.topic] = publisher
        self._clock_pub = (self.create_publisher(Clock, CLOCK, qos.clock_qos())
                           if p['clock'] else None)
        self.published = 0
        self.skipped = 0  # recorded messages the middleware refused (damaged bytes)
        self.stop_requested = False  # SIGINT, SIGTERM: end after the message in progress
        self.create_service(SetBool, '~/pause', self.pause_callback)
        self.create_service(Trigger, '~/step', self.step_callback)
        self.finished = False  # the last message was played (no loop)
        self.standard = ReplayStandard(self)  # the simulation standard's state services
        # After the declarations: rclpy calls these for the declarations too.
        self.add_on_set_parameters_callback(self.parameters_callback)
        self.add_post_set_parameters_callback(self.parameters_applied_callback)
        self.get_logger().info(
            f'playing {p["file"]} ({self.messages} messages, {len(self._publishers_by_topic)} '
            f'topics) at x{p["rate"]:g}' + (', looping' if p['loop'] else ''))

    def _publisher(self, channel, schema_name: str, name: str):
        """Create the publisher of one recorded channel; None (said) when it cannot be."""
        try:
            kind = message_class(schema_name)
        except (ImportError, AttributeError, ValueError):
            # e.g. /tf where tf2_msgs is not installed (or a damaged type name): play the rest.
            self.get_logger().warning(f'{channel.topic} is not played: its type '
                                      f'{schema_name!r} is not installed here')
            return None
        try:
            return self.create_publisher(kind, name, self._qos_of(channel))
        except InvalidTopicNameException as exc:
            why = str(exc).splitlines()[0]
            if name != channel.topic:  # the user's --remap target
                raise ParameterError('remap', name, f'a valid ROS topic name ({why})'
                                     ) from None
            self.get_logger().warning(f'{channel.topic!r} is not played: not a valid '
                                      f'topic name ({why}; a damaged file?)')
            return None

    @property
    def passes(self) -> int:
        return self.playback.passes

    def _qos_of(self, channel) -> QoSProfile:
        profile = recorded_qos(channel)
        if profile is None:
            self.get_logger().warning(f'{channel.topic}: its recorded QoS cannot be read '
                                      '(damaged file); playing it with the default state QoS')
            return qos.state_qos()
        return profile

    def parameters_callback(self, changes):
        """Accept ``rate`` and ``loop`` (in range); refuse what only applies at start."""
        for param in changes:
            spec = SPEC.get(param.name)
            if spec is None:
                continue  # not ours (use_sim_time): rclpy handles it
            if param.name not in LIVE:
                return ros_params.result(False, f'{param.name!r} is fixed once playing '
                                         f'started; restart zipline_replay to change it '
                                         f'(live: {", ".join(sorted(LIVE))})')
            try:
                spec.coerce(param.value)
            except ParameterError as exc:
                return ros_params.result(False, str(exc))
        return ros_params.result(True)

    def parameters_applied_callback(self, changes):
        for param in changes:
            if param.name == 'rate':
                self.playback.set_rate(float(param.value))  # the position stays continuous
            if param.name in LIVE:
                self._p[param.name] = param.value
                self.get_logger().info(f'{param.name} = {param.value} (applied)')

    def pause_callback(self, request, response):
        self.playback.pause(bool(request.data))
        response.success = True
        response.message = 'paused' if self.playback.paused else 'playing'
        return response

    def step_callback(self, request, response):
        if not self.playback.request_step():
            response.success, response.message = False, 'not paused: call ~/pause first'
            return response
        response.success, response.message = True, 'next message'
        return response

    def run(self, executor) -> int:
        """Play (and loop) until done or shutdown; return the exit status."""
        while self._playing():
            for topic, ns, data, tick in self.playback.one_pass(self._publishers_by_topic):
                if not self._wait_until(executor, ns):
                    return EXIT_OK
                if tick and self._clock_pub is not None:
                    clock = Clock()
                    clock.clock.sec, clock.clock.nanosec = divmod(ns, 1_000_000_000)
                    self._clock_pub.publish(clock)
                try:
                    self._publishers_by_topic[topic].publish(data)
                except RCLError as exc:
                    # A damaged payload the middleware cannot take: skip it, say so, play on.
                    self.skipped += 1
                    self.get_logger().warning(f'{topic} at t = {sim_time(ns):.3f} s not '
                                              f'published ({exc}); skipped',
                                              throttle_duration_sec=5.0)
                    self.standard.played()
                    continue
                self.published += 1
                self.standard.played()
            if not self.playback.loop:
                self.finished = True
                self.standard.played()
                return EXIT_OK
        return EXIT_OK

    def _playing(self) -> bool:
        return self.context.ok() and not self.stop_requested

    def _wait_until(self, executor, ns) -> bool:
        """Serve the executor until message time ``ns`` is due (or a step is asked for)."""
        while self._playing():
            remaining = self.playback.remaining(ns)
            if remaining is None:  # paused
                serve(executor, 0.05)
            elif remaining <= 0.0:
                return True
            else:
                serve(executor, remaining)
        return False


def _allowed(name) -> str:
    spec = SPEC.get(name)
    return spec.allowed() if spec is not None else 'see zipline_replay --help'


def parse_args(argv: list[str]) -> list:
    """Map the command line onto the node's parameters; refuse values out of range."""
    parser = argparse.ArgumentParser(
        prog='zipline_replay', description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog='\n'.join([
            'The options are also ROS parameters (--ros-args -p NAME:=VALUE, or a params '
            'file),', 'for launch files. Documented in README.md, "Replay and analysis".', '',
            'parameters:', *usage.parameter_lines(REPLAY_SPECS)]))
    parser.add_argument('file', nargs='?', help='the MCAP recording (or the file parameter)')
    parser.add_argument('--rate', type=float)
    parser.add_argument('--loop', action='store_true', default=None)
    parser.add_argument('--start', type=float, metavar='S')
    parser.add_argument('--topics', nargs='+')
    parser.add_argument('--remap', nargs='+', metavar='FROM:=TO')
    parser.add_argument('--clock', dest='clock', action='store_true', default=None)
    parser.add_argument('--no-clock', dest='clock', action='store_false')
    parser.add_argument('--start-paused', action='store_true', default=None)
    args = parser.parse_args(argv)
    from rclpy.parameter import Parameter
    values = {'file': args.file, 'rate': args.rate, 'loop': args.loop, 'start': args.start,
              'topics': ' '.join(args.topics) if args.topics else None,
              'remap': ' '.join(args.remap) if args.remap else None, 'clock': args.clock,
              'start_paused': args.start_paused}
    for name, value in values.items():
        if value is not None:
            try:
                SPEC[name].coerce(value)
            except ParameterError as exc:
                flag = 'FILE' if name == 'file' else f'--{name.replace("_", "-")}'
                raise ParameterError(flag, value, exc.allowed) from None
    return [Parameter(k, value=v) for k, v in values.items() if v is not None]


class _StoppedBeforePlaying(Exception):
    """A signal came while the recording was being opened (a FIFO waits for its writer)."""


def main(args=None) -> int:
    argv = sys.argv if args is None else args
    logger = rclpy.logging.get_logger('zipline_replay')
    try:
        ros_params.check_params_files(argv)  # rcl would raise an RCLError traceback
        overrides = parse_args(ros_params.non_ros_args(argv)[1:])
    except ParameterError as exc:
        print(f'[ERROR] [zipline_replay]: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    node = None

    def on_stop():
        if node is None:  # still opening the file: a read may block (a FIFO), so end it
            raise _StoppedBeforePlaying()
        node.stop_requested = True

    # Our handlers, not rclpy's: rclpy's would leave a blocked open() of the file waiting.
    signals = StopSignals(on_stop)
    code = EXIT_OK
    try:
        ros_params.init(argv, signal_handler_options=SignalHandlerOptions.NO)
        node = ros_params.create(ZiplineReplay, parameter_overrides=overrides)
        if signals.received:
            node.stop_requested = True
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        code = node.run(executor)
        node.get_logger().info(f'played {node.published} messages in {node.passes} pass(es)'
                               + (f'; {signals.name}: stopped' if signals.received else ''))
    except _StoppedBeforePlaying:
        logger.info(f'{signals.name} before playing: nothing played')
    except (ParameterError, bag.BagError) as exc:
        logger.error(str(exc))
        code = EXIT_BAD_INPUT
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        signals.on_stop = None  # a further signal during the shutdown changes nothing
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        signals.restore()
    return code


if __name__ == '__main__':
    sys.exit(main())
