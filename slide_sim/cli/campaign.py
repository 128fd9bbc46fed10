"""``slide_sim campaign``: run a design campaign, or re-run one of its cases recorded."""

import json
import os
import sys

from slide_sim.core.units import EXIT_BAD_INPUT
from slide_sim.summary_text import NOT_REACHED


def add_parser(sub) -> None:
    cmp = sub.add_parser('campaign', help='run a design campaign: a rider envelope judged by '
                         'criteria, on a local pool or a Dask cluster')
    cmp.add_argument('spec', metavar='SPEC.yaml', help='the campaign spec (config/campaigns/)')
    cmp.add_argument('--out', metavar='DIR', help='folder for results.parquet, results.csv, '
                     'summary.json and report.html (a run into it again resumes); with '
                     '--rerun, the MCAP file to record')
    cmp.add_argument('--workers', type=int, metavar='N',
                     help='worker processes (default: every core)')
    cmp.add_argument('--dask', metavar='local|tcp://HOST:PORT',
                     help='run on Dask: a LocalCluster, or the scheduler at that address')
    cmp.add_argument('--serial', action='store_true', help='run in this process')
    cmp.add_argument('--batch-size', type=int, metavar='N',
                     help='cases per task (default: about 0.5 s of work, from a probe run)')
    cmp.add_argument('--replace', action='store_true',
                     help="run into an --out folder that holds another spec's results: they "
                          'are moved into DIR/replaced-<time>/ first (without it, refused)')
    cmp.add_argument('--rerun', metavar='CASE_ID',
                     help='re-run one case with a recording (--out CASE.mcap)')
    cmp.set_defaults(handler=run)


def run(args) -> int:
    from slide_sim.campaign.runner import sigint_once
    with sigint_once(hold_after=True):  # a Ctrl-C after the first is held until the exit
        return _command(args)


def _check_flags(args, campaign) -> None:
    if not args.out:
        raise campaign.SpecError('--out DIR: the folder for the results is required')
    if args.dask and not (args.dask == 'local' or args.dask.startswith(('tcp://', 'tls://'))):
        raise campaign.SpecError(f'--dask {args.dask!r}: allowed is local or tcp://HOST:PORT')
    if args.serial and args.dask:
        raise campaign.SpecError('--serial and --dask: choose one')
    if args.batch_size is not None and args.batch_size < 1:
        raise campaign.SpecError(f'--batch-size {args.batch_size}: allowed is >= 1')


def _check_inputs(out: str, spec, campaign) -> None:
    """Refuse an --out where the campaign would write over its own spec or base file."""
    from slide_sim.campaign.runner import OUTPUTS
    folder = os.path.realpath(out)
    for what, path in (('the spec', spec.path), ('the base', spec.base)):
        if not path:
            continue
        real = os.path.realpath(path)
        name = os.path.basename(real)
        if os.path.dirname(real) == folder and name in OUTPUTS:
            raise campaign.SpecError(f'--out {out}: {what} {path} is its {name}, which the '
                                     'campaign writes: choose another --out (or move the '
                                     'input); nothing was written')


def _command(args) -> int:
    from slide_sim import campaign
    try:
        spec = campaign.load(args.spec)
        if args.rerun:
            if not args.out or not args.out.endswith('.mcap'):
                raise campaign.SpecError('--rerun CASE_ID needs --out CASE.mcap')
            print(json.dumps(campaign.rerun(spec, args.rerun, args.out)))
            return 0
        _check_flags(args, campaign)
        _check_inputs(args.out, spec, campaign)
        if spec.n_cases > 100_000:
            print(f'slide_sim: {spec.n_cases} cases: checking each before the first ride '
                  f'(about {spec.n_cases * 1.5e-4:.0f} s here)', file=sys.stderr)
        result = campaign.run(spec, args.out, workers=args.workers, dask=args.dask,
                              serial=args.serial, batch=args.batch_size, replace=args.replace)
    except campaign.SpecError as exc:
        print(f'slide_sim: error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    _print_result(args, spec, result)
    if result.interrupted:
        print('slide_sim: interrupted: everything finished is kept; run the same command '
              'again to resume', file=sys.stderr)
        return 130
    return 0


def _print_result(args, spec, result) -> None:
    if result.replaced:
        print(f'slide_sim: the results found in {args.out} were moved into {result.replaced}',
              file=sys.stderr)
    if result.damaged_lines:
        print(f'slide_sim: warning: {os.path.join(args.out, "cases.jsonl")}: '
              f'{result.damaged_lines} damaged line(s) skipped; their cases ran again',
              file=sys.stderr)
    s = result.summary
    rate = '-' if s['pass_rate'] is None else f'{100 * s["pass_rate"]:.1f} %'
    print(f'slide_sim campaign {spec.name}: {s["finished"]} of {s["cases"]} cases '
          f'({result.ran} run now, {result.skipped} already done) in {result.seconds:.1f} s '
          f'on {s["executor"]}; {s["passed"]} pass every criterion ({rate})')
    for name, c in s['criteria'].items():
        worst = c['worst']
        verdict = 'all pass' if worst is None else (
            f'worst {NOT_REACHED if worst["value"] is None else format(worst["value"], ".4g")} '
            f'({worst["case_id"]})')
        print(f'  {name:<30} {c["rule"]:<44} pass {100 * (c["pass_rate"] or 0):5.1f} %  '
              + verdict)
    wind = ''
    if s.get('wind_limit'):
        from slide_sim.campaign import wind_limit
        print('  ' + wind_limit.line(wind_limit.of_campaign(spec, result.table)))
        wind = f', {wind_limit.CSV}, {wind_limit.PNG}'
    if s.get('dispatch'):
        d = s['dispatch']
        safe = d['min_safe_interval_s']
        print('  minimum safe dispatch interval: ' + ('none in the grid' if safe is None else
              f"{safe:g} s, {d['throughput_riders_per_hour']:.1f} riders per hour"))
    print(f'  results in {os.path.join(args.out, "results.parquet")}, .csv, failures.csv, '
          'summary.json, report.html' + wind)
