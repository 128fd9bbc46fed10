"""Measured rides: what ``RIDES.yaml`` lists, read and checked into :class:`Ride` objects.

A ride is one measured run down the line with what is known about it::

    supports:                           # GPS rides only: where the line is (degrees, m)
      upper: {lat: 46.0, lon: 14.5, ele: 1000.0}
      lower: {lat: 45.9973, lon: 14.5068, ele: 940.0}
    rides:
      - file: ride01.csv                # .csv, .gpx or .mcap; a path is relative to this file
        columns: {time: t, speed: v}    # CSV: the column names; add `position: x` if measured
        speed_unit: m/s                 # m/s (default), km/h, mph or kn
        set: {body.mass: 82.0, resistance.wind_speed: 1.5}   # known for this ride
      - file: ride02.gpx
        set: {body.mass: 64.0}
      - file: run.mcap
        topic: payload/twist            # sensor_msgs/NavSatFix, geometry_msgs/TwistStamped or
                                        # std_msgs/Float64

Optional keys of a ride: ``name`` (default: the file's stem), ``body`` (``rider``, the
default: the instrument measured the rider's centre of mass, as a radar gun or a GPS on the
rider does; or ``trolley``), ``quantity`` (``speed`` along the path, the default for CSV and
TwistStamped, or ``ground_speed``, horizontal, the default for GPS), ``at`` (``time`` or
``position``: where the speeds are compared; default ``position`` when positions are
measured), ``release_time`` (s on the file's clock at which the rider was let go, or ``fit``:
fitted as a nuisance parameter with its own interval; default 0,
and for slide_sim recordings their simulated time), ``sigma`` (m/s, the speed uncertainty:
weights the ride against the others, default 1), ``supports`` and ``max_offset`` (m, how far
beside the line a GPS fix may lie, default 15) to override the file's top level.

Every mistake raises :class:`CalibrationError` naming the ride, the file, the row and what is
allowed.
"""

from dataclasses import dataclass, field
import math
import os
from typing import Any, Mapping

import numpy as np

from slide_sim.calibrate import readers
from slide_sim.calibrate.errors import CalibrationError, where
from slide_sim.calibrate.line_frame import LineFrame, Support
from slide_sim.calibrate.series import Series
from slide_sim.core.params import SPEC_BY_NAME, ParameterError
from slide_sim.core.params_file import ParamsFileError, read_params_yaml

BODIES = ('rider', 'trolley')
QUANTITIES = ('speed', 'ground_speed')
ABSCISSAE = ('time', 'position')
SPEED_UNITS = {'m/s': 1.0, 'km/h': 1.0 / 3.6, 'mph': 0.44704, 'kn': 1852.0 / 3600.0}
MIN_POINTS = 5          # a ride with fewer usable points is refused
MIN_MOVING_SPEED = 1.0  # m/s: slower fixes are left out of a ride compared by position
RIDE_KEYS = ('file', 'name', 'columns', 'speed_unit', 'set', 'body', 'quantity', 'at',
             'release_time', 'sigma', 'topic', 'supports', 'max_offset', 'window')
TOP_KEYS = ('rides', 'supports', 'max_offset', 'description')
DEFAULT_MAX_OFFSET = 15.0
SIGMA_RANGE = (1e-3, 100.0)   # m/s: a speed uncertainty a real instrument can have
SUPPORT_MARGIN = 5.0          # m: positions this near a support are not compared
MAX_RIDE_S = 1200.0           # s from the release: no ride on a line lasts longer
NAME_CHARS = frozenset('abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.-+')
MAX_NAME = 64                 # characters: a ride's name becomes its figure's file name


