r"""Synthetic speed tests: rides simulated with known parameters, measured as instruments do.

For the checks (``test/test_calibrate*.py``), the bench and the README's worked example.
A ride is simulated with the true parameters, then sampled

* as a **radar gun** on the line: the rider's speed along the path against the time since
  the release, at ``radar_hz`` while the rider is between ``radar_range`` (m), with
  Gaussian noise ``radar_sigma`` (m/s); written as CSV (km/h) with its column YAML;
* as a **1 Hz GPS** on the rider: the rider's centre of mass position (horizontal noise
  ``gps_sigma`` m, vertical twice that) and speed over ground (Doppler, noise
  ``gps_speed_sigma`` m/s) at 1 Hz with a random phase, from a few seconds before the
  release; written as GPX 1.0 (which has ``<speed>``) with gpxpy.

Every draw comes from one seeded ``numpy.random.Generator``, so a set repeats exactly::

    python -m slide_sim.calibrate.synthetic config/zipline.yaml --out DIR --riders 6 \
        --set resistance.rolling=0.004 --set resistance.drag_area=0.62
"""

import argparse
import datetime
import math
import os
import sys

import numpy as np
import yaml

from slide_sim.calibrate.line_frame import LineFrame, Support, radii
from slide_sim.calibrate.trace import Query, simulate
from slide_sim.core.params_file import load_params_file

# An example installation's upper support (somewhere in the Alps), for the GPS rides.
UPPER = Support(46.30, 13.85, 1100.0)
BEARING_DEG = 120.0          # compass bearing of the line, upper to lower support
RELEASE = datetime.datetime(2026, 5, 1, 9, 0, 0, tzinfo=datetime.timezone.utc)


def supports_for(values: dict, bearing_deg: float = BEARING_DEG) -> dict:
    """Geodetic coordinates of both supports of a line with ``values`` (the RIDES key)."""
    span = values.get('cable.span', 600.0)
    drop = values.get('cable.height_difference', 60.0)
    b = math.radians(bearing_deg)
    m, n = radii(UPPER.lat)
    north, east = span * math.cos(b), span * math.sin(b)
    lat = UPPER.lat + math.degrees(north / m)
    lon = UPPER.lon + math.degrees(east / (n * math.cos(math.radians(UPPER.lat))))
    return {'upper': {'lat': UPPER.lat, 'lon': UPPER.lon, 'ele': UPPER.ele},
            'lower': {'lat': lat, 'lon': lon, 'ele': UPPER.ele - drop}}


def frame_of(supports: dict) -> LineFrame:
    return LineFrame(Support(**supports['upper']), Support(**supports['lower']))


def ride_until(values: dict, end_position: float, rate: float = 100.0):
    """Return the true ride to ``end_position``: time, position, path and ground speed."""
    x = np.array([end_position])
    path = simulate(Query('truth', values, 'rider', 'speed', 'position', x, rate))
    ground = simulate(Query('truth', values, 'rider', 'ground_speed', 'position', x, rate))
    return path.t, path.position, path.speed, ground.speed


def radar_gun(values: dict, rng: np.random.Generator, end_position: float,
              radar_hz: float = 10.0, radar_range=(20.0, None), radar_sigma: float = 0.2):
    """Return times since the release (s) and measured rider speeds (m/s)."""
    t, pos, speed, _ = ride_until(values, end_position)
    lo, hi = radar_range
    hi = end_position if hi is None else hi
    start = t[np.argmax(pos >= lo)]
    stop = t[np.flatnonzero(pos <= hi)[-1]]
    ts = np.arange(math.ceil(start * radar_hz), math.floor(stop * radar_hz) + 1) / radar_hz
    v = np.interp(ts, t, speed) + rng.normal(0.0, radar_sigma, len(ts))
    return ts, np.abs(v)


def gps(values: dict, rng: np.random.Generator, frame: LineFrame, end_position: float,
        gps_sigma: float = 2.0, gps_speed_sigma: float = 0.15, before_s: float = 5.0):
    """Fix times (s from the release), lat, lon, ele, speed over ground of a 1 Hz GPS."""
    t, pos, _, ground = ride_until(values, end_position)
    phase = rng.uniform(0.0, 1.0)
    ts = np.arange(-math.floor(before_s), math.floor(t[-1] - phase) + 1) + phase
    a = np.interp(ts, t, pos, left=pos[0])
    speed = np.interp(ts, t, ground, left=0.0)
    # The height of the rider: from the simulated path below the upper support is not needed
    # for the projection (horizontal); a plausible elevation along the chord is written.
    drop = values.get('cable.height_difference', 60.0)
    span = values.get('cable.span', 600.0)
    z = -drop * a / span - 15.0
    n = len(ts)
    lat, lon, ele = frame.geodetic(a + rng.normal(0.0, gps_sigma, n),
                                   rng.normal(0.0, gps_sigma, n),
                                   z + rng.normal(0.0, 2.0 * gps_sigma, n))
    return ts, lat, lon, ele, np.abs(speed + rng.normal(0.0, gps_speed_sigma, n))


