"""The names of slide_sim's topics, for every layer (no ROS import: analysis reads them too).

Relative names, so that a namespace applies; ``/clock``, ``/diagnostics``, ``/parameter_events``
and ``/tf`` are global by ROS convention.  Types and QoS are in
:data:`slide_sim.messages.topics.TOPICS`, the one table that lines them up.
"""

CLOCK = '/clock'
TROLLEY_POSE = 'trolley/pose'
TROLLEY_TWIST = 'trolley/twist'
PAYLOAD_POSE = 'payload/pose'
PAYLOAD_TWIST = 'payload/twist'
CABLE_TENSION = 'cable/tension'
PENDULUM_ANGLE = 'pendulum/angle'
BRAKE_FORCE = 'brake/force'
ANCHOR_UPPER = 'anchors/upper/wrench'
ANCHOR_LOWER = 'anchors/lower/wrench'
RIDER_ACCELERATION = 'rider/acceleration'
DEVICES = 'devices/state'
WIND = 'wind'
BRAKE_COMMAND = 'brake/command'
MARKERS = 'markers'
DIAGNOSTICS = '/diagnostics'
PARAMETER_EVENTS = '/parameter_events'
TF = '/tf'

# The topics of one rider: with several riders on the line each goes under ``rider_<i>/``
# (``rider_1/trolley/pose``); the others (the clock, the cable's tension, the anchors, the
# markers, /tf, diagnostics, parameter events) are the line's. One rider: every name as above.
PER_RIDER = frozenset((TROLLEY_POSE, TROLLEY_TWIST, PAYLOAD_POSE, PAYLOAD_TWIST, PENDULUM_ANGLE,
                       BRAKE_FORCE, RIDER_ACCELERATION, DEVICES, WIND, BRAKE_COMMAND))
RIDER_PREFIX = 'rider_'


def rider_name(name: str, rider: int, riders: int) -> str:
    """Return the name of topic ``name`` for ``rider`` of ``riders`` (unchanged for one)."""
    if riders == 1 or name not in PER_RIDER:
        return name
    return f'{RIDER_PREFIX}{rider}/{name}'


def split_rider(name: str) -> tuple[int | None, str]:
    """Return ``(rider, topic)`` of a name :func:`rider_name` made (rider None: no prefix)."""
    if name.startswith(RIDER_PREFIX):
        head, sep, rest = name.partition('/')
        index = head[len(RIDER_PREFIX):]
        if sep and index.isdigit() and rest in PER_RIDER:
            return int(index), rest
    return None, name


def every_rider_name(name: str, most: int) -> set[str]:
    """Return ``name`` as one rider and as each of up to ``most`` riders would publish it.

    A reader asks for these before it knows a file's rider count (its metadata comes with
    its messages).
    """
    return {name, *(rider_name(name, i, max(2, most)) for i in range(most))}
