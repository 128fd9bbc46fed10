"""``slide_sim simulate``: run a scenario headless, as fast as possible, and print its summary.

It drives the core's run loop (:class:`slide_sim.core.run.Run`) without a node or DDS; with
``--out`` or ``--from-recording`` it also needs the ROS message packages (the files hold ROS
messages), not a running ROS graph.
"""

import math
import os
import sys
import time

from slide_sim import summary_text
from slide_sim.cli.common import json_line, output_folder, refuse_same_file
from slide_sim.control import declared
from slide_sim.core import scenarios
from slide_sim.core.loads import passed_support_warning
from slide_sim.core.params import ParameterError
from slide_sim.core.params_file import params_from_sources
from slide_sim.core.run import Run
from slide_sim.core.units import EXIT_FAILED

_DURATION = ('a finite time > 0 s (sim.duration = 0 means "until shutdown", which only the '
             'node supports)')


def add_parser(sub) -> None:
    sim = sub.add_parser('simulate', help='run a scenario headless, as fast as possible')
    sim.add_argument('config', nargs='?',
                     help='a ROS 2 params file, or a shipped scenario name')
    sim.add_argument('--set', action='append', metavar='NAME=VALUE',
                     help='override a parameter, e.g. --set body.mass=80 (repeatable)')
    sim.add_argument('--duration', type=float, help='simulated seconds (default: sim.duration)')
    sim.add_argument('--stop-on-arrival', action='store_true',
                     help='end the run when the trolley reaches the lower support')
    sim.add_argument('--json', action='store_true',
                     help='print the summary as one JSON object on the last line')
    sim.add_argument('--out', metavar='RUN.mcap',
                     help='record every step to this MCAP file, as the node records')
    sim.add_argument('--clearance', metavar='DIR',
                     help="write the rider's clearance envelope (min/max y and z of the "
                          'centre of mass along the line) to DIR/clearance.csv and '
                          'DIR/clearance.png')
    sim.add_argument('--controller', metavar='NAME',
                     help="the brake controller run in-process each step: 'example', "
                          "'module:callable' or 'none' (default: the line's "
                          'control.controller)')
    sim.add_argument('--from-recording', metavar='RUN.mcap',
                     help='re-run a recorded run from its file: its parameters, commands and '
                          'parameter changes; reports whether every state matches')
    sim.set_defaults(handler=run)


def _reproduce(args):
    """Re-run a recording; return (run, the figures of the reproduction, its result)."""
    from slide_sim.recording.headless import reproduce
    if (args.config or args.set or args.duration is not None or args.stop_on_arrival
            or args.controller is not None):
        raise ParameterError('--from-recording', args.from_recording,
                             'alone (with --out and --json): the recording holds the '
                             'parameters, the duration and the commands')
    refuse_same_file(args.out, [args.from_recording])
    result = reproduce(args.from_recording, args.out)
    extra = {'reproduced_steps': result.steps, 'recorded_states': result.recorded,
             'compared_states': result.compared, 'identical_states': result.identical,
             'matches_recording': result.matches, 'mismatch': result.mismatch()}
    for note in [result.problem, *result.notes]:
        if note:
            print(f'slide_sim: warning: {args.from_recording}: {note}', file=sys.stderr)
    for why in extra['mismatch']:
        print(f'slide_sim: warning: does not match the recording: {why}', file=sys.stderr)
    return result.run, extra, result


def _params(args, path):
    """Return the scenario's parameters with the flags applied (assignments like --set)."""
    if args.duration is not None and not (args.duration > 0.0 and math.isfinite(args.duration)):
        raise ParameterError('--duration', args.duration, _DURATION)
    # As assignments, the joint checks see the final values (--duration 1 at sim.rate 0.001
    # is 0 steps, refused as such).
    sets = list(args.set or [])
    if args.duration is not None:
        sets.append(f'sim.duration={args.duration!r}')
    if args.stop_on_arrival:
        sets.append('sim.stop_on_arrival=true')
    params = params_from_sources([path], sets)
    if not params['sim.duration'] > 0.0:
        raise ParameterError('--duration', params['sim.duration'], _DURATION)
    return params


