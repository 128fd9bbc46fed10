"""``slide_sim scenarios``: list the shipped scenario configs."""

from slide_sim.core import scenarios


def add_parser(sub) -> None:
    scn = sub.add_parser('scenarios', help='list the shipped scenario configs')
    scn.add_argument('--paths', action='store_true', help='also print each file path')
    scn.set_defaults(handler=run)


def run(args) -> int:
    for name, path in scenarios.list_scenarios():
        print(f'{name:<24} {scenarios.first_line(path)}')
        if args.paths:
            print(f'{"":<24} {path}')
    return 0
