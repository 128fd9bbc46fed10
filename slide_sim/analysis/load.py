"""Load a recorded run into numpy arrays and derive what an analyst asks of it.

No rclpy, no DDS: files are read with :mod:`slide_sim.recording.bag` (mcap and
mcap-ros2-support), and the energy terms use the physics core's own functions
(:mod:`slide_sim.core.energy`).

>>> run = load('run.mcap')                       # doctest: +SKIP
>>> run['trolley/pose']['x'], run.summary['arrival_time_s']   # doctest: +SKIP

Topics are named as the code names them (``trolley/pose``), whether the file recorded fully
qualified names (``/line2/trolley/pose``) or, as older files did, relative ones
(:mod:`slide_sim.recording.bag` maps them).

Arrays per topic: ``t`` (simulated s since the start) and the message's numeric fields by
dotted name (``x``, ``z``, ``qy`` for poses; ``vx``, ``vz``, ``wy`` for twists; ``data``).
Derived, in ``run.derived`` (arrays on the state time base) and ``run.summary`` (numbers):
speed along the path, deceleration in g, arrival time and speed, max tension and the safety
factor against a breaking load, max sag, the pendulum angle range, braking distance, and
the energy balance (kinetic + potential + elastic, the dissipated work, their residual).
A run of the 3D model (its recorded parameters say so) is rebuilt in 3D from the
poses and twists: the lateral figures (``lateral_swing_max_rad``, ``rider_lateral_offset_max_m``,
``trolley_lateral_offset_max_m``, ``wind_max_mps`` from the ``wind`` topic) join the summary and
the energy balance includes the lateral terms and the wind's work.  Files recorded before the
3D model read as planar runs.

A recording of several riders (``dispatch.count`` > 1) has each rider's topics under
``rider_<i>/``: ``run.riders[i]`` is rider i's run as one rider's would be (its topics by the
one-rider names, with the line's), and ``run.summary`` holds ``riders`` (their summaries) and
the line's figures (:func:`_derive_riders`).
"""

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from slide_sim import topic_names as names
from slide_sim.core.energy import energy_and_power
from slide_sim.core.figures import cable_model
from slide_sim.core.params import (
    SPEC_BY_NAME,
    Params,
    lateral_model,
    release_times,
    rider_params,
    total_weight,
)
from slide_sim.core.units import KMH, METADATA, STANDARD_GRAVITY, sim_time
from slide_sim.recording import bag

BRAKING_THRESHOLD_N = 1.0


def _fields(topic: str, msg) -> dict[str, float]:
    """Flatten the numeric fields of the slide_sim message types."""
    if hasattr(msg, 'pose'):
        p, q = msg.pose.position, msg.pose.orientation
        return {'x': p.x, 'y': p.y, 'z': p.z, 'qx': q.x, 'qy': q.y, 'qz': q.z, 'qw': q.w}
    if hasattr(msg, 'twist'):
        v, w = msg.twist.linear, msg.twist.angular
        return {'vx': v.x, 'vy': v.y, 'vz': v.z, 'wx': w.x, 'wy': w.y, 'wz': w.z}
    if hasattr(msg, 'vector'):
        v = msg.vector
        return {'x': v.x, 'y': v.y, 'z': v.z}
    if hasattr(msg, 'data') and isinstance(msg.data, (int, float)):
        return {'data': float(msg.data)}
    if hasattr(msg, 'clock'):
        return {'clock': msg.clock.sec + msg.clock.nanosec * 1e-9}
    return {}


@dataclass
class RecordedRun:
    """One recorded run: arrays per topic, its parameters, and the derived quantities.

    Not :class:`slide_sim.core.run.Run`, the live run loop: this is what a file holds.
    """

    path: str
    params: dict[str, Any]
    meta: dict[str, str]
    complete: bool
    problem: str | None
    lost_messages: int = 0  # in chunks that failed their CRC (see problem)
    topics: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    derived: dict[str, np.ndarray] = field(default_factory=dict)
    summary: dict[str, Any] = field(default_factory=dict)
    riders: list = field(default_factory=list)  # several riders: one RecordedRun each
    rider: int | None = None                    # which rider of several this run is

    def __getitem__(self, topic: str) -> dict[str, np.ndarray]:
        try:
            return self.topics[topic.lstrip('/') if topic != '/clock' else topic]
        except KeyError:
            raise KeyError(f'{self.path} has no topic {topic!r}; it has '
                           + ', '.join(sorted(self.topics))) from None

    @property
    def label(self) -> str:
        p = self.params
        import os
        mass = p['body.mass']
        who = ''
        if self.rider is not None:
            mass = rider_params(Params(p))[self.rider]['body.mass']
            who = f' rider {self.rider}'
        return (f'{os.path.splitext(os.path.basename(self.path))[0]}{who} (L = '
                f'{p["cable.length"]:g} m, m = {mass:g} kg, Lp = '
                f'{p["body.pendulum_length"]:g} m)')


