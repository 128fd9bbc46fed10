"""Run a design search: NSGA-II asks for designs, their envelopes ride as campaign batches.

The verdicts go back to pymoo's NSGA-II; every finished ride is journalled.

Resumable: the rides go into ``DIR/cases.jsonl`` (the campaign's journal,
:class:`slide_sim.campaign.store.Journal`) batch by batch as they finish, keyed by the hash of
each case's full parameter set. The optimiser is seeded and asks for the same designs again on
a rerun into the same folder, whose rides the journal already holds (read back to the bit): the
rerun replays the generations done and continues, and ends where an uninterrupted run ends.
"""

from dataclasses import dataclass
import json
import math
import os
import sys
import time

import numpy as np

from slide_sim.campaign import execute
from slide_sim.campaign.cases import generate
from slide_sim.campaign.errors import SpecError
from slide_sim.campaign.runner import (
    _collector_passes_over_what_is_alive,
    check_out,
    checked_probe,
    probe,
    sigint_once,
)
from slide_sim.campaign.store import JOURNAL, Journal, replace_atomically
from slide_sim.design.evaluate import Verdict, design_cases, judge, needed_figures

SPEC_FILE = 'design_spec.json'   # which spec's search a folder holds


@dataclass
class SearchResult:
    """What a search did: every design it judged (by generation), and how many rides ran."""

    spec: object
    out: str
    generations: list          # a list of Verdicts per generation
    ran: int
    skipped: int
    interrupted: bool
    seconds: float
    damaged_lines: int = 0


def _check_folder(out: str, spec) -> None:
    """Refuse an ``out`` that holds another design spec's search (nothing is written)."""
    path = os.path.join(out, SPEC_FILE)
    if not os.path.exists(path):
        if os.path.exists(os.path.join(out, JOURNAL)):
            raise SpecError(f'--out {out} holds a journal ({JOURNAL}) but no {SPEC_FILE}: not '
                            "a design search folder (a campaign's?); choose another --out")
        return
    try:
        with open(path, encoding='utf-8') as stream:
            held = json.load(stream)
    except (OSError, ValueError) as exc:
        raise SpecError(f'--out {out}: {SPEC_FILE} cannot be read ({exc}); choose another '
                        '--out') from None
    if held.get('digest') != spec.digest():
        raise SpecError(f'--out {out} holds the search of another design spec '
                        f'({held.get("name")!r}, or this one edited); a rerun into a folder '
                        'resumes the same spec only: choose another --out')


def _write_spec_file(out: str, spec) -> None:
    doc = {'name': spec.name, 'digest': spec.digest(), 'spec': spec.raw,
           'path': os.path.abspath(spec.path) if spec.path else None}
    replace_atomically(os.path.join(out, SPEC_FILE), lambda p: open(p, 'w', encoding='utf-8')
                       .write(json.dumps(doc, indent=2, default=str) + '\n'))


def _check_objective_figures(spec, summary: dict) -> None:
    for o in spec.objectives:
        if o.kind == 'figure' and o.target not in summary:
            raise SpecError(f'objectives.{o.name}.figure = {o.target!r}: not a figure of this '
                            "ride's summary; the figures are: " + ', '.join(sorted(summary)))


def _progress(total: int, enabled: bool | None):
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    from tqdm import tqdm
    # No monitor thread: each generation's pool forks its workers from this process.
    tqdm.monitor_interval = 0
    return tqdm(total=total, unit='ride', smoothing=0.05, dynamic_ncols=True)


def _trim(row: dict, keep: set) -> dict:
    row = dict(row)
    row['summary'] = {k: v for k, v in row['summary'].items() if k in keep}
    return row


def _problem(spec):
    from pymoo.core.problem import Problem
    return Problem(n_var=len(spec.variables), n_obj=len(spec.objectives),
                   n_ieq_constr=len(spec.constraints),
                   xl=np.array([v.low for v in spec.variables]),
                   xu=np.array([v.high for v in spec.variables]))


