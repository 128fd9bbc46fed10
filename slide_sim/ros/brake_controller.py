"""``brake_controller``: the example zipline brake controller, as a thin node over its law.

Inputs ``trolley/pose`` and ``trolley/twist``; output ``brake/command`` (std_msgs/Float64, N).
The law (braking curve, feed-forward, PI with anti-windup, limiter) and its parameters live in
:mod:`slide_sim.control.braking_curve`, without ROS, so that a design campaign runs the same
law in-process.  This node only feeds it states and publishes its answers.

It runs on simulated time (``use_sim_time``): every decision uses message stamps, never the
wall clock, and it answers each stamp exactly once (when it has the pose and the twist of the
same stamp; a state the simulator sends again, with the stamp just answered, is not answered
again), so in lockstep the closed loop is deterministic. An answer is held until its
publisher has matched a subscriber: one published before would be lost at connect.

It takes its two inputs raw (``raw=True``: the CDR bytes) and reads the stamp and the three
numbers it needs with :func:`slide_sim.messages.stamped.stamped_floats`: rclpy's
deserialisation of a stamped message builds the whole message tree in Python, and in
lockstep both are on every step's critical path. Bytes that do not read as the message are
logged and ignored.

Parameters apply live: ``ros2 param set`` rebuilds the law's parameters (its integrator state
is kept), or is refused with the reason (a range, or ``zone.stop <= zone.start``).

Safe value ``safe.force`` (default ``rider.mass * limits.max_deceleration``): commanded when the
inputs go stale (no new state for ``inputs.timeout`` s of simulated time while the clock runs
on), and on SIGINT and SIGTERM before the node's context shuts down: the node installs its own
signal handlers (:class:`slide_sim.ros.serve.StopSignals`), because rclpy's default handler
invalidates the context first and the last command could then not be sent.
"""

import sys

from geometry_msgs.msg import PoseStamped, TwistStamped
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from std_msgs.msg import Float64

from slide_sim.control import braking_curve
from slide_sim.control.braking_curve import BrakingCurve
from slide_sim.core.params import SPEC_BY_NAME, ParameterError
from slide_sim.core.units import EXIT_BAD_INPUT, EXIT_OK
from slide_sim.messages import qos
from slide_sim.messages.stamped import stamped_floats
from slide_sim.ros import ros_params, usage
from slide_sim.ros.serve import StopSignals, make_executor
from slide_sim.topic_names import BRAKE_COMMAND, TROLLEY_POSE, TROLLEY_TWIST

SPIN_PERIOD = 0.1    # s of wall time: how soon a signal is acted on while nothing arrives
FLUSH_TIMEOUT = 1.0  # s of wall time to wait for subscribers to acknowledge the safe force
HOLD_PERIOD = 0.01   # s of wall time between checks whether a held answer can go out


