"""zipline_replay and slide_sim report on real recordings."""

import json
import os
import subprocess
import sys

from conftest import REPO
from geometry_msgs.msg import PoseStamped
from mcap.writer import Writer
import pytest
from rosgraph_msgs.msg import Clock
from rosutil import BIN, call_answered, executor_for, ros_context, spin_until, start
from std_msgs.msg import Float64
from std_srvs.srv import SetBool
from test_node import client_node, collect

from slide_sim import analysis
from slide_sim.recording import bag

CONFIG = os.path.join(REPO, 'config', 'zipline.yaml')


def headless(tmp_path, name, *args):
    path = tmp_path / f'{name}.mcap'
    out = subprocess.run([os.path.join(BIN, 'slide_sim'), 'simulate', *args, '--out', str(path),
                          '--json'], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return path, json.loads(out.stdout.strip().splitlines()[-1])


def recorded(path, topic):
    run = bag.RunFile(str(path))
    return [(ns, decode()) for _, ns, _, decode in bag.messages(run, {topic})]


def test_replay_at_rate_4_delivers_the_recorded_messages_in_order(tmp_path):
    path, _ = headless(tmp_path, 'run', CONFIG, '--duration', '2')
    with ros_context() as ctx:
        node = client_node(ctx)
        poses = collect(node, PoseStamped, '/trolley/pose')
        tensions = collect(node, Float64, '/cable/tension')
        clocks = collect(node, Clock, '/clock')
        pause = node.create_client(SetBool, '/zipline_replay/pause')
        ex = executor_for(ctx, node)
        proc = start('zipline_replay', str(path), '--rate', '4', '--start-paused')
        try:
            assert pause.wait_for_service(timeout_sec=20)
            spin_until(ex, lambda: node.count_publishers('/trolley/pose') > 0
                       and node.count_publishers('/clock') > 0, timeout=20)
            # Answered while it stays paused: the replay has discovered our subscriptions
            # (seeing its publishers does not say so; test_recording_names).
            call_answered(ex, pause, SetBool.Request(data=True), process=proc)
            call_answered(ex, pause, SetBool.Request(data=False), process=proc)
            spin_until(ex, lambda: len(poses) == 201 and len(tensions) == 201, timeout=30)
            assert proc.wait(timeout=30) == 0
        finally:
            if proc.poll() is None:
                proc.kill()
        for _ in range(20):
            ex.spin_once(timeout_sec=0.01)
    want = recorded(path, 'trolley/pose')
    got = [(p.header.stamp.sec * 10**9 + p.header.stamp.nanosec, p.pose.position.x,
            p.pose.position.z, p.pose.orientation.y) for p in poses]
    assert got == [(ns, m.pose.position.x, m.pose.position.z, m.pose.orientation.y)
                   for ns, m in want]
    assert [t.data for t in tensions] == [m.data for _, m in recorded(path, 'cable/tension')]
    stamps = [c.clock.sec * 10**9 + c.clock.nanosec for c in clocks]
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps) == 201
    assert stamps[0] == want[0][0] and stamps[-1] == want[-1][0]