def run(spec, out: str, workers: int | None = None, dask: str | None = None,
        serial: bool = False, progress: bool | None = None, batch: int | None = None
        ) -> SearchResult:
    """Search ``spec`` into the folder ``out``; resume from what ``out`` already holds."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.evaluator import Evaluator
    from pymoo.problems.static import StaticProblem
    start = time.perf_counter()
    if workers is not None:
        execute.check_workers(workers, SpecError)
    check_out(out)
    _check_folder(out, spec)
    envelope_cases = generate(spec.envelope)
    summary, _ = checked_probe(spec.envelope)
    _check_objective_figures(spec, summary)
    warm = probe(spec.envelope)[1]
    os.makedirs(out, exist_ok=True)
    _write_spec_file(out, spec)
    keep = needed_figures(spec)
    journal = Journal(out, required=[v.name for v in spec.variables]
                      + [a.name for a in spec.envelope.axes])
    rows = {r['case_id']: _trim(r, keep) for r in journal.rows()}
    problem = _problem(spec)
    algorithm = NSGA2(pop_size=spec.population, seed=spec.seed)
    algorithm.setup(problem, termination=('n_gen', spec.generations))
    workers = workers or execute.default_workers()
    payload = spec.envelope.payload()
    bar = _progress(spec.population * spec.generations * spec.n_cases, progress)
    ran = skipped = 0
    history: list[list[Verdict]] = []

    def sink(batch_rows):
        nonlocal ran
        trimmed = [_trim(r, keep) for r in batch_rows]
        journal.append(trimmed)
        rows.update((r['case_id'], r) for r in trimmed)
        ran += len(trimmed)
        if bar is not None:
            bar.update(len(trimmed))

    interrupted = False
    with sigint_once(), _collector_passes_over_what_is_alive():
        try:
            while algorithm.has_next():
                pop = algorithm.ask()
                x = np.array([[v.snap(value) for v, value in zip(spec.variables, xs,
                                                                   strict=True)]
                              for xs in pop.get('X')])
                pop.set('X', x)
                designs = []
                todo, planned = [], set()
                for xs in x:
                    values = {v.name: float(value) for v, value in zip(spec.variables, xs,
                                                                        strict=True)}
                    cases, error = design_cases(spec, envelope_cases, values)
                    designs.append((values, cases, error))
                    for c in cases:
                        if c.case_id not in rows and c.case_id not in planned:
                            planned.add(c.case_id)
                            todo.append(c)
                known = len(pop) * spec.n_cases - len(todo)
                skipped += known
                if bar is not None:
                    bar.update(known)
                    bar.set_postfix_str(f'generation {len(history) + 1}/{spec.generations}')
                if todo:
                    n = 1 if serial else workers
                    size = batch or execute.batch_size(len(todo), n, warm)
                    work = execute.batches(todo, size)
                    if serial:
                        execute.serial(payload, work, sink)
                    elif dask:
                        execute.dask(payload, work, sink, dask, workers)
                    else:
                        execute.pool(payload, work, sink, workers)
                verdicts = [judge(spec, values, [rows[c.case_id] for c in cases], error)
                            for values, cases, error in designs]
                history.append(verdicts)
                f = np.array([v.scores(spec) for v in verdicts], dtype=float)
                g = np.array([v.violation for v in verdicts], dtype=float)
                Evaluator().eval(StaticProblem(problem, F=f, G=g), pop)
                algorithm.tell(infills=pop)
                if bar is not None:
                    feasible = sum(v.feasible for gen in history for v in gen)
                    bar.set_postfix_str(f'generation {len(history)}/{spec.generations}, '
                                        f'{feasible} feasible designs')
        except KeyboardInterrupt:
            interrupted = True
        finally:
            if bar is not None:
                bar.close()
            journal.close()
    return SearchResult(spec, out, history, ran, skipped, interrupted,
                        time.perf_counter() - start, journal.damaged)


def front(result: SearchResult) -> list[Verdict]:
    """Return the feasible designs no other feasible one dominates, one per point, best first."""
    from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting
    seen, feasible = set(), []
    for gen in result.generations:
        for v in gen:
            key = tuple(v.values.values())
            if v.feasible and key not in seen:
                seen.add(key)
                feasible.append(v)
    if not feasible:
        return []
    scores = np.array([v.scores(result.spec) for v in feasible], dtype=float)
    first = NonDominatedSorting().do(scores, only_non_dominated_front=True)
    ranked = sorted((feasible[i] for i in first),
                    key=lambda v: (v.scores(result.spec), tuple(v.values.values())))
    # Designs equal in every objective are one point of the front: the first by its values.
    out, points = [], set()
    for v in ranked:
        point = tuple(v.scores(result.spec))
        if point not in points:
            points.add(point)
            out.append(v)
    return out


def choose(spec, designs: list[Verdict]) -> Verdict | None:
    """Return the design the spec's ``choose`` picks from the front (None if it is empty)."""
    if not designs:
        return None
    scores = np.array([v.scores(spec) for v in designs], dtype=float)
    names = [o.name for o in spec.objectives]
    if spec.choose in names:
        k = names.index(spec.choose)
        order = sorted(range(len(designs)), key=lambda i: (scores[i, k], list(scores[i])))
        return designs[order[0]]
    lo, hi = scores.min(axis=0), scores.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    distance = np.sqrt((((scores - lo) / span) ** 2).sum(axis=1))
    best = min(range(len(designs)), key=lambda i: (distance[i], list(scores[i])))
    return designs[best]


def finite(x):
    return x if x is None or math.isfinite(x) else None
