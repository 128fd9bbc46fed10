"""slide_sim calibrate, its inputs: the line's frame, the CSV, GPX and MCAP readers, bad data.

The fits themselves are in test_calibrate_fit.py.  References outside the code: gpxpy's own
geodesy (haversine) for the projection, an XML parse of the GPX that gpxpy wrote, a slide_sim
recording (the node's message path) for the MCAP reader, mcap_ros2's writer for NavSatFix.
"""

import math
import os
import subprocess
import xml.etree.ElementTree as ET

from conftest import REPO, executable
import numpy as np
import pytest

from slide_sim.calibrate import CalibrationError, readers, rides, synthetic
from slide_sim.calibrate.trace import Query, simulate
from slide_sim.core.params_file import load_params_file

LINE = os.path.join(REPO, 'config', 'zipline.yaml')


def line_values():
    return load_params_file(LINE)


def frame():
    return synthetic.frame_of(synthetic.supports_for(line_values()))


def test_the_line_frame_agrees_with_gpxpy_geodesy_and_inverts():
    import gpxpy.geo
    f = frame()
    up = synthetic.UPPER
    assert f.span == pytest.approx(600.0, abs=1e-6)
    rng = np.random.default_rng(0)
    a = rng.uniform(0.0, 600.0, 50)
    off = rng.uniform(-30.0, 30.0, 50)
    z = rng.uniform(-70.0, 0.0, 50)
    lat, lon, ele = f.geodetic(a, off, z)
    back = f.project(lat, lon, ele)
    np.testing.assert_allclose(back[0], a, atol=1e-9)
    np.testing.assert_allclose(back[1], off, atol=1e-9)
    np.testing.assert_allclose(back[2], z, atol=1e-9)
    # gpxpy's haversine on a sphere of the equatorial radius: within its 0.5 % of WGS84.
    for i in range(50):
        d = gpxpy.geo.haversine_distance(up.lat, up.lon, lat[i], lon[i])
        assert d == pytest.approx(math.hypot(a[i], off[i]), rel=5e-3)
    # The side: a point 20 m to the left of the line, looking from the upper support.
    lat, lon, _ = f.geodetic(300.0, 20.0, 0.0)
    assert f.project(lat, lon, 0.0)[1] == pytest.approx(20.0)


def test_a_gpx_written_by_gpxpy_round_trips(tmp_path):
    f = frame()
    t = np.arange(0.0, 30.0) + 0.25
    a = np.linspace(2.0, 400.0, len(t))
    speed = np.linspace(1.5, 20.0, len(t))
    lat, lon, ele = f.geodetic(a, np.zeros_like(a), -a / 10.0)
    path = str(tmp_path / 'ride.gpx')
    synthetic.write_gpx(path, t, lat, lon, ele, speed)
    # What gpxpy wrote is a GPX 1.0 document with <speed> per fix, read here without gpxpy.
    root = ET.parse(path).getroot()
    assert root.tag == '{http://www.topografix.com/GPX/1/0}gpx' and root.get('version') == '1.0'
    pts = root.findall('.//{http://www.topografix.com/GPX/1/0}trkpt')
    assert len(pts) == len(t)
    assert [float(p.find('{http://www.topografix.com/GPX/1/0}speed').text) for p in pts] \
        == pytest.approx(np.round(speed, 2).tolist())
    s = readers.read_gpx('r', path, f, 15.0, 600.0)
    np.testing.assert_allclose(s.time, t - t[0], atol=1e-6)
    np.testing.assert_allclose(s.position, a, atol=1e-6)
    np.testing.assert_allclose(s.speed, np.round(speed, 2))
    assert s.quantity == 'ground_speed' and s.clock == 'unknown' and s.notes == []


