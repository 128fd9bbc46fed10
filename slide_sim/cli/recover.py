"""``slide_sim recover``: rewrite a recording cut short (kill -9) into a complete MCAP file."""


def add_parser(sub) -> None:
    rec = sub.add_parser('recover', help='rewrite a recording cut short (kill -9) into a '
                         'complete, indexed MCAP file')
    rec.add_argument('broken', metavar='BROKEN.mcap')
    rec.add_argument('out', nargs='?', metavar='OUT.mcap',
                     help='the new file (default BROKEN.recovered.mcap; never overwritten)')
    rec.set_defaults(handler=run)


def run(args) -> int:
    from slide_sim.recording.recover import recover
    result = recover(args.broken, args.out)
    print('\n'.join(result.lines()))
    return 0