# The fields each state topic must carry (a foreign type on a slide_sim name is refused).
NEEDED = {names.TROLLEY_POSE: 'x', names.PAYLOAD_POSE: 'x', names.TROLLEY_TWIST: 'vx',
          names.PAYLOAD_TWIST: 'vx', names.CABLE_TENSION: 'data', names.PENDULUM_ANGLE: 'data',
          names.BRAKE_FORCE: 'data', names.BRAKE_COMMAND: 'data'}

STATE_TOPICS = (names.TROLLEY_POSE, names.TROLLEY_TWIST, names.PAYLOAD_POSE,
                names.PAYLOAD_TWIST, names.CABLE_TENSION, names.PENDULUM_ANGLE,
                names.BRAKE_FORCE, names.BRAKE_COMMAND, names.WIND)


def load(path: str, breaking_load: float | None = None) -> RecordedRun:
    """Read ``path`` and derive the quantities; see the module docstring.

    Raises :class:`slide_sim.recording.bag.BagError` when the file is not MCAP or has no slide_sim
    state topics; a file cut short loads what it has, with ``complete`` False and ``problem``.
    """
    source = bag.RunFile(path)
    rows: dict[str, dict[str, list]] = {}
    most = int(SPEC_BY_NAME['dispatch.count'].high)
    wanted = {n for t in STATE_TOPICS for n in names.every_rider_name(t, most)}
    for topic, ns, _, decode in bag.messages(source, wanted):
        try:
            values = _fields(topic, decode())
        except Exception as exc:  # corrupt bytes surface as many error types in the decoder
            source.problem = (f'a {topic} message at t = {sim_time(ns):.3f} s cannot '
                              f'be decoded ({type(exc).__name__}: {exc}); read up to there')
            source.complete = False
            break
        if names.split_rider(topic)[1] not in NEEDED:
            if not values:  # the wind topic of a foreign type: read without it
                continue
        elif NEEDED[names.split_rider(topic)[1]] not in values:
            raise bag.BagError(f'{path}: {topic} carries {_type_of(source, topic)}, not the '
                               'message type slide_sim records there')
        series = rows.setdefault(topic, {'t': []})
        series['t'].append(sim_time(ns))
        for key, value in values.items():
            series.setdefault(key, []).append(value)
    riders = recorded_riders(source)
    first_pose = names.rider_name(names.TROLLEY_POSE, 0, riders)
    if len(rows.get(first_pose, {}).get('t', [])) < 2:
        raise bag.BagError(f'{path} holds no slide_sim state (fewer than two {first_pose} '
                           'messages); '
                           'topics: ' + ', '.join(sorted(c.topic for c in
                                                         source.channels.values())))
    try:
        parameters = source.parameters()
        p = Params(parameters)
    except (ValueError, TypeError) as exc:  # ParameterError and JSON errors are ValueErrors
        raise bag.BagError(f'{path}: the slide_sim metadata record is unusable: {exc}') from None
    run = RecordedRun(path, parameters, source.metadata.get(METADATA, {}), source.complete,
              source.problem, sum(source.lost.values()))
    # Trim to a common length: a corrupt message may leave a field one short.
    run.topics = {}
    for t, series in rows.items():
        n = min(len(v) for v in series.values())
        run.topics[t] = {k: np.asarray(v[:n], float) for k, v in series.items()}
    if riders == 1:
        _derive(run, p, breaking_load)
    else:
        _derive_riders(run, p, riders, breaking_load)
    return run


