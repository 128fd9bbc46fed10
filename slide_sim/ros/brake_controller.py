"""``brake_controller``: an example zipline brake controller, simple enough to explain.

Inputs ``trolley/pose`` and ``trolley/twist``; output ``brake/command`` (std_msgs/Float64, N).
It runs on simulated time (``use_sim_time``): every decision uses message stamps, never the
wall clock, and it answers each state exactly once (when it has the pose and the twist of the
same stamp), so in lockstep the closed loop is deterministic.

The law, for a moving mass ``m`` (``rider.mass``, what the operator weighs in) at position x
and path speed v, between ``zone.start`` and ``zone.stop``:

* reference speed ``v_ref(x) = sqrt(v_t^2 + 2 a_d (zone.stop - zone.margin - x))``: the
  braking curve that reaches ``target.arrival_speed`` = v_t ``zone.margin`` before
  ``zone.stop``, decelerating at ``a_d``, a fraction ``design_fraction`` of
  ``limits.max_deceleration`` (the margin the feedback works in);
* feed-forward ``F_ff = m (a_req + g s)``: the deceleration ``a_req = (v^2 - v_t^2) / 2d`` that
  the energy balance asks for over the remaining distance d, plus the downhill pull ``g s``
  (s = sine of the path slope, from the velocity direction);
* feedback ``m (k_p e + k_i integral of e)`` on the speed error ``e = v - v_ref``, the integral
  frozen while the output saturates (anti-windup) and bounded;
* limiter: ``F <= m (a_max + g s)`` keeps the deceleration within the limit, and
  ``0 <= F <= brake.max_force``.

Past ``zone.stop`` it keeps tracking v_t until the trolley arrives.  Before the zone it
commands 0.

Safe value: on shutdown, and when its inputs go stale (no new state for ``inputs.timeout`` s
of simulated time while the clock runs on), it commands ``safe.force``; by default
``m * limits.max_deceleration``: braking at the design limit, which stops the rider on the
line for retrieval rather than letting them reach the platform at an unknown speed.
"""

import math
import sys

from geometry_msgs.msg import PoseStamped, TwistStamped
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from std_msgs.msg import Float64

from slide_sim.core.params import CONTROLLER_SPECS, ParameterError
from slide_sim.ros import qos, ros_params


class BrakeController(Node):
    """See the module docstring."""

    def __init__(self, **kwargs):
        super().__init__('brake_controller', **kwargs)
        values = ros_params.declare_all(self, CONTROLLER_SPECS)
        self.p = {s.name: s.coerce(values[s.name]) for s in CONTROLLER_SPECS}
        if self.p['zone.stop'] <= self.p['zone.start']:
            raise ParameterError('zone.stop', self.p['zone.stop'],
                                 f'greater than zone.start = {self.p["zone.start"]!r} m')
        m = self.p['rider.mass']
        self.safe_force = (self.p['safe.force'] if self.p['safe.force'] >= 0.0
                           else m * self.p['limits.max_deceleration'])
        self._pub = self.create_publisher(Float64, 'brake/command', qos.command_qos())
        self.create_subscription(PoseStamped, 'trolley/pose', self.pose_callback,
                                 qos.state_qos())
        self.create_subscription(TwistStamped, 'trolley/twist', self.twist_callback,
                                 qos.state_qos())
        self.create_timer(0.1, self.watchdog_callback)  # on the node clock: simulated time
        self._poses: dict[int, float] = {}
        self._twists: dict[int, tuple[float, float]] = {}
        self._last_stamp = None
        self._integral = 0.0
        self.last_command = 0.0

    # --- inputs -------------------------------------------------------------------------
    @staticmethod
    def _ns(stamp) -> int:
        return stamp.sec * 1_000_000_000 + stamp.nanosec

    def pose_callback(self, msg: PoseStamped) -> None:
        self._poses[self._ns(msg.header.stamp)] = msg.pose.position.x
        self._answer()

    def twist_callback(self, msg: TwistStamped) -> None:
        self._twists[self._ns(msg.header.stamp)] = (msg.twist.linear.x, msg.twist.linear.z)
        self._answer()

    def _answer(self) -> None:
        """Answer every stamp for which both the pose and the twist have arrived, in order."""
        for ns in sorted(set(self._poses) & set(self._twists)):
            x = self._poses.pop(ns)
            vx, vz = self._twists.pop(ns)
            dt = 0.0 if self._last_stamp is None else (ns - self._last_stamp) * 1e-9
            self._last_stamp = ns
            self._publish(self.law(x, vx, vz, dt))
        # A reset sends time back: drop halves that can no longer pair.
        for store in (self._poses, self._twists):
            if len(store) > 100:
                store.clear()

    def watchdog_callback(self) -> None:
        now = self.get_clock().now().nanoseconds
        if self._last_stamp is None or now == 0:
            return
        if (now - self._last_stamp) * 1e-9 > self.p['inputs.timeout']:
            self.get_logger().warning('inputs stale: commanding the safe force '
                                      f'{self.safe_force:.0f} N', throttle_duration_sec=5.0)
            self._publish(self.safe_force)

    def _publish(self, force: float) -> None:
        self.last_command = force
        self._pub.publish(Float64(data=force))

    # --- the law ------------------------------------------------------------------------
    def law(self, x: float, vx: float, vz: float, dt: float) -> float:
        """Brake force (N) for position x (m) and velocity (vx, vz) (m/s, z up)."""
        p = self.p
        if x < p['zone.start']:
            self._integral = 0.0
            return 0.0
        m = p['rider.mass']
        g = p['gravity']
        a_max = p['limits.max_deceleration']
        v_t = p['target.arrival_speed']
        speed = math.hypot(vx, vz)
        v = math.copysign(speed, vx)
        slope = -vz / speed if speed > 1e-3 else 0.0  # downhill positive
        distance = max(p['zone.stop'] - p['zone.margin'] - x, 0.0)
        a_design = p['design_fraction'] * a_max
        v_ref = math.sqrt(v_t * v_t + 2.0 * a_design * distance)
        a_req = (v * v - v_t * v_t) / (2.0 * distance) if distance > 0.5 else 0.0
        a_req = min(max(a_req, 0.0), a_max)
        error = v - v_ref
        feed_forward = m * (a_req + g * slope)
        unclamped = feed_forward + m * (p['gain.kp'] * error + p['gain.ki'] * self._integral)
        upper = min(p['brake.max_force'], max(0.0, m * (a_max + g * slope)))
        force = min(max(unclamped, 0.0), upper)
        # Anti-windup: integrate only while the output is not pushed further into a limit.
        saturated = (unclamped > upper and error > 0.0) or (unclamped < 0.0 and error < 0.0)
        if not saturated:
            bound = p['gain.integral_limit']
            self._integral = min(max(self._integral + error * dt, -bound), bound)
        return force

    def command_safe(self) -> None:
        """Publish the safe value (shutdown path)."""
        self._publish(self.safe_force)


def main(args=None) -> int:
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = BrakeController()
        rclpy.spin(node)
    except ParameterError as exc:
        rclpy.logging.get_logger('brake_controller').error(str(exc))
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            try:
                node.command_safe()  # a controller that stops leaves the brake applied
            except Exception:  # the context may already be shut down by the signal
                pass
            node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