def test_replay_plays_a_truncated_recording_with_a_warning(tmp_path):
    path, _ = headless(tmp_path, 'whole', CONFIG, '--duration', '3',
                       '--set', 'record.flush_interval=0.5')
    cut = tmp_path / 'cut.mcap'
    data = path.read_bytes()
    cut.write_bytes(data[: len(data) * 2 // 3])
    proc = start('zipline_replay', str(cut), '--rate', '50')
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert 'incomplete' in out + err and 'Traceback' not in out + err
    assert 'played' in out + err


def test_replay_and_report_refuse_a_non_mcap_and_a_foreign_mcap(tmp_path):
    text = tmp_path / 'notes.mcap'
    text.write_text('this is not a recording\n' * 10)
    foreign = tmp_path / 'foreign.mcap'
    with open(foreign, 'wb') as stream:
        writer = Writer(stream)
        writer.start('x', 'test')
        schema = writer.register_schema('Thing', 'jsonschema', b'{}')
        channel = writer.register_channel('/thing', 'json', schema)
        writer.add_message(channel, 1, b'{}', 1)
        writer.finish()
    for path, fragment in ((text, 'not an MCAP file'), (foreign, 'no slide_sim topics')):
        proc = start('zipline_replay', str(path))
        out, err = proc.communicate(timeout=60)
        assert proc.returncode == 2 and fragment in out + err
        assert 'Traceback' not in out + err
        rep = subprocess.run([os.path.join(BIN, 'slide_sim'), 'report', str(path)],
                             capture_output=True, text=True, timeout=60)
        assert rep.returncode == 2 and 'Traceback' not in rep.stderr
        assert ('not an MCAP file' in rep.stderr or 'no slide_sim state' in rep.stderr)


@pytest.fixture(scope='module')
def paper_files(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('paper')
    return {name: headless(tmp, name, name) for name in ('paper_long_pendulum',
                                                          'paper_short_pendulum')}


def test_report_numbers_equal_the_headless_run(paper_files):
    for path, truth in paper_files.values():
        run = analysis.load(str(path), breaking_load=90_000.0)
        s = run.summary
        assert run.complete and s['samples'] == 6001
        # Sampling at 100 Hz against the core's extremes over its internal steps:
        assert s['arrival_time_s'] == pytest.approx(truth['arrival_time_s'], abs=1e-3)
        assert s['arrival_speed_kmh'] == pytest.approx(truth['arrival_speed_kmh'], abs=0.5)
        for key in ('max_speed_kmh', 'rider_max_speed_kmh', 'trolley_max_speed_kmh'):
            assert s[key] == pytest.approx(truth[key], abs=0.05), key
        for key in ('rider_arrival_speed_kmh', 'trolley_arrival_speed_kmh'):
            assert s[key] == pytest.approx(truth[key], abs=0.5), key
        # Both runs pass the lower support (the paper's unbounded line), and both readers say
        # so, at the arrival.
        assert s['passed_support']['support'] == truth['passed_support']['support'] == 'lower'
        assert s['passed_support']['time_s'] == pytest.approx(truth['arrival_time_s'], abs=1e-3)
        assert s['max_tension_n'] == pytest.approx(truth['max_tension_n'], rel=0.02)
        assert s['max_sag_m'] == pytest.approx(truth['max_sag_m'], abs=1e-3)
        assert s['theta_min_rad'] == pytest.approx(truth['theta_min_rad'], abs=1e-3)
        assert s['theta_max_rad'] == pytest.approx(truth['theta_max_rad'], abs=1e-3)
        assert s['cable_safety_factor'] == pytest.approx(90_000.0 / s['max_tension_n'])
        # Without --breaking-load the recorded cable.breaking_load counts (it once gave "-").
        plain = analysis.load(str(path)).summary
        assert plain['cable_breaking_load_n'] == truth['cable_breaking_load_n']
        assert plain['cable_safety_factor'] == pytest.approx(
            truth['cable_breaking_load_n'] / s['max_tension_n'])
        # The energy of the recorded states, with no resistance, is conserved.
        assert s['dissipated_work_j'] == 0.0 and s['energy_balance_rel'] < 1e-6


def test_report_energy_balance_with_resistance_and_braking(tmp_path):
    path, truth = headless(tmp_path, 'braked', CONFIG, '--duration', '30',
                           '--set', 'resistance.viscous=5.0')
    run = analysis.load(str(path))
    s = run.summary
    assert s['dissipated_work_j'] == pytest.approx(truth['dissipated_work_j'], rel=5e-3)
    assert s['energy_balance_rel'] < 5e-3


def test_report_cli_json_csv_and_the_plot(paper_files, tmp_path):
    files = [str(p) for p, _ in paper_files.values()]
    out = subprocess.run([os.path.join(BIN, 'slide_sim'), 'report', *files, '--json', '--csv',
                          str(tmp_path / 'csv'), '--plot', str(tmp_path / 'fig.png')],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    rows = [json.loads(line) for line in out.stdout.strip().splitlines()]
    assert len(rows) == 2 and rows[0]['file'] == files[0]
    png = (tmp_path / 'fig.png').read_bytes()
    assert png[:8] == b'\x89PNG\r\n\x1a\n' and len(png) > 50_000
    csv = (tmp_path / 'csv' / 'paper_long_pendulum_trolley_pose.csv').read_text().splitlines()
    assert csv[0].startswith('t,x,y,z') and len(csv) == 6002
    table = subprocess.run([os.path.join(BIN, 'slide_sim'), 'report', *files],
                           capture_output=True, text=True, timeout=300)
    assert 'arrival speed (trolley + rider) [km/h]' in table.stdout
    assert 'paper_short_pendulum' in table.stdout
    # The axes matplotlib made: the paper's panels, labelled with units.
    from slide_sim.analysis.plots import plot_runs
    axes = plot_runs([analysis.load(f) for f in files], str(tmp_path / 'again.png'))
    titles = [ax.get_title() for ax in axes]
    assert any('Fig. 5' in t for t in titles) and any('Fig. 9' in t for t in titles)
    assert any('Figs. 6 and 8' in t for t in titles)
    assert all('[' in ax.get_ylabel() for ax in axes)
    assert all(len(ax.get_lines()) >= 2 for ax in axes)


def test_analysis_needs_no_rclpy(paper_files):
    path = str(next(iter(paper_files.values()))[0])
    code = ('import sys; sys.modules["rclpy"] = None\n'
            'from slide_sim import analysis\n'
            f'print(analysis.load({path!r}).summary["max_speed_kmh"])')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert float(out.stdout) > 100.0