def recorded_riders(source: bag.RunFile) -> int:
    """Return the riders a recording carries (its ``dispatch.count``; 1 before riders)."""
    try:
        return max(1, int(source.parameters().get('dispatch.count', 1)))
    except (ValueError, TypeError, AttributeError):  # BagError too: refused further on
        return 1


# A rider's energy is not closed on a cable it shares (the cable's elastic energy is the
# line's): these figures are the line's to give, not a rider's.
SHARED_ENERGY = ('energy_start_j', 'energy_end_j', 'dissipated_work_j', 'energy_balance_rel')


RELEASE_SLACK_S = 1e-9  # a sample stamped at the release instant is the rider's first


def _since(series: dict[str, np.ndarray], t0: float) -> dict[str, np.ndarray]:
    """Return the samples of ``series`` from simulated time ``t0`` on."""
    keep = series['t'] >= t0 - RELEASE_SLACK_S
    return {k: v[keep] for k, v in series.items()}


def _derive_riders(run: RecordedRun, p: Params, riders: int,
                   breaking_load: float | None) -> None:
    """Derive each rider's figures as for one (``run.riders``) and the line's.

    ``run.summary``: ``riders`` (one summary a rider, the keys of a one-rider summary; the
    energy terms None, see ``SHARED_ENERGY``; from the rider's release on, ``sim_time_s``
    the line's; ``{'released': False}`` for one not released in the file), and for the line
    the peak tension, the safety
    factor, and ``min_gap_m``: the least distance along the line between neighbouring
    trolleys while both are released (the recorded states; the simulator's own figure is
    in its summary). ``run.derived`` is rider 0's (each rider's in ``run.riders[i]``).
    """
    line = {t: series for t, series in run.topics.items()
            if names.split_rider(t)[0] is None}
    own_params = rider_params(p)
    released = release_times(p)
    run.riders = []
    for i in range(riders):
        own = {names.split_rider(t)[1]: series for t, series in run.topics.items()
               if names.split_rider(t)[0] == i}
        # A rider's run begins at its release (it waited at the platform before).
        mine = {t: _since(series, released[i]) for t, series in {**line, **own}.items()}
        one = RecordedRun(run.path, run.params, run.meta, run.complete, run.problem,
                          run.lost_messages, mine, rider=i)
        pose = mine.get(names.TROLLEY_POSE, {'t': ()})
        if len(pose['t']) < 2:  # not released within the recording
            one.summary = {'released': False, 'samples': len(pose['t'])}
        else:
            _derive(one, own_params[i], breaking_load)
            one.summary.update({'released': True, **dict.fromkeys(SHARED_ENERGY)})
        run.riders.append(one)
    first = run.riders[0]
    run.derived = first.derived
    poses = [run.topics[names.rider_name(names.TROLLEY_POSE, i, riders)] for i in range(riders)]
    gaps = []
    for i in range(riders - 1):
        ahead, behind = poses[i], poses[i + 1]
        n = min(len(ahead['t']), len(behind['t']))
        both = ahead['t'][:n] >= max(released[i], released[i + 1]) - RELEASE_SLACK_S
        if both.any():
            gaps.append(float(np.nanmin(ahead['x'][:n][both] - behind['x'][:n][both])))
    tension = max(r.summary.get('max_tension_n', 0.0) for r in run.riders)
    load = first.summary['cable_breaking_load_n']
    run.summary = {
        'file': run.path,
        'complete': run.complete,
        'lost_messages': run.lost_messages,
        'sim_time_s': first.summary['sim_time_s'],
        'samples': first.summary['samples'],
        'rider_count': riders,
        'riders': [r.summary for r in run.riders],
        'release_times_s': released,
        'min_gap_m': min(gaps) if gaps else None,
        'max_tension_n': tension,
        'cable_breaking_load_n': load,
        'cable_safety_factor': load / tension if tension > 0 else None,
        'cable_model': first.summary['cable_model'],
    }


def _type_of(source: bag.RunFile, topic: str) -> str:
    for channel in source.channels.values():
        if source.topic_of(channel) == topic:
            schema = source.schemas.get(channel.schema_id)
            return schema.name if schema else 'a message without a schema'
    return 'an unknown type'