@dataclass
class Ride:
    """One measured ride, checked and ready to compare with a simulation.

    ``x`` holds the abscissa of every point (``at`` = ``time``: s since the release;
    ``position``: m from the upper support), ``speed`` the measured speeds (m/s) of ``body``
    as ``quantity``; ``rows`` the row numbers in the file, for messages.
    """

    name: str
    path: str
    set: dict[str, Any]
    body: str
    quantity: str
    at: str
    x: np.ndarray
    speed: np.ndarray
    rows: np.ndarray
    row_label: str
    sigma: float = 1.0
    notes: list[str] = field(default_factory=list)
    fmt: str = ''
    window: tuple[float, float] | None = None   # the ride's own window: no default cut
    sigma_given: bool = False                    # sigma: in the ride (else from the data)
    unit: str = 'm/s'                            # the speed unit the file was declared in
    fit_release: bool = False                    # release_time: fit (a nuisance parameter)
    release_given: bool = False                  # release_time: in the ride

    def keep(self, mask: np.ndarray) -> None:
        """Keep only the points where ``mask`` is true."""
        self.x, self.speed, self.rows = self.x[mask], self.speed[mask], self.rows[mask]

    @property
    def n(self) -> int:
        return len(self.x)

    def place(self, i: int | None = None) -> str:
        return where(self.name, self.path, None if i is None else int(self.rows[i]),
                     self.row_label)

    def describe(self) -> dict[str, Any]:
        """Return the data used, for fit.json."""
        return {'name': self.name, 'file': self.path, 'format': self.fmt, 'set': self.set,
                'body': self.body, 'quantity': self.quantity, 'at': self.at,
                'points': self.n, 'sigma': self.sigma,
                'x_range': [float(self.x[0]), float(self.x[-1])], 'notes': self.notes}


def _choice(ride: str, path: str, key: str, value: Any, allowed) -> str:
    if value not in allowed:
        raise CalibrationError(f'{where(ride, path)}: {key} = {_short(repr(value))}'
                               f': allowed is one of '
                               + ', '.join(map(repr, allowed)))
    return value


def _number(ride: str, path: str, key: str, value: Any, low: float | None = None,
            low_open: bool = False) -> float:
    ok = not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
    if ok and low is not None:
        ok = value > low if low_open else value >= low
    if not ok:
        bound = '' if low is None else f' {">" if low_open else ">="} {low}'
        raise CalibrationError(f'{where(ride, path)}: {key} = {_short(repr(value))}'
                               f': allowed is a finite '
                               f'number{bound}')
    return float(value)


