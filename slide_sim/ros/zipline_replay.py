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
"""

import argparse
import importlib
import re
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args
from rosgraph_msgs.msg import Clock
from std_srvs.srv import SetBool, Trigger
import yaml

from slide_sim.core.params import REPLAY_SPECS, ParameterError
from slide_sim.recording import bag
from slide_sim.ros import ros_params
from slide_sim.ros.serve import serve

CLOCK = '/clock'
SLIDE_SIM_TOPIC = 'trolley/pose'
EXIT_OK, EXIT_BAD_INPUT = 0, 2


def message_class(schema_name: str):
    """Import the message class of ``pkg/msg/Type``."""
    package, kind, name = schema_name.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def recorded_qos(channel) -> QoSProfile:
    """Return the first offered QoS profile of a channel (rosbag2 YAML, int or str enums)."""
    text = channel.metadata.get('offered_qos_profiles')
    entry = (yaml.safe_load(text) or [{}])[0] if text else {}

    def enum(kind, key, default):
        value = entry.get(key, default)
        return kind(value) if isinstance(value, int) else kind[str(value).upper()]
    history = enum(HistoryPolicy, 'history', 1)
    return QoSProfile(history=history, depth=max(1, int(entry.get('depth', 10))),
                      reliability=enum(ReliabilityPolicy, 'reliability', 1),
                      durability=enum(DurabilityPolicy, 'durability', 2))


class ZiplineReplay(Node):
    """Plays one recording; see the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('zipline_replay', **kwargs)
        p = ros_params.declare_all(self, REPLAY_SPECS)
        self._p = p
        if not p['file']:
            raise ParameterError('file', '', 'the path of an MCAP recording to play')
        self._wanted = {t.strip('/') for t in re.split(r'[\s,]+', p['topics']) if t} or None
        self._remap = {}
        for rule in p['remap'].split():
            source, sep, target = rule.partition(':=')
            if not sep or not source or not target:
                raise ParameterError('remap', rule, 'FROM:=TO, for example '
                                     'trolley/pose:=replay/trolley/pose')
            self._remap[source.strip('/')] = target
        # A first pass finds the channels (and whether the file is whole) before any publish.
        self._run = bag.RunFile(p['file'])
        self.messages = sum(1 for _ in bag.messages(self._run))
        topics = {c.topic for c in self._run.channels.values()}
        if SLIDE_SIM_TOPIC not in topics:
            raise bag.BagError(f'{p["file"]} has no slide_sim topics (no {SLIDE_SIM_TOPIC}); '
                               f'it has: {", ".join(sorted(topics)) or "no channels"}')
        if self._run.problem:
            self.get_logger().warning(f'{p["file"]} is incomplete: {self._run.problem}; '
                                      'playing what it holds')
        self._publishers_by_topic = {}
        for channel in self._run.channels.values():
            if channel.topic == CLOCK and p['clock']:
                continue
            if self._wanted is not None and channel.topic.strip('/') not in self._wanted:
                continue
            schema = self._run.schemas[channel.schema_id]
            name = self._remap.get(channel.topic.strip('/'), channel.topic)
            self._publishers_by_topic[channel.topic] = self.create_publisher(
                message_class(schema.name), name, recorded_qos(channel))
        self._clock_pub = (self.create_publisher(Clock, CLOCK, QoSProfile(depth=10))
                           if p['clock'] else None)
        self._paused = p['start_paused']
        self._step_requested = False
        self.passes = 0
        self.published = 0
        self.create_service(SetBool, '~/pause', self.pause_callback)
        self.create_service(Trigger, '~/step', self.step_callback)
        self.get_logger().info(
            f'playing {p["file"]} ({self.messages} messages, {len(self._publishers_by_topic)} '
            f'topics) at x{p["rate"]:g}' + (', looping' if p['loop'] else ''))

    def pause_callback(self, request, response):
        self._paused = bool(request.data)
        response.success, response.message = True, 'paused' if self._paused else 'playing'
        return response

    def step_callback(self, request, response):
        if not self._paused:
            response.success, response.message = False, 'not paused: call ~/pause first'
            return response
        self._step_requested = True
        response.success, response.message = True, 'next message'
        return response

    def run(self, executor) -> int:
        """Play (and loop) until done or shutdown; return the exit status."""
        p = self._p
        start_ns = bag_epoch = None
        while self.context.ok():
            self.passes += 1
            self._origin = None  # (wall time, log time) the schedule counts from
            last_clock = None
            for topic, ns, data, _ in bag.messages(bag.RunFile(p['file'])):
                if bag_epoch is None:
                    bag_epoch = ns
                    start_ns = bag_epoch + int(p['start'] * 1e9)
                if ns < start_ns or (topic not in self._publishers_by_topic):
                    continue
                if self._origin is None:
                    self._origin = (time.perf_counter(), ns)
                if not self._wait_until(executor, ns, p['rate']):
                    return EXIT_OK
                if self._clock_pub is not None and (last_clock is None or ns > last_clock):
                    clock = Clock()
                    clock.clock.sec, clock.clock.nanosec = divmod(ns, 1_000_000_000)
                    self._clock_pub.publish(clock)
                    last_clock = ns
                self._publishers_by_topic[topic].publish(data)
                self.published += 1
            if not p['loop']:
                return EXIT_OK
        return EXIT_OK

    def _wait_until(self, executor, ns, rate) -> bool:
        """Serve the executor until message time ``ns`` is due (or a step is asked for)."""
        while self.context.ok():
            if self._paused:
                if self._step_requested:
                    self._step_requested = False
                    # Continue the schedule from this message once playing again.
                    self._origin = (time.perf_counter(), ns)
                    return True
                started = time.perf_counter()
                serve(executor, 0.05)
                # Paused time does not count: move the schedule's origin on by it.
                wall, log = self._origin
                self._origin = (wall + time.perf_counter() - started, log)
                continue
            wall, log = self._origin
            due = wall + (ns - log) * 1e-9 / rate
            remaining = due - time.perf_counter()
            if remaining <= 0.0:
                return True
            serve(executor, remaining)
        return False


def parse_args(argv: list[str]) -> list:
    """Map the command line onto the node's parameters."""
    parser = argparse.ArgumentParser(prog='zipline_replay', description=__doc__.splitlines()[0])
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
    return [Parameter(k, value=v) for k, v in values.items() if v is not None]


def main(args=None) -> int:
    argv = sys.argv if args is None else args
    overrides = parse_args(remove_ros_args(argv)[1:])
    rclpy.init(args=argv)
    node = None
    code = EXIT_OK
    try:
        node = ZiplineReplay(parameter_overrides=overrides)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        code = node.run(executor)
        node.get_logger().info(f'played {node.published} messages in {node.passes} pass(es)')
    except (ParameterError, bag.BagError) as exc:
        rclpy.logging.get_logger('zipline_replay').error(str(exc))
        code = EXIT_BAD_INPUT
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