def _aligned(run: RecordedRun, topic: str, key: str, n: int) -> np.ndarray:
    """Return the field on the trolley/pose time base (a cut file may differ by one)."""
    series = run.topics.get(topic)
    if series is None or key not in series:
        return np.full(n, np.nan)
    values = series[key][:n]
    return np.pad(values, (0, n - len(values)), constant_values=np.nan)


def _kmh(value):
    return None if value is None else value * KMH


def _crossing(t, a, edge, series, start=None):
    """Return the time ``a`` first crosses ``edge`` and each of ``series`` then (linear).

    ``start`` is the sample before the crossing if known; ``(None, (None, ...))`` if there is
    none (or the run starts beyond it).
    """
    if start is None:
        hits = np.nonzero(a >= edge)[0]
        if not len(hits) or hits[0] == 0:
            return None, tuple(None for _ in series)
        start = hits[0] - 1
    i = start + 1
    w = (edge - a[start]) / (a[i] - a[start]) if a[i] != a[start] else 1.0
    return (float(t[start] + w * (t[i] - t[start])),
            tuple(float(s[start] + w * (s[i] - s[start])) for s in series))


def _derive(run: RecordedRun, p: Params, breaking_load: float | None) -> None:
    pose = run.topics['trolley/pose']
    t = pose['t']
    n = len(t)
    a, f = pose['x'], -pose['z']
    u = _aligned(run, 'trolley/twist', 'vx', n)
    v = -_aligned(run, 'trolley/twist', 'vz', n)
    theta = _aligned(run, 'pendulum/angle', 'data', n)
    omega = -_aligned(run, 'payload/twist', 'wy', n)
    tension = _aligned(run, 'cable/tension', 'data', n)
    brake = _aligned(run, 'brake/force', 'data', n)
    g = STANDARD_GRAVITY  # accelerations in g: standard gravity, whatever the ride's g
    # Across the line: zero in a planar run and in files recorded before it.
    uy = _aligned(run, 'trolley/twist', 'vy', n)
    yl = _aligned(run, 'trolley/pose', 'y', n)
    speed = np.sqrt(u * u + uy * uy + v * v)    # the trolley's (the attachment point)
    bu = _aligned(run, 'payload/twist', 'vx', n)
    by = _aligned(run, 'payload/twist', 'vy', n)
    bw = _aligned(run, 'payload/twist', 'vz', n)
    body_speed = np.sqrt(bu * bu + by * by + bw * bw)   # the rider's (the body's centre of mass)
    # The combined centre of mass of trolley and rider (docs/model.md, "Designer read-outs").
    m, mt = p['body.mass'], p['trolley.mass']
    cm_speed = np.sqrt((mt * u + m * bu) ** 2 + (mt * uy + m * by) ** 2
                       + (mt * -v + m * bw) ** 2) / (m + mt)
    lateral = None
    if lateral_model(p):
        # The hanger's angle across the line from the two bodies' positions (State.world:
        # n = (cos phi sin theta, sin phi, cos phi cos theta)), and its rate from the body's
        # angular velocity (phi' cos theta, -theta', phi' sin theta).
        dx = _aligned(run, 'payload/pose', 'x', n) - a
        dy = _aligned(run, 'payload/pose', 'y', n) - yl
        dz = _aligned(run, 'payload/pose', 'z', n) + f
        phi = np.arctan2(dy, np.hypot(dx, dz))
        oph = (_aligned(run, 'payload/twist', 'wx', n) * np.cos(theta)
               + _aligned(run, 'payload/twist', 'wz', n) * np.sin(theta))
        lateral = (yl, phi, uy, oph)
        run.derived.update(y=yl, phi=phi, body_y=yl + dy)
    decel = -np.gradient(speed, t) / g if n > 1 else np.zeros(n)
    body_decel = -np.gradient(body_speed, t) / g if n > 1 else np.zeros(n)
    run.derived.update(t=t, a=a, f=f, speed=speed, decel_g=decel, theta=theta,
                       tension=tension, brake_force=brake, body_speed=body_speed,
                       body_decel_g=body_decel, cm_speed=cm_speed)

    # Energy: the core's own E(y) on the recorded state, and the dissipated work as the
    # trapezoid integral of the core's dissipated power, with the applied brake force.
    energy, power = energy_and_power(p, t, a, f, theta, u, v, omega, brake, lateral)
    work = np.concatenate(([0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t))))
    run.derived.update(energy=energy, dissipated_work=work)

    span = p['cable.span']
    arrival_time, at_arrival = _crossing(t, a, span, (cm_speed, body_speed, speed))
    arrived = np.nonzero(a >= span)[0]
    passed = np.nonzero((a > span * (1.0 + 1e-9)) | (a < 0.0))[0]
    passed_support = {'support': None, 'time_s': None, 'speed_kmh': None}
    if len(passed) and passed[0] > 0:
        side = 'lower' if a[passed[0]] > span else 'upper'
        when, (v_cm,) = _crossing(t, a, span if side == 'lower' else 0.0, (cm_speed,),
                                  start=passed[0] - 1)
        passed_support = {'support': side, 'time_s': when,
                          'speed_kmh': None if v_cm is None else v_cm * KMH}
    before = slice(0, arrived[0] if len(arrived) else n)
    braking = brake[before] > BRAKING_THRESHOLD_N
    step_length = np.concatenate((np.sqrt(np.diff(a) ** 2 + np.diff(np.nan_to_num(yl)) ** 2
                                          + np.diff(f) ** 2), [0.0]))[before]
    weight = total_weight(p)
    scale = max(float(np.nanmax(0.5 * (p['body.mass'] + p['trolley.mass']) * speed ** 2)),
                weight * 1.0)
    max_tension = float(np.nanmax(tension))
    # The recording holds the line's breaking load; an explicit one (--breaking-load) wins.
    breaking_load = p['cable.breaking_load'] if breaking_load is None else breaking_load

    def peak(values, part=slice(None)):
        return max(0.0, float(np.nanmax(values[part]))) if n > 1 else 0.0

    run.summary = {
        'file': run.path,
        'complete': run.complete,
        'lost_messages': run.lost_messages,
        'sim_time_s': float(t[-1]),
        'samples': n,
        'arrival_time_s': arrival_time,
        'arrival_speed_kmh': _kmh(at_arrival[0]),
        'rider_arrival_speed_kmh': _kmh(at_arrival[1]),
        'trolley_arrival_speed_kmh': _kmh(at_arrival[2]),
        'passed_support': passed_support,
        'max_speed_kmh': float(np.nanmax(cm_speed)) * KMH,
        'rider_max_speed_kmh': float(np.nanmax(body_speed)) * KMH,
        'trolley_max_speed_kmh': float(np.nanmax(speed)) * KMH,
        'rider_max_decel_g': peak(body_decel),
        'rider_max_decel_before_arrival_g': peak(body_decel, before),
        'trolley_max_decel_g': peak(decel),
        'trolley_max_decel_before_arrival_g': peak(decel, before),
        'max_tension_n': max_tension,
        'cable_breaking_load_n': breaking_load,
        'cable_safety_factor': breaking_load / max_tension if max_tension > 0 else None,
        'cable_model': cable_model(p),
        'max_sag_m': float(np.nanmax(f)),
        'max_sag_below_chord_m': float(np.nanmax(f - a * p['cable.height_difference'] / span)),
        'theta_min_rad': float(np.nanmin(theta)),
        'theta_max_rad': float(np.nanmax(theta)),
        'swing_angle_max_rad': float(np.nanmax(np.abs(theta))),
        'braking_distance_m': float(np.sum(step_length[braking])),
        'energy_start_j': float(energy[0]),
        'energy_end_j': float(energy[-1]),
        'dissipated_work_j': float(work[-1]),
        'energy_balance_rel': float(abs(energy[-1] - energy[0] + work[-1]) / scale),
    }
    if lateral is not None:
        body_y = run.derived['body_y']
        run.summary.update({
            'lateral_swing_max_rad': float(np.nanmax(np.abs(lateral[1]))),
            'rider_lateral_offset_max_m': float(np.nanmax(np.abs(body_y))),
            'trolley_lateral_offset_max_m': float(np.nanmax(np.abs(yl))),
        })
        wind_series = run.topics.get(names.WIND)
        if wind_series is not None and 'x' in wind_series:
            run.summary['wind_max_mps'] = float(np.nanmax(np.sqrt(
                wind_series['x'] ** 2 + wind_series['y'] ** 2 + wind_series['z'] ** 2)))
