"""The one place that defines the QoS of every slide_sim topic."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


def _reliable(depth: int, durability: DurabilityPolicy) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE, durability=durability)


def state_qos() -> QoSProfile:
    """State topics: keep-last, reliable, volatile, so ros2 bag and default subscribers match."""
    return _reliable(10, DurabilityPolicy.VOLATILE)


def command_qos() -> QoSProfile:
    """Brake commands: reliable, so that a lockstep controller's answer is never dropped.

    One keep-last queue holds every publisher's commands: when another publisher floods the
    topic faster than the node takes for a moment (a step, the machine busy elsewhere), the
    oldest are pushed out, a controller's answer among them. A deep queue rides out such
    bursts (a step needs only the newest valid command, and the node takes the queue in
    order); no depth helps against a flood that outruns the node for good.
    """
    return _reliable(100, DurabilityPolicy.VOLATILE)


def clock_qos() -> QoSProfile:
    """``/clock``: reliable keep-last; rclpy's TimeSource (best effort, depth 1) matches it."""
    return _reliable(10, DurabilityPolicy.VOLATILE)


def latched_qos() -> QoSProfile:
    """Low-rate topics (markers): transient local, so a late RViz still gets the last one."""
    return _reliable(1, DurabilityPolicy.TRANSIENT_LOCAL)


def diagnostics_qos() -> QoSProfile:
    """``/diagnostics``: reliable keep-last 10, what diagnostic_aggregator and rqt subscribe."""
    return _reliable(10, DurabilityPolicy.VOLATILE)


def parameter_events_qos() -> QoSProfile:
    """``/parameter_events``: rclpy's own profile for it (reliable, keep-last 1000)."""
    return _reliable(1000, DurabilityPolicy.VOLATILE)



def tf_qos() -> QoSProfile:
    """``/tf``: what tf2_ros's TransformBroadcaster offers (reliable, volatile, keep-last 100)."""
    return _reliable(100, DurabilityPolicy.VOLATILE)
