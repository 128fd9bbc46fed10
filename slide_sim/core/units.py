"""Constants every layer shares: units, the simulated time base, exit codes, the metadata name.

One definition each, so that the node, the recorder, the readers and the tools cannot drift.
"""

KMH = 3.6                      # km/h per m/s
STANDARD_GRAVITY = 9.80665     # m/s^2, for accelerations quoted in g (ISO 80000-3)

# Simulated t = 0 is stamped 1 s of ROS time, because a ROS time of 0 reads as "unset" (tf2,
# message_filters and use_sim_time nodes wait for a non-zero clock).
SIM_EPOCH_NS = 1_000_000_000

# Exit statuses of every slide_sim executable.
EXIT_OK = 0
EXIT_FAILED = 1        # the run started but could not be completed (integration failure, ...)
EXIT_BAD_INPUT = 2     # refused before anything ran: a bad parameter, file or argument

# Name of the MCAP metadata record that holds a run's parameters.
METADATA = 'slide_sim'


def stamp_ns(t: float) -> int:
    """Return the ROS time in ns of simulated time ``t`` (s)."""
    return SIM_EPOCH_NS + int(round(t * 1e9))


def sim_time(ns: int) -> float:
    """Return the simulated time (s) of a ROS time in ns."""
    return (ns - SIM_EPOCH_NS) * 1e-9
