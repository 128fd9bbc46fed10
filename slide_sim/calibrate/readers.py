"""Readers of the formats speed tests come in: CSV (+ column names), GPX, MCAP.

Each returns a :class:`slide_sim.calibrate.series.Series` (times, positions, speeds and the
row of each in the file) or raises :class:`CalibrationError` naming the ride, the file and the
row.  Positions are the horizontal distance from the upper support (the model's ``a``).
"""

import csv
import math
from typing import Any, Callable, Mapping

import numpy as np

from slide_sim.calibrate.errors import CalibrationError, where
from slide_sim.calibrate.line_frame import LineFrame
from slide_sim.calibrate.series import Series

CSV_ROLES = ('time', 'speed', 'position')
# The message types a ROS speed topic may have, by schema name.
NAVSATFIX, TWIST, FLOAT64 = ('sensor_msgs/msg/NavSatFix', 'geometry_msgs/msg/TwistStamped',
                             'std_msgs/msg/Float64')
TOPIC_TYPES = (NAVSATFIX, TWIST, FLOAT64)


def speeds_from_positions(t: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Speed along the line from positions at times (central differences), m/s."""
    return np.abs(np.gradient(a, t)) if len(t) > 1 else np.zeros(len(t))


def read_csv(ride: str, path: str, columns: Any, scale: float) -> Series:
    """Read a CSV of time and/or position and speed; ``columns`` names them.

    The first row holds the column names; lines starting with ``#`` and blank lines are
    skipped.  Speeds are multiplied by ``scale`` (the unit's m/s), times are s, positions m.
    """
    if not isinstance(columns, Mapping) or 'speed' not in columns \
            or not ({'time', 'position'} & set(columns)) \
            or any(k not in CSV_ROLES for k in columns):
        raise CalibrationError(f'{where(ride, path)}: columns = {repr(columns)[:60]}: allowed is '
                               '{time: NAME, speed: NAME} and/or position: NAME (the CSV '
                               "header's names), in the ride or in a YAML beside the CSV")
    try:
        with open(path, encoding='utf-8', newline='') as stream:
            lines = list(enumerate(csv.reader(stream), start=1))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise CalibrationError(f'{where(ride, path)}: cannot be read as CSV text ({exc})'
                               ) from None
    lines = [(k, row) for k, row in lines if row and not row[0].lstrip().startswith('#')
             and any(c.strip() for c in row)]
    if not lines:
        raise CalibrationError(f'{where(ride, path)}: the file is empty')
    _, header = lines[0]
    header = [h.strip() for h in header]
    index = {}
    for role, name in columns.items():
        if name not in header:
            raise CalibrationError(f'{where(ride, path)}: no column {name!r} (for {role}); '
                                   f'the header has {", ".join(map(repr, header))}')
        index[role] = header.index(name)
    values = {role: [] for role in index}
    rows = []
    for k, row in lines[1:]:
        for role, j in index.items():
            cell = row[j].strip() if j < len(row) else ''
            try:
                value = float(cell)
            except ValueError:
                raise CalibrationError(f'{where(ride, path, k, "line")}: column '
                                       f'{columns[role]!r} = {cell!r} is not a number'
                                       ) from None
            values[role].append(value)
        rows.append(k)

    def arr(role):
        return np.array(values[role], float) if role in values else None
    return Series(time=arr('time'), position=arr('position'), speed=arr('speed') * scale,
                  rows=np.array(rows), row_label='line', quantity='speed', clock='release')


def _extension_speed(point) -> float | None:
    """Return a GPX 1.1 speed from an extension (Garmin TrackPointExtension ``speed``)."""
    for ext in getattr(point, 'extensions', None) or ():
        for node in ext.iter():
            if node.tag.rsplit('}', 1)[-1].lower() == 'speed' and node.text:
                try:
                    return float(node.text)
                except ValueError:
                    return None
    return None


def on_line(ride: str, path: str, label: str, rows, a, offset, frame: LineFrame,
            max_offset: float, line_span: float | None, notes: list[str]) -> np.ndarray:
    """Return the mask of fixes on the line; refuse a track that never lies on it."""
    span = frame.span
    if line_span is not None and abs(span - line_span) > max(0.01 * line_span, max_offset):
        notes.append(f"the supports' coordinates are {span:.1f} m apart horizontally, the "
                     f"line's cable.span is {line_span:g} m: check the coordinates")
    inside = (np.abs(offset) <= max_offset) & (a >= -max_offset) & (a <= span + max_offset)
    if not inside.any():
        # Distance to the segment between the supports, to say how far off the track is.
        along = np.clip(a, 0.0, span)
        dist = np.hypot(a - along, offset)
        i = int(np.argmin(dist))
        raise CalibrationError(f'{where(ride, path)}: the GPS track never lies on the line: of '
                               f'{len(a)} fixes none is within {max_offset:g} m of the line '
                               f'between the supports (closest {dist[i]:.0f} m, at {label} '
                               f"{int(rows[i])}); check the supports' coordinates, or "
                               'max_offset')
    if not inside.all():
        notes.append(f'{int((~inside).sum())} fix(es) more than {max_offset:g} m beside the '
                     'line or beyond its supports left out')
    return inside


def read_gpx(ride: str, path: str, frame: LineFrame, max_offset: float,
             line_span: float | None) -> Series:
    """Read a GPX track (gpxpy) and project its fixes onto the line.

    Speeds: GPX 1.0 ``<speed>``, or a GPX 1.1 extension's ``speed`` (Garmin
    TrackPointExtension), else from the projected positions (central differences: noisy).
    Times are s since the track's first fix.
    """
    import gpxpy
    import gpxpy.gpx
    try:
        with open(path, encoding='utf-8') as stream:
            gpx = gpxpy.parse(stream)
    except (gpxpy.gpx.GPXException, UnicodeDecodeError, ValueError) as exc:
        raise CalibrationError(f'{where(ride, path)}: not a GPX file ({exc})') from None
    points = [p for track in gpx.tracks for seg in track.segments for p in seg.points]
    if not points:
        raise CalibrationError(f'{where(ride, path)}: the GPX file has no track points')
    notes: list[str] = []
    t0 = None
    times, lat, lon, ele, speed = [], [], [], [], []
    for k, p in enumerate(points, start=1):
        if p.time is None:
            raise CalibrationError(f'{where(ride, path, k, "point")}: a fix without a time; a '
                                   'speed test needs the time of every fix')
        if t0 is not None and (p.time.tzinfo is None) != (t0.tzinfo is None):
            raise CalibrationError(f'{where(ride, path, k, "point")}: time {p.time} is '
                                   f'{"without" if p.time.tzinfo is None else "with"} a time '
                                   f'zone, the first fix ({t0}) is not: allowed is every '
                                   '<time> in UTC (ending in Z) or every one without a zone')
        t0 = t0 or p.time
        times.append((p.time - t0).total_seconds())
        lat.append(p.latitude)
        lon.append(p.longitude)
        ele.append(p.elevation if p.elevation is not None else math.nan)
        s = p.speed if p.speed is not None else _extension_speed(p)
        speed.append(math.nan if s is None else float(s))
    t = np.array(times)
    rows = np.arange(1, len(points) + 1)
    a, offset, _ = frame.project(lat, lon, ele)
    speed = np.array(speed)
    if np.isnan(speed).all():
        notes.append('the track has no speeds: computed from the positions along the line '
                     '(noisy; a logger that records its Doppler speed is better)')
        for i in range(1, len(t)):
            if not t[i] > t[i - 1]:
                raise CalibrationError(f'{where(ride, path, i + 1, "point")}: time '
                                       f'{points[i].time} is not after the fix before: the '
                                       'fixes must be in time order')
        speed = speeds_from_positions(t, a)
    elif np.isnan(speed).any():
        i = int(np.flatnonzero(np.isnan(speed))[0])
        raise CalibrationError(f'{where(ride, path, i + 1, "point")}: a fix without a speed '
                               'while others have one')
    keep = on_line(ride, path, 'point', rows, a, offset, frame, max_offset, line_span, notes)
    return Series(time=t[keep], position=a[keep], speed=speed[keep], rows=rows[keep],
                  row_label='point', quantity='ground_speed', clock='unknown', notes=notes)


def read_mcap(ride: str, path: str, topic: Any, scale: float,
              frame: Callable[[], LineFrame], max_offset: float, line_span: float | None,
              quantity: str | None = None) -> Series:
    """Read a speed topic of an MCAP recording (NavSatFix, TwistStamped or Float64).

    Times: the header stamps (the log time for Float64); for a slide_sim recording they are
    simulated time, so they count from the release.  ``frame()`` gives the line's frame for
    NavSatFix fixes.  TwistStamped gives ``|linear|`` (``quantity`` ``speed``) or its
    horizontal part (``ground_speed``), Float64 the value times ``scale``.
    """
    from slide_sim.core.units import METADATA, sim_time
    from slide_sim.recording import bag
    if not isinstance(topic, str) or not topic:
        raise CalibrationError(f'{where(ride, path)}: name the speed topic: topic: NAME '
                               '(sensor_msgs/NavSatFix, geometry_msgs/TwistStamped or '
                               'std_msgs/Float64)')
    run = bag.RunFile(path)
    kind = None
    stamps, speeds, lat, lon, alt, rows = [], [], [], [], [], []
    dropped = 0
    try:
        for k, (_, log_ns, _, decode) in enumerate(bag.messages(run, {topic}), start=1):
            if kind is None:
                channel = next(c for c in run.channels.values()
                               if topic in (c.topic, run.topic_of(c)))
                schema = run.schemas.get(channel.schema_id)
                kind = schema.name if schema is not None else ''
                if kind not in TOPIC_TYPES:
                    raise CalibrationError(f'{where(ride, path)}: topic {repr(topic)[:60]}'
                                           f' has the type '
                                           f'{kind or "(no schema)"}; allowed are '
                                           + ', '.join(TOPIC_TYPES))
            msg = decode()
            if kind == FLOAT64:
                ns, value = log_ns, float(msg.data) * scale
            else:
                ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
                if kind == TWIST:
                    lin = msg.twist.linear
                    value = math.hypot(lin.x, lin.y) if quantity == 'ground_speed' \
                        else math.sqrt(lin.x ** 2 + lin.y ** 2 + lin.z ** 2)
                else:
                    if msg.status.status < 0:  # STATUS_NO_FIX
                        dropped += 1
                        continue
                    value = math.nan
                    lat.append(msg.latitude)
                    lon.append(msg.longitude)
                    alt.append(msg.altitude)
            stamps.append(ns)
            speeds.append(value)
            rows.append(k)
    except bag.BagError as exc:
        raise CalibrationError(f'{where(ride, path)}: {exc}') from None
    if kind is None:
        raise CalibrationError(f'{where(ride, path)}: no message on topic {repr(topic)[:60]}'
                               f'; the file '
                               f'has {run.topic_list()}')
    notes = []
    if run.problem:
        notes.append(f'{run.problem}; using what it holds')
    if dropped:
        notes.append(f'{dropped} NavSatFix message(s) without a fix left out')
    slide_sim_file = METADATA in run.metadata
    ns = np.array(stamps, dtype=np.int64)
    t = np.array([sim_time(int(v)) for v in ns]) if slide_sim_file else ns * 1e-9
    rows = np.array(rows)
    clock = 'release' if slide_sim_file else 'unknown'
    if kind != NAVSATFIX:
        return Series(time=t, position=None, speed=np.array(speeds), rows=rows,
                      row_label='message', quantity='speed', clock=clock, notes=notes)
    line = frame()
    a, offset, _ = line.project(lat, lon, alt)
    for i in range(1, len(t)):
        if not t[i] > t[i - 1]:
            raise CalibrationError(f'{where(ride, path, int(rows[i]), "message")}: stamp '
                                   f'{t[i]!r} s is not after the fix before')
    speed = speeds_from_positions(t, a)
    notes.append('NavSatFix has no speed: computed from the positions along the line')
    keep = on_line(ride, path, 'message', rows, a, offset, line, max_offset, line_span, notes)
    return Series(time=t[keep], position=a[keep], speed=speed[keep], rows=rows[keep],
                  row_label='message', quantity='ground_speed', clock=clock, notes=notes)
