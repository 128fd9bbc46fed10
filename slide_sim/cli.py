"""The headless ``slide_sim`` command: ``simulate`` a scenario at full speed, list ``scenarios``.

No ROS is needed: this drives the physics core directly.
"""

import argparse
import json
import math
import sys
import time

from slide_sim import scenarios
from slide_sim.initial_conditions import InitialConditionError
from slide_sim.params import ParameterError, params_from_sources
from slide_sim.simulator import IntegrationError, run

EXIT_BAD_INPUT = 2
EXIT_FAILED = 1

SUMMARY_ROWS = (
    ('arrival_time_s', 'arrival time', 's', '.3f'),
    ('arrival_speed_kmh', 'arrival speed', 'km/h', '.2f'),
    ('max_speed_kmh', 'max trolley speed', 'km/h', '.2f'),
    ('max_body_speed_kmh', 'max body speed', 'km/h', '.2f'),
    ('max_tension_n', 'max tension', 'N', '.1f'),
    ('max_sag_m', 'max f (below upper support)', 'm', '.3f'),
    ('max_sag_below_chord_m', 'max sag below chord', 'm', '.3f'),
    ('theta_min_rad', 'theta min', 'rad', '.4f'),
    ('theta_max_rad', 'theta max', 'rad', '.4f'),
    ('max_decel_g', 'max deceleration', 'g', '.3f'),
    ('dissipated_work_j', 'dissipated work', 'J', '.1f'),
    ('energy_drift_rel', 'energy drift (relative)', '', '.2e'),
    ('sim_time_s', 'simulated time', 's', '.3f'),
    ('wall_time_s', 'wall time', 's', '.3f'),
)


def format_summary(summary: dict) -> str:
    """Format a run summary as a human-readable table."""
    lines = []
    for key, label, unit, fmt in SUMMARY_ROWS:
        value = summary.get(key)
        text = 'never' if value is None else format(value, fmt)
        lines.append(f'  {label:<30} {text:>14} {unit}')
    return '\n'.join(lines)


def _simulate(args) -> int:
    path = scenarios.resolve(args.config)
    params = params_from_sources([path], args.set or [])
    duration = args.duration if args.duration is not None else params['sim.duration']
    if not (duration > 0.0 and math.isfinite(duration)):
        raise ParameterError('--duration', duration,
                             'a finite time > 0 s (sim.duration = 0 means "until shutdown", '
                             'which only the node supports)')
    stop = args.stop_on_arrival or params['sim.stop_on_arrival']
    start = time.perf_counter()
    sim = run(params, duration, params['sim.rate'], stop_on_arrival=stop)
    summary = sim.summary()
    summary['wall_time_s'] = time.perf_counter() - start
    summary['config'] = path
    if args.json:
        print(json.dumps(summary))
    else:
        print(f'slide_sim simulate {path}')
        print(format_summary(summary))
    return 0


def _scenarios(args) -> int:
    for name, path in scenarios.list_scenarios():
        print(f'{name:<24} {scenarios.first_line(path)}')
        if args.paths:
            print(f'{"":<24} {path}')
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='slide_sim', description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest='command', required=True)
    sim = sub.add_parser('simulate', help='run a scenario headless, as fast as possible')
    sim.add_argument('config', help='a ROS 2 params file, or a shipped scenario name')
    sim.add_argument('--set', action='append', metavar='NAME=VALUE',
                     help='override a parameter, e.g. --set body.mass=80 (repeatable)')
    sim.add_argument('--duration', type=float, help='simulated seconds (default: sim.duration)')
    sim.add_argument('--stop-on-arrival', action='store_true',
                     help='end the run when the trolley reaches the lower support')
    sim.add_argument('--json', action='store_true',
                     help='print the summary as one JSON object on the last line')
    sim.set_defaults(handler=_simulate)
    scn = sub.add_parser('scenarios', help='list the shipped scenario configs')
    scn.add_argument('--paths', action='store_true', help='also print each file path')
    scn.set_defaults(handler=_scenarios)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except (ParameterError, InitialConditionError, FileNotFoundError) as exc:
        print(f'slide_sim: error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    except IntegrationError as exc:
        print(f'slide_sim: error: {exc}', file=sys.stderr)
        return EXIT_FAILED


if __name__ == '__main__':
    sys.exit(main())