def _ride(args):
    """Run the scenario; return (run, its config path, extra figures, the recording result)."""
    if args.from_recording:
        run, extra, result = _reproduce(args)
        return run, args.from_recording, extra, result
    if not args.config:
        raise ParameterError('CONFIG', None, 'a params file or a shipped scenario name '
                             '(or --from-recording RUN.mcap)')
    path = scenarios.resolve(args.config)
    refuse_same_file(args.out, [path])
    params = _params(args, path)
    commands: list = []
    brake, name = declared.brake_for(params, args.controller, record=commands)
    extra = {'controller': name}
    if args.out:
        # A controller's commands are taken from the in-process run and replayed into the
        # recording at their stamps, as the node records a commanded ride.
        from slide_sim.core.run import Event
        from slide_sim.core.units import stamp_ns
        from slide_sim.recording.headless import record_run
        if brake is not None:
            Run(params, controller=brake).run_to_end()
        events = [Event(stamp_ns(t), 'command', c) for t, c in commands]
        result = record_run(params, args.out, events=events)
        return result.run, path, extra, result
    return Run(params, controller=brake).run_to_end(), path, extra, None


def _write_clearance(args, run, path, summary) -> bool:
    from slide_sim.analysis import clearance
    title = (f"The rider's clearance envelope: {os.path.basename(path)}, "
             f"m = {run.params['body.mass']:g} kg, wind {run.params['wind.speed']:g} m/s "
             f"toward {run.params['wind.direction']:g} deg")
    try:
        written = clearance.write(run.sim.clearance_envelope(), run.params, summary,
                                  args.clearance, title)
    except (OSError, RuntimeError) as exc:
        print(f'slide_sim: error: --clearance {args.clearance}: {exc}', file=sys.stderr)
        return False
    summary['clearance_files'] = written
    print('clearance envelope written to ' + ', '.join(written), file=sys.stderr)
    return True


def _controller_line(summary) -> str | None:
    """Say which controller braked the run, and when a line built for one ran without."""
    name, own = summary.get('controller'), summary.get('line_controller')
    if name is None:
        return None
    if name == declared.NONE and own not in (None, declared.NONE):
        return (f'  controller: none (UNCONTROLLED: this line declares control.controller = '
                f'{own}; run without it because --controller none was given)')
    return f'  controller: {name}' + (" (the line's own)" if name == own else '')


def _print_table(path, summary, extra) -> None:
    print(f'slide_sim simulate {path}')
    line = _controller_line(summary)
    if line:
        print(line)
    if 'riders' in summary:  # several riders on one line
        print(summary_text.fleet_table(summary))
    else:
        print(summary_text.table(summary))
    if 'reproduced_steps' in extra:
        verdict = ('matches the recording' if extra['matches_recording']
                   else 'does NOT match the recording')
        print(f'  reproduced {extra["reproduced_steps"]} steps; '
              f'{extra["identical_states"]} of {extra["recorded_states"]} recorded trolley '
              f'poses identical to the bit: {verdict}')
    if 'out' in extra:
        print(f'  recorded to {extra["out"]}')


def run(args) -> int:
    start = time.perf_counter()
    if args.clearance:
        output_folder(args.clearance, '--clearance', 'the CSV files')
    ride, path, extra, result = _ride(args)
    if args.out:
        if result.recording_error:
            print(f'slide_sim: error: {result.recording_error}', file=sys.stderr)
            return EXIT_FAILED
        extra['out'] = result.path
    summary = ride.summary()
    if 'controller' in extra:
        extra['line_controller'] = str(ride.params[declared.PARAMETER])
        extra['uncontrolled'] = (extra['controller'] == declared.NONE
                                 and extra['line_controller'] != declared.NONE)
    summary['wall_time_s'] = time.perf_counter() - start
    summary['config'] = path
    summary.update(extra)
    for i, one in enumerate(summary.get('riders', [summary])):
        warning = passed_support_warning(one)
        if warning:
            who = f'rider {i}: ' if 'riders' in summary else ''
            print(f'slide_sim: warning: {who}{warning}', file=sys.stderr)
    if args.clearance and not _write_clearance(args, ride, path, summary):
        return EXIT_FAILED
    if args.json:
        print(json_line(summary))
    else:
        _print_table(path, summary, extra)
    return 0
