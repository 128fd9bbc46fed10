"""A search's files: the designs, the Pareto front and its plot, the chosen line, its campaign.

Into ``DIR``: ``designs.csv`` (every design judged, by generation), ``pareto.csv`` (the feasible
designs no other dominates, the chosen one marked), ``pareto.png``, ``design.yaml`` (the base
line with the chosen values: a params file ``slide_sim simulate`` and ``zipline_sim`` take),
``campaign/`` (the chosen design's envelope re-run as a campaign, with its report),
``baseline/`` (the base line's envelope as a campaign: the line as it was, against the same
constraints) and ``summary.json``. Each file is written to a temporary name and renamed.
"""

import csv
import json
import math
import os

from slide_sim.campaign import spec_criteria as crit
from slide_sim.campaign.store import replace_atomically
from slide_sim.core.figures import json_safe
from slide_sim.core.params import Params
from slide_sim.core.params_file import load_params_file
from slide_sim.design import search

CAMPAIGN = 'campaign'
BASELINE = 'baseline'


def _value(x):
    return '' if x is None else (repr(x) if isinstance(x, float) else x)


def _columns(spec) -> list[str]:
    return ([v.name for v in spec.variables] + [o.name for o in spec.objectives]
            + ['feasible'] + [f'{c}.failed_cases' for c in spec.constraints] + ['error'])


def _row(spec, v) -> list:
    return ([v.values[x.name] for x in spec.variables] + list(v.objectives) + [v.feasible]
            + [v.constraints[c]['failed'] for c in spec.constraints] + [v.error])


def write_csv(path: str, header: list, rows: list) -> None:
    def write(tmp):
        with open(tmp, 'w', newline='', encoding='utf-8') as stream:
            w = csv.writer(stream)
            w.writerow(header)
            for row in rows:
                w.writerow([_value(x) for x in row])
    replace_atomically(path, write)


def write_design_yaml(spec, values: dict, path: str, note: list[str]) -> None:
    """Write the base line with ``values`` as a flat params file; check it reads back exact."""
    line = {**load_params_file(spec.envelope.base), **spec.envelope.overrides, **values}
    text = [f'# {n}\n' for n in note] + ['/**:\n', '  ros__parameters:\n']
    text += [f'    {k}: {json.dumps(v)}\n' for k, v in line.items()]
    tmp = path + '.tmp'
    with open(tmp, 'w', encoding='utf-8') as stream:
        stream.write(''.join(text))
    back = load_params_file(tmp)
    Params(back)
    if back != line:
        os.remove(tmp)
        raise RuntimeError(f'{path}: the design reads back other values than were written')
    os.replace(tmp, path)


def _campaign_doc(spec, base: str, overrides: dict, name: str) -> dict:
    env = {k: v for k, v in spec.raw['envelope'].items()}
    return {'name': name, 'description': f'the envelope of design spec {spec.name}',
            'base': base, 'overrides': overrides, **env, 'criteria': spec.raw['constraints']}


def _write_yaml(path: str, doc: dict) -> None:
    import yaml
    replace_atomically(path, lambda p: open(p, 'w', encoding='utf-8').write(
        yaml.safe_dump(doc, sort_keys=False)))


def run_campaign(spec, doc: dict, folder: str, workers, dask, serial):
    """Write ``doc`` as ``folder.yaml`` and run it into ``folder``; return the result."""
    from slide_sim import campaign
    path = folder + '.yaml'
    _write_yaml(path, doc)
    cspec = campaign.load(path)
    return campaign.run(cspec, folder, workers=workers, dask=dask, serial=serial,
                        progress=False, replace=True)