def test_gpx_11_extension_speeds_and_a_track_without_speeds(tmp_path):
    f = frame()
    t = np.arange(0.0, 20.0)
    a = 5.0 + 12.0 * t
    lat, lon, ele = f.geodetic(a, np.zeros_like(a), -a / 10.0)
    pts = ''.join(
        f'<trkpt lat="{float(la)!r}" lon="{float(lo)!r}"><ele>{el:.1f}</ele>'
        f'<time>2026-05-01T09:00:{int(ti):02d}Z</time><extensions><gpxtpx:TrackPointExtension>'
        f'<gpxtpx:speed>12.0</gpxtpx:speed></gpxtpx:TrackPointExtension></extensions></trkpt>'
        for la, lo, el, ti in zip(lat, lon, ele, t, strict=True))
    doc = ('<?xml version="1.0"?><gpx version="1.1" creator="test" '
           'xmlns="http://www.topografix.com/GPX/1/1" '
           'xmlns:gpxtpx="http://www.garmin.com/xmlschemas/TrackPointExtension/v2">'
           f'<trk><trkseg>{pts}</trkseg></trk></gpx>')
    path = tmp_path / 'garmin.gpx'
    path.write_text(doc)
    s = readers.read_gpx('r', str(path), f, 15.0, 600.0)
    assert np.all(s.speed == 12.0)
    path.write_text(doc.replace('<gpxtpx:speed>12.0</gpxtpx:speed>', ''))
    s = readers.read_gpx('r', str(path), f, 15.0, 600.0)
    np.testing.assert_allclose(s.speed, 12.0, atol=1e-6)  # from the positions
    assert any('no speeds' in n for n in s.notes)


def write_rides(tmp_path, entries, supports=None):
    import yaml
    doc = {'rides': entries}
    if supports is not None:
        doc['supports'] = supports
    path = tmp_path / 'rides.yaml'
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def csv_ride(tmp_path, text, name='r1.csv'):
    (tmp_path / name).write_text(text)
    return {'file': name, 'columns': {'time': 't', 'speed': 'v'}, 'set': {'body.mass': 80.0}}


GOOD_CSV = 't,v\n' + ''.join(f'{t:.1f},{1.5 * t:.2f}\n' for t in np.arange(1.0, 8.0, 0.5))


def test_csv_with_columns_beside_it_and_units(tmp_path):
    (tmp_path / 'r1.csv').write_text('# radar\n' + GOOD_CSV.replace('t,v', 'time_s,kmh'))
    (tmp_path / 'r1.yaml').write_text('columns: {time: time_s, speed: kmh}\nspeed_unit: km/h\n')
    [r] = rides.load(write_rides(tmp_path, [{'file': 'r1.csv'}]), 600.0)
    assert r.at == 'time' and r.body == 'rider' and r.quantity == 'speed'
    np.testing.assert_allclose(r.speed, 1.5 * np.arange(1.0, 8.0, 0.5) / 3.6)
    assert r.rows[0] == 3  # file line: comment, header, first row


@pytest.mark.parametrize('text, message', [
    (GOOD_CSV.replace('2.0,3.00\n', '') + '2.0,3.00\n', 'line 15): time 2.0 s is not after'),
    (GOOD_CSV.replace('3.0,4.50', '3.0,fast'), "line 6): column 'v' = 'fast' is not a number"),
    ('t,v\n1,2\n2,3\n3,4\n', '3 usable point(s) of 3; a ride needs at least 5'),
    (GOOD_CSV.replace('t,v', 't,speed'), "no column 'v' (for speed); the header has 't', "),
    (GOOD_CSV.replace('3.0,4.50', '3.0,-4.50'), 'line 6): speed -4.5 m/s: a speed is >= 0'),
])
def test_bad_csv_is_named_by_ride_and_line(tmp_path, text, message):
    path = write_rides(tmp_path, [csv_ride(tmp_path, text)])
    with pytest.raises(CalibrationError) as err:
        rides.load(path, 600.0)
    assert "ride 'r1' (r1.csv" in str(err.value)
    assert message in str(err.value)