class BrakeController(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('brake_controller', **kwargs)
        values = ros_params.declare_all(self, braking_curve.SPECS)
        # A typo is not a default; the simulator's names come in shared /** files (the
        # harness, a launch with one params file for both nodes).
        ros_params.refuse_unknown(self, braking_curve.SPECS, SPEC_BY_NAME)
        self.law = BrakingCurve(values)   # raises ParameterError with the reason
        self._accepted = None             # the set the on-set callback just validated
        self._pub = self.create_publisher(Float64, BRAKE_COMMAND, qos.command_qos())
        self.create_subscription(PoseStamped, TROLLEY_POSE, self.pose_callback,
                                 qos.state_qos(), raw=True)
        self.create_subscription(TwistStamped, TROLLEY_TWIST, self.twist_callback,
                                 qos.state_qos(), raw=True)
        self.create_timer(0.1, self.watchdog_callback)  # on the node clock: simulated time
        # On the wall clock: a held answer must go out while simulated time stands still.
        self.create_timer(HOLD_PERIOD, self.held_callback,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._held: list[float] = []   # answers waiting for the publisher to match
        self._answered: int | None = None  # the stamp last answered, ns
        self.add_on_set_parameters_callback(self.validate_parameters_callback)
        self.add_post_set_parameters_callback(self.apply_parameters_callback)
        self._poses: dict[int, float] = {}
        self._twists: dict[int, tuple[float, float]] = {}
        self.last_command = 0.0

    @property
    def p(self) -> dict:
        """The law's parameters in force."""
        return self.law.p

    @property
    def safe_force(self) -> float:
        return self.law.safe_force

    @property
    def _last_stamp(self) -> int | None:
        """The stamp (ns) of the last state answered; tests set it to fake a past state."""
        return self.law.last_stamp_ns

    @_last_stamp.setter
    def _last_stamp(self, ns: int | None) -> None:
        self.law.last_stamp_ns = ns

    # --- parameters ---------------------------------------------------------------------
    def validate_parameters_callback(self, changes):
        """Refuse a change that breaks a range or zone.stop > zone.start; say why."""
        ours = braking_curve.SPEC_BY_NAME_CONTROLLER
        updates = {c.name: c.value for c in changes if c.name in ours}
        try:
            self._accepted = braking_curve.validate({**self.law.p, **updates})
        except ParameterError as exc:
            self._accepted = None
            return ros_params.result(False, str(exc))
        return ros_params.result(True)

    def apply_parameters_callback(self, changes) -> None:
        """Apply the set just accepted to the law, now."""
        accepted, self._accepted = self._accepted, None
        if accepted is not None and accepted != self.law.p:
            self.law.configure(accepted)
            names = ', '.join(c.name for c in changes
                              if c.name in braking_curve.SPEC_BY_NAME_CONTROLLER)
            self.get_logger().info(f'applied {names}; safe force {self.safe_force:.0f} N')

    # --- inputs -------------------------------------------------------------------------
    def _read(self, data: bytes, count: int, topic: str):
        """Return (stamp ns, the first ``count`` floats) of a raw input, or None (logged)."""
        try:
            return stamped_floats(data, count)
        except ValueError as exc:
            self.get_logger().warning(f'{topic}: message ignored: {exc}',
                                      throttle_duration_sec=5.0)
            return None

    def pose_callback(self, data: bytes) -> None:
        """Take a trolley/pose (PoseStamped, CDR bytes): its position x."""
        read = self._read(data, 1, TROLLEY_POSE)
        if read is not None:
            self._poses[read[0]] = read[1][0]
            self._answer()

    def twist_callback(self, data: bytes) -> None:
        """Take a trolley/twist (TwistStamped, CDR bytes): its linear x and z."""
        read = self._read(data, 3, TROLLEY_TWIST)
        if read is not None:
            ns, (vx, _, vz) = read
            self._twists[ns] = (vx, vz)
            self._answer()

    def _answer(self) -> None:
        """Answer every stamp for which both the pose and the twist have arrived, in order."""
        for ns in sorted(set(self._poses) & set(self._twists)):
            x = self._poses.pop(ns)
            vx, vz = self._twists.pop(ns)
            if ns == self._answered:
                continue  # the same state again (a lockstep re-send): answered already
            self._answered = ns
            self._publish(self.law.command_ns(ns, x, vx, vz))
        # A reset sends time back: drop halves that can no longer pair.
        for store in (self._poses, self._twists):
            if len(store) > 100:
                store.clear()

    def watchdog_callback(self) -> None:
        now = self.get_clock().now().nanoseconds
        last = self.law.last_stamp_ns
        if last is None or now == 0:
            return
        if (now - last) * 1e-9 > self.p['inputs.timeout']:
            self.get_logger().warning('inputs stale: commanding the safe force '
                                      f'{self.safe_force:.0f} N', throttle_duration_sec=5.0)
            self._publish(self.safe_force)

    def _publish(self, force: float) -> None:
        self.last_command = force
        if self._held or self._pub.get_subscription_count() == 0:
            self._held.append(force)   # nobody would receive it yet (volatile): hold it
            return
        self._pub.publish(Float64(data=force))

    def held_callback(self) -> None:
        """Send the answers held for a subscriber, in order, once one has matched."""
        if self._held and self._pub.get_subscription_count() > 0:
            held, self._held = self._held, []
            for force in held:
                self._pub.publish(Float64(data=force))

    def command_safe(self) -> None:
        """Publish the safe value and wait (briefly) until subscribers have it (shutdown)."""
        self._held.clear()
        self.last_command = self.safe_force
        self._pub.publish(Float64(data=self.safe_force))
        self._pub.wait_for_all_acked(Duration(seconds=FLUSH_TIMEOUT))


def main(args=None) -> int:
    argv = sys.argv if args is None else args
    if usage.wants_help(argv):
        return usage.print_usage('brake_controller', 'The example brake controller: '
                                 'trolley/pose and trolley/twist in, brake/command out.',
                                 braking_curve.SPECS, 'README.md, "Testing a brake controller '
                                 '(closed loop)"', '-p use_sim_time:=true -p rider.mass:=85.0')
    try:
        ros_params.check_params_files(argv)  # rcl would raise an RCLError traceback
    except ParameterError as exc:
        rclpy.logging.get_logger('brake_controller').error(str(exc))
        return EXIT_BAD_INPUT
    # rclpy's own handler would shut the context down before we could publish the safe force.
    signals = StopSignals()
    try:
        ros_params.init(argv, signal_handler_options=SignalHandlerOptions.NO)
    except ParameterError as exc:
        rclpy.logging.get_logger('brake_controller').error(str(exc))
        signals.restore()
        return EXIT_BAD_INPUT
    node = None
    code = EXIT_OK
    try:
        node = ros_params.create(BrakeController)
        # The EventsExecutor's C++ dispatch: in lockstep each step waits on this process.
        executor = make_executor()
        executor.add_node(node)
        while signals.received is None and rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_PERIOD)
    except ParameterError as exc:
        rclpy.logging.get_logger('brake_controller').error(str(exc))
        code = EXIT_BAD_INPUT
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            if rclpy.ok():
                node.get_logger().info(f'{signals.name}: commanding the safe force '
                                       f'{node.safe_force:.0f} N before exiting')
                node.command_safe()  # a controller that stops leaves the brake applied
            node.destroy_node()
        rclpy.try_shutdown()
        signals.restore()
    return code


if __name__ == '__main__':
    sys.exit(main())