def margins(spec, table) -> dict:
    """Per constraint, over a campaign's table: cases failing, the worst case and its margin.

    The margin is the limit less the worst case's figure (a max rule; the figure less the
    limit for a min rule), in the figure's unit, and relative to the limit; the constraint with
    the least relative margin binds (among those with a limit other than 0).
    """
    rules = crit.from_payload(spec.constraints)
    records = table.to_dict('records')
    out = {}
    for rule in rules:
        excess = [(math.inf if r['error'] else rule.excess(r), r) for r in records]
        worst, row = max(excess, key=lambda e: e[0])
        # A rule without a limit other than 0 (a figure that must exist, or be absent) passes
        # or fails: it has no margin to speak of.
        scale = max([abs(x) for x in (rule.max, rule.min) if x], default=None)
        margin = -worst if scale is not None and math.isfinite(worst) else None
        out[rule.name] = {
            'rule': rule.rule(), 'failed': sum(1 for r in records if not r[rule.name]),
            'worst_value': rule.value(row), 'worst_case': row['case_id'],
            'worst_case_params': {a.name: row[a.name] for a in spec.envelope.axes},
            'margin': margin, 'relative_margin': None if margin is None else margin / scale}
    finite = {k: v['relative_margin'] for k, v in out.items()
              if v['relative_margin'] is not None}
    binding = min(finite, key=finite.get) if finite else None
    return {'binding': binding, 'constraints': out}


def objectives_of(spec, table) -> dict:
    """Return the objectives folded over a campaign's table (figures, margins, variables)."""
    from slide_sim.design.evaluate import judge
    rows = [{'error': r['error'], 'summary': {k: (None if isinstance(v, float) and math.isnan(v)
                                                  else v) for k, v in r.items()}}
            for r in table.to_dict('records')]
    line = {**load_params_file(spec.envelope.base), **spec.envelope.overrides}
    values = {v.name: line.get(v.name) for v in spec.variables}
    verdict = judge(spec, values, rows)
    return {o.name: verdict.objectives[i] for i, o in enumerate(spec.objectives)}