def write_csv(path: str, t, v_ms, unit: str = 'km/h') -> None:
    factor = 3.6 if unit == 'km/h' else 1.0
    with open(path, 'w', encoding='utf-8') as out:
        out.write('# radar gun, speed of the rider; t: s since the release\n')
        out.write('t,v\n')
        for ti, vi in zip(t, v_ms, strict=True):
            out.write(f'{ti:.2f},{vi * factor:.2f}\n')
    with open(os.path.splitext(path)[0] + '.yaml', 'w', encoding='utf-8') as out:
        yaml.safe_dump({'columns': {'time': 't', 'speed': 'v'}, 'speed_unit': unit}, out)


def write_gpx(path: str, t, lat, lon, ele, speed, start=RELEASE) -> None:
    """Write a GPX 1.0 track (it has ``<speed>``) with gpxpy."""
    import gpxpy.gpx
    gpx = gpxpy.gpx.GPX()
    track = gpxpy.gpx.GPXTrack(name=os.path.basename(path))
    gpx.tracks.append(track)
    seg = gpxpy.gpx.GPXTrackSegment()
    track.segments.append(seg)
    for ti, la, lo, el, sp in zip(t, lat, lon, ele, speed, strict=True):
        seg.points.append(gpxpy.gpx.GPXTrackPoint(
            float(la), float(lo), elevation=round(float(el), 1),
            time=start + datetime.timedelta(seconds=float(ti)), speed=round(float(sp), 2)))
    with open(path, 'w', encoding='utf-8') as out:
        out.write(gpx.to_xml(version='1.0'))


def riders(count: int, rng: np.random.Generator) -> list[dict]:
    """Riders of different mass (45-125 kg), in different winds and temperatures."""
    masses = np.linspace(45.0, 125.0, count) if count > 1 else np.array([80.0])
    out = []
    for m in masses:
        out.append({'body.mass': round(float(m), 1),
                    'resistance.wind_speed': round(float(rng.uniform(-3.0, 3.0)), 1),
                    'cable.temperature': round(float(rng.uniform(5.0, 30.0)), 1)})
    return out


class _NoAliases(yaml.SafeDumper):
    def ignore_aliases(self, data):
        return True


def speed_tests(line: str, out: str, count: int = 6, truth: dict | None = None,
                seed: int = 1, end_position: float = 480.0, kinds=('radar', 'gps'),
                sets: list[dict] | None = None, radar_range=(20.0, None)) -> str:
    """Write ``count`` measured rides of ``line`` (true values ``truth``) and RIDES.yaml.

    ``sets`` gives each ride's known values instead of :func:`riders`; ``kinds`` cycles over
    the rides; ``radar_range`` is the stretch (m) over which the radar gun sees the rider.
    """
    rng = np.random.default_rng(seed)
    base = load_params_file(line)
    values = {**base, **(truth or {})}
    supports = supports_for(values)
    frame = frame_of(supports)
    os.makedirs(out, exist_ok=True)
    entries = []
    for k, known in enumerate(sets or riders(count, rng)):
        kind = kinds[k % len(kinds)]
        ride = {**values, **known}
        name = f'ride{k + 1:02d}_{kind}'
        if kind == 'radar':
            t, v = radar_gun(ride, rng, end_position, radar_range=radar_range)
            write_csv(os.path.join(out, name + '.csv'), t, v)
            entries.append({'file': name + '.csv', 'set': known})
        else:
            t, lat, lon, ele, v = gps(ride, rng, frame, end_position)
            write_gpx(os.path.join(out, name + '.gpx'), t, lat, lon, ele, v)
            entries.append({'file': name + '.gpx', 'set': known})
    path = os.path.join(out, 'rides.yaml')
    with open(path, 'w', encoding='utf-8') as stream:
        stream.write(f'# Synthetic speed tests of {os.path.basename(line)} (seed {seed}); the '
                     f'true values: {truth or {}}\n')
        # Written out in full: the RIDES reader, like ROS 2, refuses anchors and aliases.
        yaml.dump({'supports': supports, 'rides': entries}, stream, Dumper=_NoAliases,
                  sort_keys=False)
    return path


def main(argv=None) -> int:
    from slide_sim.core import scenarios
    from slide_sim.core.params_file import parse_assignment
    parser = argparse.ArgumentParser(prog='python -m slide_sim.calibrate.synthetic',
                                     description=__doc__.splitlines()[0])
    parser.add_argument('line', help='a params file or a shipped scenario name')
    parser.add_argument('--out', required=True, help='folder for the rides and rides.yaml')
    parser.add_argument('--riders', type=int, default=6)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--end', type=float, default=480.0,
                        help="last measured position, m (before the line's brake)")
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                        help='a true value that differs from the line file (repeatable)')
    args = parser.parse_args(argv)
    truth = dict(parse_assignment(a) for a in args.set)
    path = speed_tests(scenarios.resolve(args.line), args.out, args.riders, truth, args.seed,
                       args.end)
    print(path)
    return 0


if __name__ == '__main__':
    sys.exit(main())