def test_a_gps_track_that_never_lies_on_the_line_is_refused(tmp_path):
    f = frame()
    t = np.arange(0.0, 20.0)
    a = np.linspace(10.0, 400.0, 20)
    lat, lon, ele = f.geodetic(a, np.full(20, 250.0), np.zeros(20))  # 250 m beside it
    synthetic.write_gpx(str(tmp_path / 'g.gpx'), t, lat, lon, ele, np.full(20, 10.0))
    supports = synthetic.supports_for(line_values())
    path = write_rides(tmp_path, [{'file': 'g.gpx'}], supports)
    with pytest.raises(CalibrationError, match=r"ride 'g' \(g.gpx\): the GPS track never lies "
                       r'on the line: of 20 fixes none is within 15 m .*closest 250 m, at '
                       r'point \d+\)'):
        rides.load(path, 600.0)
    # Off-line fixes among good ones are left out, and said.
    off = np.where(np.arange(20) < 15, 0.0, 250.0)
    lat, lon, ele = f.geodetic(a, off, np.zeros(20))
    synthetic.write_gpx(str(tmp_path / 'g.gpx'), t, lat, lon, ele, np.full(20, 10.0))
    [r] = rides.load(path, 600.0)
    assert r.n == 15 and any('5 fix(es) more than 15 m beside' in n for n in r.notes)
    # Without the supports' coordinates a GPS ride cannot be placed.
    with pytest.raises(CalibrationError, match='needs the supports'):
        rides.load(write_rides(tmp_path, [{'file': 'g.gpx'}]), 600.0)


