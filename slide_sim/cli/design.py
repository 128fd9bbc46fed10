"""``slide_sim design``: search a line's design variables over an envelope of rides."""

import os
import sys

from slide_sim.core.units import EXIT_BAD_INPUT, EXIT_FAILED


def add_parser(sub) -> None:
    cmd = sub.add_parser('design', help='design search: choose parameters (the arrest, the '
                         'brake, the sag ...) so that every case of an envelope passes, at the '
                         'least of the objectives (pymoo NSGA-II over campaigns)')
    cmd.add_argument('spec', metavar='SPEC.yaml', help='the design spec (config/designs/)')
    cmd.add_argument('--out', metavar='DIR', help='folder for the journal, pareto.csv, '
                     'pareto.png, design.yaml, its campaign and summary.json (a run into it '
                     'again resumes)')
    cmd.add_argument('--workers', type=int, metavar='N',
                     help='worker processes (default: every core)')
    cmd.add_argument('--dask', metavar='local|tcp://HOST:PORT',
                     help='run the batches on Dask: a LocalCluster, or the scheduler there')
    cmd.add_argument('--serial', action='store_true', help='run in this process')
    cmd.add_argument('--batch-size', type=int, metavar='N',
                     help='cases per task (default: about 0.5 s of work, from a probe run)')
    cmd.set_defaults(handler=run)


def run(args) -> int:
    from slide_sim.campaign.runner import sigint_once
    with sigint_once(hold_after=True):
        return _command(args)


def _check_flags(args, SpecError) -> None:
    if not args.out:
        raise SpecError('--out DIR: the folder for the search is required')
    if args.dask and not (args.dask == 'local' or args.dask.startswith(('tcp://', 'tls://'))):
        raise SpecError(f'--dask {args.dask!r}: allowed is local or tcp://HOST:PORT')
    if args.serial and args.dask:
        raise SpecError('--serial and --dask: choose one')
    if args.batch_size is not None and args.batch_size < 1:
        raise SpecError(f'--batch-size {args.batch_size}: allowed is >= 1')


def _command(args) -> int:
    from slide_sim import design
    try:
        _check_flags(args, design.SpecError)
        spec = design.load(args.spec)
        if spec.path and os.path.realpath(os.path.dirname(spec.path)) == os.path.realpath(
                args.out):
            raise design.SpecError(f'--out {args.out}: the folder of the spec itself; choose '
                                   'another (the search writes design.yaml and more there)')
        result = design.run(spec, args.out, workers=args.workers, dask=args.dask,
                            serial=args.serial, batch=args.batch_size)
        if result.interrupted:
            print('slide_sim: interrupted: every finished ride is in the journal; run the same '
                  'command again to resume', file=sys.stderr)
            return 130
        summary = design.write_all(result, args.workers, args.dask, args.serial)
    except design.SpecError as exc:
        print(f'slide_sim: error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    _print(args, spec, result, summary)
    chosen = summary['chosen']
    return 0 if chosen is not None and chosen['passes_every_case'] else EXIT_FAILED


def _fmt(x) -> str:
    return '-' if x is None else f'{x:.6g}'


def _print(args, spec, result, s) -> None:
    if result.damaged_lines:
        print(f'slide_sim: warning: {os.path.join(args.out, "cases.jsonl")}: '
              f'{result.damaged_lines} damaged line(s) skipped; their rides ran again',
              file=sys.stderr)
    print(f'slide_sim design {spec.name}: {s["designs_judged"]} designs x {spec.n_cases} cases '
          f'({result.ran} rides run now, {result.skipped} already done) in '
          f'{result.seconds:.1f} s; {s["feasible_designs"]} pass every case, '
          f'{s["pareto_front"]} on the Pareto front')
    b = s['baseline']
    print(f'  base line: passes {b["passed"]} of {b["cases"]} cases; '
          + ', '.join(f'{k} {_fmt(v)}' for k, v in b['objectives'].items()))
    c = s['chosen']
    if c is None:
        print('  no design passes every case of the envelope: no design.yaml (designs.csv '
              'says which constraints fail, and in how many cases)')
        return
    print('  chosen (' + spec.choose + '): ' + ', '.join(f'{k} = {v:.6g}'
                                                        for k, v in c['values'].items()))
    print('  its objectives: ' + ', '.join(f'{k} {_fmt(v)}' for k, v in c['objectives'].items()))
    print(f'  its envelope as a campaign: passes {c["passed"]} of {c["cases"]} cases; binds: '
          f'{c["binding"]}')
    for name, m in c['constraints'].items():
        rel = m['relative_margin']
        print(f'    {name:<30} {m["rule"]:<44} margin {_fmt(m["margin"])}'
              + ('' if rel is None else f' ({100 * rel:.1f} %)'))
    print(f'  results in {args.out}: pareto.csv, pareto.png, designs.csv, design.yaml, '
          'campaign/, baseline/, summary.json')