def supports_from(value: Any, context: str) -> LineFrame:
    """Build the line's frame from ``{upper: {lat, lon, ele}, lower: {...}}``."""
    shape = '{upper: {lat: .., lon: .., ele: ..}, lower: {lat: .., lon: .., ele: ..}}'
    if not isinstance(value, Mapping) or set(value) != {'upper', 'lower'}:
        raise CalibrationError(f'{context}: supports = {_short(repr(value))}: allowed is {shape}')
    ends = {}
    for end in ('upper', 'lower'):
        point = value[end]
        if not isinstance(point, Mapping) or set(point) != {'lat', 'lon', 'ele'}:
            raise CalibrationError(f'{context}: supports.{end} = {_short(repr(point))}'
                                   f': allowed is '
                                   '{lat: degrees, lon: degrees, ele: m}')
        for key, low, high in (('lat', -89.0, 89.0), ('lon', -180.0, 180.0),
                               ('ele', -1e4, 1e5)):
            v = point[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not low <= v <= high:
                raise CalibrationError(f'{context}: supports.{end}.{key} = {_short(repr(v))}'
                                       f': allowed is '
                                       f'a number in [{low}, {high}]')
        ends[end] = Support(float(point['lat']), float(point['lon']), float(point['ele']))
    try:
        return LineFrame(ends['upper'], ends['lower'])
    except ValueError as exc:
        raise CalibrationError(f'{context}: supports: {exc}') from None


def _overrides(ride: str, path: str, value: Any) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise CalibrationError(f'{where(ride, path)}: set = {_short(repr(value))}'
                               f': allowed is a mapping '
                               'of parameter names to values, e.g. {body.mass: 82.0}')
    out = {}
    for name, v in value.items():
        spec = SPEC_BY_NAME.get(name)
        if spec is None or spec.group != 'physics':
            raise CalibrationError(f'{where(ride, path)}: set: {_short(repr(name))}'
                                   f' is not a physics '
                                   'parameter (see slide_sim/core/params.py, e.g. body.mass, '
                                   'resistance.wind_speed, cable.temperature)')
        try:
            out[name] = spec.coerce(v)
        except ParameterError as exc:
            raise CalibrationError(f'{where(ride, path)}: set: {exc}') from None
    return out


def load(path: str, line_span: float | None = None, body: str = 'rider') -> list[Ride]:
    """Read ``RIDES.yaml`` and every ride it lists; return the checked rides.

    ``line_span`` (m, the line's ``cable.span``) lets a GPS ride warn when the supports'
    coordinates do not match the line, and bounds the positions.  ``body`` is the body of a
    ride that does not name its own.
    """
    doc = read_yaml(path, f'RIDES file {path!r}')
    if not isinstance(doc, Mapping) or not isinstance(doc.get('rides'), list) \
            or not doc['rides']:
        raise CalibrationError(f'RIDES file {path!r}: allowed is a mapping with rides: a '
                               'non-empty list of {file: ..., set: {...}}')
    unknown = [k for k in doc if k not in TOP_KEYS]
    if unknown:
        raise CalibrationError(f'RIDES file {path!r}: unknown key(s) '
                               f'{", ".join(map(repr, unknown))}; allowed: {", ".join(TOP_KEYS)}')
    folder = os.path.dirname(os.path.abspath(path))
    rides, names = [], set()
    for k, entry in enumerate(doc['rides']):
        ride = read_entry(entry, folder, doc, k, line_span, body)
        if ride.name in names:
            raise CalibrationError(f'RIDES file {path!r}: two rides are named {ride.name!r}; '
                                   'give each a name:')
        names.add(ride.name)
        rides.append(ride)
    return rides


def read_yaml(path: str, what: str) -> Any:
    """Read a RIDES file (or the YAML beside a CSV) with the params files' reader.

    The same number rules (YAML 1.2 as ROS 2 reads them: ``8.0e1`` a number, ``1:20`` and
    ``1_0.0`` strings) and the same limits (size, nesting, no anchors or aliases, no key
    given twice), so that one file means one thing wherever slide_sim reads it.
    """
    try:
        return read_params_yaml(path)
    except ParamsFileError as exc:
        reason = str(exc).replace(f'params file {path}', '', 1).lstrip(':, ')
        raise CalibrationError(f'{what}: {reason}') from None
    except ParameterError as exc:
        raise CalibrationError(f'{what}: allowed is {exc.allowed}') from None


def check_name(name: Any, file: str, k: int) -> str:
    """Refuse a ride name that cannot be a file name inside --out (it names the figure)."""
    text = str(name)
    if not (0 < len(text) <= MAX_NAME and set(text) <= NAME_CHARS
            and not text.startswith('.')):
        raise CalibrationError(f'rides[{k}] ({os.path.basename(file)}): name = {_short(text)!r}'
                               f': allowed is 1 to {MAX_NAME} letters, digits and _ . - + '
                               "(not starting with .): it names the ride's figure in --out")
    return text


def _short(text: str) -> str:
    return text if len(text) <= 40 else text[:37] + '...'


SIDECAR_KEYS = ('columns', 'speed_unit')


def sidecar(name: str, file: str) -> dict[str, Any]:
    """Return the keys of the YAML beside a CSV (``ride01.yaml``), if there is one."""
    path = os.path.splitext(file)[0] + '.yaml'
    if not os.path.isfile(path):
        return {}
    doc = read_yaml(path, where(name, path))
    if not isinstance(doc, Mapping) or any(k not in SIDECAR_KEYS for k in doc):
        raise CalibrationError(f'{where(name, path)}: the YAML beside a CSV holds '
                               + ' and '.join(SIDECAR_KEYS) + f', not {_short(repr(doc))}')
    return dict(doc)


def read_entry(entry: Any, folder: str, top: Mapping, k: int,
               line_span: float | None = None, body: str = 'rider') -> Ride:
    """Read and check one ``rides:`` entry (``k`` counts from 0)."""
    if not isinstance(entry, Mapping) or not isinstance(entry.get('file'), str):
        raise CalibrationError(f'rides[{k}] = {_short(repr(entry))}'
                               f': allowed is a mapping with file: '
                               'PATH (.csv, .gpx or .mcap)')
    file = os.path.join(folder, entry['file'])
    name = check_name(entry.get('name') or os.path.splitext(os.path.basename(file))[0],
                      file, k)
    unknown = [key for key in entry if key not in RIDE_KEYS]
    if unknown:
        raise CalibrationError(f'{where(name, file)}: unknown key(s) '
                               f'{", ".join(map(repr, unknown))}; allowed: {", ".join(RIDE_KEYS)}')
    if not os.path.isfile(file):
        raise CalibrationError(f'{where(name, file)}: no such file (paths are relative to the '
                               'RIDES file)')
    fmt = os.path.splitext(file)[1].lower().lstrip('.')
    if fmt == 'csv':
        entry = {**sidecar(name, file), **entry}
    unit = entry.get('speed_unit', 'm/s')
    if not isinstance(unit, str) or unit not in SPEED_UNITS:
        raise CalibrationError(f'{where(name, file)}: speed_unit = {_short(repr(unit))}'
                               f': allowed is one of '
                               + ', '.join(SPEED_UNITS))
    max_offset = _number(name, file, 'max_offset',
                         entry.get('max_offset', top.get('max_offset', DEFAULT_MAX_OFFSET)),
                         0.0, low_open=True)
    supports = entry.get('supports', top.get('supports'))

    def frame() -> LineFrame:
        if supports is None:
            raise CalibrationError(f"{where(name, file)}: a GPS ride needs the supports' "
                                   'coordinates: supports: {upper: {lat, lon, ele}, lower: '
                                   '{lat, lon, ele}} in the RIDES file (or in the ride)')
        return supports_from(supports, where(name, file))

    if fmt == 'csv':
        series = readers.read_csv(name, file, entry.get('columns'), SPEED_UNITS[unit])
    elif fmt == 'gpx':
        series = readers.read_gpx(name, file, frame(), max_offset, line_span)
    elif fmt == 'mcap':
        series = readers.read_mcap(name, file, entry.get('topic'), SPEED_UNITS[unit], frame,
                                   max_offset, line_span, entry.get('quantity'))
    else:
        raise CalibrationError(f'{where(name, file)}: the format {fmt!r} is not read; allowed '
                               'are .csv (with columns), .gpx and .mcap (with topic)')
    body = _choice(name, file, 'body', entry.get('body', body), BODIES)
    quantity = _choice(name, file, 'quantity', entry.get('quantity', series.quantity),
                       QUANTITIES)
    at = _choice(name, file, 'at', entry.get('at', 'position' if series.position is not None
                                             else 'time'), ABSCISSAE)
    sigma = _number(name, file, 'sigma', entry.get('sigma', 1.0), 0.0, low_open=True)
    if not SIGMA_RANGE[0] <= sigma <= SIGMA_RANGE[1]:
        raise CalibrationError(f'{where(name, file)}: sigma = {sigma!r}: allowed is a speed '
                               f'uncertainty from {SIGMA_RANGE[0]:g} to {SIGMA_RANGE[1]:g} m/s')
    release = entry.get('release_time')
    fit_release = release == 'fit'
    if fit_release:
        if at != 'time' or series.time is None:
            raise CalibrationError(f'{where(name, file)}: release_time = fit: allowed only for '
                                   'a ride compared by time (at: time, with times)')
        # The starting guess; the offset from it is fitted.
        release = 0.0 if series.clock == 'release' else float(series.time[0])
    elif release is not None:
        release = _number(name, file, 'release_time', release)
    window = _window(name, file, entry.get('window'))
    ride = prepare(name, file, series, at, release, line_span, window)
    ride.fit_release = fit_release
    ride.release_given = 'release_time' in entry
    ride.window = window
    ride.sigma_given = 'sigma' in entry
    ride.unit = unit
    ride.set = _overrides(name, file, entry.get('set'))
    ride.body, ride.quantity, ride.sigma, ride.fmt = body, quantity, sigma, fmt
    return ride


def _window(ride: str, path: str, value: Any) -> tuple[float, float] | None:
    if value is None:
        return None
    ok = isinstance(value, list) and len(value) == 2 and all(
        not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
        for v in value) and value[0] < value[1]
    if not ok:
        raise CalibrationError(f'{where(ride, path)}: window = {_short(repr(value))}: allowed '
                               "is [FROM, TO], FROM < TO, in the ride's abscissa (s since the "
                               'release for at: time, m from the upper support for at: position)')
    return float(value[0]), float(value[1])


def prepare(name: str, path: str, s: Series, at: str, release_time: float | None,
            line_span: float | None = None, window: tuple[float, float] | None = None) -> Ride:
    """Check a series and cut it to the points a simulation is compared with."""
    notes = list(s.notes)
    n = len(s.speed)
    label = s.row_label

    def fail(i: int, text: str):
        raise CalibrationError(f'{where(name, path, int(s.rows[i]), label)}: {text}')

    for i in range(n):
        v = float(s.speed[i])
        if not math.isfinite(v):
            fail(i, f'speed {_short(repr(v))}: allowed is a finite number')
        if v < 0.0:
            fail(i, f'speed {v!r} m/s: a speed is >= 0 (a signed velocity along the line '
                 'is not a speed)')
    if s.time is not None:
        for i in range(n):
            if not math.isfinite(s.time[i]):
                fail(i, f'time {float(s.time[i])!r}: allowed is a finite number of seconds')
        for i in range(1, n):
            if not s.time[i] > s.time[i - 1]:
                fail(i, f'time {float(s.time[i])!r} s is not after the row before '
                     f'({float(s.time[i - 1])!r} s): the times must increase; sort the file '
                     'by time')
    if s.position is not None:
        for i in range(n):
            if not math.isfinite(s.position[i]):
                fail(i, f'position {float(s.position[i])!r}: allowed is a finite number of metres')
    keep = np.ones(n, bool)
    if at == 'time':
        if s.time is None:
            raise CalibrationError(f'{where(name, path)}: at = time, but the file has no times')
        if release_time is None and s.clock != 'release':
            raise CalibrationError(f'{where(name, path)}: the clock of this file does not start '
                                   'at the release (a GPS track, or a recording not made by '
                                   'slide_sim): compare by position (at: position), or give '
                                   "release_time: (s on the file's clock)")
        t = s.time - (release_time or 0.0)
        before = t < 0.0
        if before.any():
            notes.append(f'{int(before.sum())} point(s) before the release left out')
        keep &= ~before
        late = np.flatnonzero(t > MAX_RIDE_S)
        if late.size:
            fail(int(late[0]), f'time {float(s.time[late[0]])!r} s is '
                 f'{float(t[late[0]]):.6g} s after the release: allowed is at most '
                 f'{MAX_RIDE_S:g} s (no ride lasts longer: times in ms, or another clock? '
                 'give them in seconds, with release_time:)')
        x = t
    else:
        if s.position is None:
            raise CalibrationError(f'{where(name, path)}: at = position, but the file has no '
                                   'positions (CSV: columns: {position: ...}; or a GPS track)')
        x = s.position
        if line_span is not None:
            outside = (x < 0.0) | (x > line_span)
            if outside.all():
                fail(0, f'no position lies on the line (0 to {line_span:g} m); the first is '
                     f'{x[0]:g} m')
            keep &= ~outside
        if line_span is not None:
            near = keep & ((x < SUPPORT_MARGIN) | (x > line_span - SUPPORT_MARGIN))
            if near.any():
                notes.append(f'{int(near.sum())} point(s) within {SUPPORT_MARGIN:g} m of a '
                             'support left out (a position there scatters across the start, '
                             "where the model's speed is still 0)")
            keep &= ~near
        slow = s.speed < MIN_MOVING_SPEED
        if (slow & keep).any():
            notes.append(f'{int((slow & keep).sum())} point(s) slower than '
                         f'{MIN_MOVING_SPEED:g} m/s left out (compared by position, a fix at '
                         'rest wanders)')
        keep &= ~slow
        # Only the first passage: up to the furthest point reached (a GPS goes on recording
        # in the landing zone and on the way back).
        if keep.any():
            idx = np.flatnonzero(keep)
            last = idx[np.argmax(x[idx])]
            after = keep & (np.arange(n) > last)
            if after.any():
                notes.append(f'{int(after.sum())} point(s) after the furthest position '
                             f'({x[last]:.1f} m) left out')
            keep &= np.arange(n) <= last
    if window is not None:
        outside = keep & ((x < window[0]) | (x > window[1]))
        if outside.any():
            notes.append(f'{int(outside.sum())} point(s) outside window [{window[0]:g}, '
                         f'{window[1]:g}] left out')
        keep &= ~outside
    moving = keep & (s.speed >= MIN_MOVING_SPEED)
    if keep.any() and not moving.any():
        raise CalibrationError(f'{where(name, path)}: every speed is below '
                               f'{MIN_MOVING_SPEED:g} m/s (the largest is '
                               f'{float(np.max(s.speed[keep])):.3g} m/s): a stuck or '
                               'unplugged instrument, or the wrong column; a ride down the '
                               'line moves')
    if keep.sum() < MIN_POINTS:
        raise CalibrationError(f'{where(name, path)}: {int(keep.sum())} usable point(s) of '
                               f'{n}; a ride needs at least {MIN_POINTS}'
                               + (f' ({"; ".join(notes)})' if notes else ''))
    order = np.flatnonzero(keep)
    if at == 'position':
        order = order[np.argsort(x[order], kind='stable')]
    return Ride(name=name, path=path, set={}, body='rider', quantity=s.quantity, at=at,
                x=np.asarray(x[order], float), speed=np.asarray(s.speed[order], float),
                rows=np.asarray(s.rows[order]), row_label=label, notes=notes)