def test_mcap_twist_of_a_slide_sim_recording_is_the_simulated_rider_speed(tmp_path):
    run = str(tmp_path / 'run.mcap')
    out = subprocess.run([executable('slide_sim'), 'simulate', LINE, '--duration', '12',
                          '--out', run], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    s = readers.read_mcap('r', run, 'payload/twist', 1.0, None, 15.0, None)
    assert s.clock == 'release' and s.position is None
    assert s.time[0] == pytest.approx(0.0) and s.time[-1] == pytest.approx(12.0)
    # The recorded body twist (packed by the node's CDR) against this layer's own simulation.
    trace = simulate(Query('r', line_values(), 'rider', 'speed', 'time', s.time, 100.0))
    np.testing.assert_allclose(s.speed, trace.at_times(s.time), atol=1e-9)
    # The same ride by name in a RIDES file, and a topic that is not there.
    [r] = rides.load(write_rides(tmp_path, [{'file': 'run.mcap', 'topic': 'payload/twist'}]),
                     600.0)
    assert r.at == 'time' and r.n == len(s.time)
    with pytest.raises(CalibrationError, match="no message on topic 'gps/fix'; the file has"):
        rides.load(write_rides(tmp_path, [{'file': 'run.mcap', 'topic': 'gps/fix'}]), 600.0)
    with pytest.raises(CalibrationError, match="topic 'trolley/pose' has the type "
                       'geometry_msgs/msg/PoseStamped; allowed are sensor_msgs/msg/NavSatFix'):
        rides.load(write_rides(tmp_path, [{'file': 'run.mcap', 'topic': 'trolley/pose'}]),
                   600.0)
    # A foreign recording's clock does not start at the release: by time it needs the offset.
    with pytest.raises(CalibrationError, match='release_time'):
        rides.prepare('r', run, rides.Series(s.time, None, s.speed, np.arange(len(s.time)),
                                              clock='unknown'), 'time', None)


def test_mcap_navsatfix_and_float64_topics_written_by_mcap_ros2(tmp_path):
    from mcap_ros2.writer import Writer

    from slide_sim.recording.message_definitions import full_definition
    f = frame()
    t = np.arange(0.0, 25.0) * 0.5
    a = 3.0 + 0.8 * t ** 2
    lat, lon, alt = f.geodetic(a, np.full_like(a, 4.0), -a / 10.0)
    path = str(tmp_path / 'gps.mcap')
    epoch = 1_700_000_000_000_000_000
    with open(path, 'wb') as stream:
        w = Writer(stream)
        fix = w.register_msgdef('sensor_msgs/msg/NavSatFix',
                                full_definition('sensor_msgs/msg/NavSatFix'))
        f64 = w.register_msgdef('std_msgs/msg/Float64', full_definition('std_msgs/msg/Float64'))
        for k, ti in enumerate(t):
            ns = epoch + int(round(ti * 1e9))
            stamp = {'sec': ns // 1_000_000_000, 'nanosec': ns % 1_000_000_000}
            w.write_message('/gps/fix', fix, {
                'header': {'stamp': stamp, 'frame_id': 'gps'},
                'status': {'status': -1 if k == 3 else 0, 'service': 1},
                'latitude': float(lat[k]), 'longitude': float(lon[k]), 'altitude': float(alt[k]),
                'position_covariance': [0.0] * 9, 'position_covariance_type': 0}, ns, ns)
            w.write_message('/radar/speed', f64, {'data': 3.6 * 1.6 * ti}, ns, ns)
        w.finish()
    s = readers.read_mcap('r', path, '/gps/fix', 1.0, lambda: f, 15.0, 600.0)
    keep = np.arange(len(t)) != 3  # the fix without a fix is left out, and said
    np.testing.assert_allclose(s.position, a[keep], atol=1e-6)
    assert s.quantity == 'ground_speed' and s.clock == 'unknown'
    assert any('without a fix' in n for n in s.notes)
    inner = slice(2, -2)  # central differences of a(t) = 3 + 0.8 t^2 are exact: v = 1.6 t
    np.testing.assert_allclose(s.speed[inner], (1.6 * t[keep])[inner], atol=1e-6)
    s = readers.read_mcap('r', path, '/radar/speed', 1.0 / 3.6, None, 15.0, None)
    np.testing.assert_allclose(s.speed, 1.6 * t)
    np.testing.assert_allclose(s.time - epoch * 1e-9, t, atol=1e-6)
    release = {'file': 'gps.mcap', 'topic': '/radar/speed', 'speed_unit': 'km/h',
               'release_time': epoch * 1e-9}
    [r] = rides.load(write_rides(tmp_path, [release]), 600.0)
    np.testing.assert_allclose(r.x, t, atol=1e-6)


def test_the_cli_refuses_bad_input_with_exit_2_and_no_traceback(tmp_path):
    too_fast = 't,v\n' + ''.join(f'{t:.1f},{30.0 * t:.2f}\n' for t in np.arange(1.0, 8.0, 0.5))
    unsorted = GOOD_CSV.replace('2.0,3.00\n', '') + '2.0,3.00\n'
    for what, text, message in [('unsorted', unsorted, 'line 15): time 2.0 s is not after'),
                                ('too fast', too_fast, '(r1.csv, line 2): speed 30.00 m/s '
                                 '(108.0 km/h) is above what the line allows')]:
        folder = tmp_path / what.replace(' ', '_')
        folder.mkdir()
        path = write_rides(folder, [csv_ride(folder, text)])
        out = subprocess.run([executable('slide_sim'), 'calibrate', LINE, path, '--fit',
                              'resistance.rolling', '--out', str(tmp_path / 'out')],
                             capture_output=True, text=True, timeout=300)
        assert out.returncode == 2, (what, out.stderr)
        assert message in out.stderr and 'Traceback' not in out.stderr, (what, out.stderr)
    good = write_rides(tmp_path, [csv_ride(tmp_path, GOOD_CSV)])
    sets_it = "--fit 'body.mass': ride 'r1' (r1.csv) sets it"
    for args, message in [(['--fit', 'body.mass'], sets_it),
                          (['--fit', 'sim.rate'], "--fit 'sim.rate': allowed is a physics"),
                          (['--fit', 'resistance.rolling', '--bound',
                            'resistance.rolling=0.2:0.1'], 'allowed is low < high'),
                          (['--fit', 'resistance.rolling', '--workers', '100000'],
                           '--workers 100000: allowed is an integer from 1 to')]:
        out = subprocess.run([executable('slide_sim'), 'calibrate', LINE, good, *args,
                              '--out', str(tmp_path / 'out')],
                             capture_output=True, text=True, timeout=300)
        assert out.returncode == 2 and message in out.stderr, out.stderr
        assert 'Traceback' not in out.stderr
    assert not (tmp_path / 'out').exists()  # nothing written for bad input