def plot_front(spec, result, pareto, chosen, baseline: dict, path: str) -> bool:
    """Draw the designs in the first two objectives (one: by generation); return whether drawn.

    The frame holds the designs that pass every case, the base line and the chosen design;
    designs that fail a case far outside it (a device bottoming out) are left outside.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    objs = spec.objectives
    fig, ax = plt.subplots(figsize=(7.5, 5.5), dpi=110)
    everything = [v for gen in result.generations for v in gen]
    good = [v for v in everything if v.feasible]
    if len(objs) >= 2:
        def xy(vs):
            return ([v.objectives[0] for v in vs], [v.objectives[1] for v in vs])
        bad = [v for v in everything if not v.feasible and None not in v.objectives[:2]]
        ax.scatter(*xy(bad), s=12, c='#d9a0a0', marker='x', label='fails a case')
        ax.scatter(*xy(good), s=14, c='#9aa7b8', label='passes every case')
        if pareto:
            front = sorted(pareto, key=lambda v: v.objectives[0])
            ax.plot(*xy(front), '-o', c='#1f5fa8', ms=5, lw=1.2,
                    label=f'Pareto front ({len(front)})', drawstyle='steps-post')
        framed = good + ([chosen] if chosen is not None else [])
        base = None
        at = baseline['objectives']
        if None not in (at.get(objs[0].name), at.get(objs[1].name)):
            base = (at[objs[0].name], at[objs[1].name])
            ax.scatter([base[0]], [base[1]], s=90, marker='D', facecolors='none',
                       edgecolors='k', zorder=5, label=f'base line (passes {baseline["passed"]}'
                       f' of {baseline["cases"]} cases)')
        if chosen is not None:
            ax.scatter(*xy([chosen]), s=160, marker='*', c='#e08a00', zorder=6,
                       label='chosen design')
        if framed:
            xs, ys = xy(framed)
            if base is not None:
                xs, ys = xs + [base[0]], ys + [base[1]]
            for values, setter in ((xs, ax.set_xlim), (ys, ax.set_ylim)):
                lo, hi = min(values), max(values)
                pad = 0.08 * (hi - lo) if hi > lo else 0.05 * abs(hi) + 1e-9
                setter(lo - pad, hi + pad)
        ax.set_xlabel(objs[0].label())
        ax.set_ylabel(objs[1].label())
    else:
        gens = [(i + 1, v.objectives[0]) for i, gen in enumerate(result.generations)
                for v in gen if v.feasible]
        if gens:
            ax.scatter(*zip(*gens, strict=True), s=14, c='#9aa7b8', label='passes every case')
        if chosen is not None:
            ax.axhline(chosen.objectives[0], c='#e08a00', lw=1.2, label='chosen design')
        ax.set_xlabel('generation')
        ax.set_ylabel(objs[0].label())
    ax.set_title(f'design search {spec.name}: {len(everything)} designs x {spec.n_cases} cases, '
                 f'{len(good)} pass every case', fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    replace_atomically(path, lambda p: fig.savefig(p, format='png'))
    plt.close(fig)
    return True


def write_all(result, workers=None, dask=None, serial=False) -> dict:
    """Write every output of a finished search into its folder; return the summary."""
    spec, out = result.spec, result.out
    everything = [(i + 1, v) for i, gen in enumerate(result.generations) for v in gen]
    write_csv(os.path.join(out, 'designs.csv'), ['generation'] + _columns(spec),
              [[g] + _row(spec, v) for g, v in everything])
    pareto = search.front(result)
    chosen = search.choose(spec, pareto)
    write_csv(os.path.join(out, 'pareto.csv'), _columns(spec) + ['chosen'],
              [_row(spec, v) + [v is chosen] for v in pareto])
    base_doc = _campaign_doc(spec, os.path.abspath(spec.envelope.base),
                             dict(spec.envelope.overrides), f'{spec.name}_baseline')
    base = run_campaign(spec, base_doc, os.path.join(out, BASELINE), workers, dask, serial)
    baseline = {'campaign': BASELINE, 'cases': base.summary['cases'],
                'passed': base.summary['passed'],
                'values': {v.name: Params({**load_params_file(spec.envelope.base),
                                           **spec.envelope.overrides})[v.name]
                           for v in spec.variables},
                'objectives': objectives_of(spec, base.table), **margins(spec, base.table)}
    summary = {'name': spec.name, 'spec': os.path.abspath(spec.path) if spec.path else None,
               'optimiser': 'pymoo NSGA-II', 'population': spec.population,
               'generations': spec.generations, 'seed': spec.seed,
               'envelope_cases': spec.n_cases,
               'designs_judged': len(everything),
               'feasible_designs': sum(v.feasible for _, v in everything),
               'rides_run_now': result.ran, 'rides_already_done': result.skipped,
               'seconds': result.seconds,
               'variables': {v.name: [v.low, v.high] + ([v.step] if v.step else [])
                             for v in spec.variables},
               'objectives': {o.name: o.describe() for o in spec.objectives},
               'constraints': {c: crit.Criterion.from_dict(c, r).rule()
                               for c, r in spec.constraints.items()},
               'choose': spec.choose, 'pareto_front': len(pareto), 'baseline': baseline,
               'outputs': ['designs.csv', 'pareto.csv', 'pareto.png', 'summary.json',
                           BASELINE + '/']}
    if chosen is not None:
        note = [f'Design {spec.name}: chosen by slide_sim design ({spec.choose}) from '
                f'{len(pareto)} designs on the Pareto front',
                *(f'  {k} = {v!r}' for k, v in chosen.values.items()),
                f"The rest is {os.path.basename(spec.envelope.base)} with the spec's overrides."]
        write_design_yaml(spec, chosen.values, os.path.join(out, 'design.yaml'), note)
        doc = _campaign_doc(spec, 'design.yaml', {}, f'{spec.name}_design')
        cres = run_campaign(spec, doc, os.path.join(out, CAMPAIGN), workers, dask, serial)
        ids = set(cres.table['case_id'])
        cases, _ = search.design_cases(spec, search.generate(spec.envelope), chosen.values)
        summary['chosen'] = {
            'values': chosen.values,
            'objectives': {o.name: chosen.objectives[i] for i, o in enumerate(spec.objectives)},
            'campaign': CAMPAIGN, 'cases': cres.summary['cases'],
            'passed': cres.summary['passed'],
            'passes_every_case': cres.summary['passed'] == cres.summary['cases'],
            # The campaign's rides are the search's rides of this design: the same hashes.
            'same_rides_as_search': ids == {c.case_id for c in cases},
            **margins(spec, cres.table)}
        summary['outputs'] += ['design.yaml', CAMPAIGN + '/']
    else:
        summary['chosen'] = None
    plot_front(spec, result, pareto, chosen, baseline,
               os.path.join(out, 'pareto.png'))
    replace_atomically(os.path.join(out, 'summary.json'), lambda p: open(
        p, 'w', encoding='utf-8').write(json.dumps(json_safe(summary), indent=2) + '\n'))
    return summary
