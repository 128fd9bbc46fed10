"""Run a campaign: check, probe, skip what is done, execute, write the tables and the report."""

from contextlib import contextmanager
from dataclasses import dataclass
import datetime
import gc
import json
import os
import shutil
import signal
import sys
import tempfile
import threading
import time

from slide_sim.campaign import execute, report, wind_limit
from slide_sim.campaign import spec_criteria as crit
from slide_sim.campaign.cases import Case, case_params, generate
from slide_sim.campaign.ride import CaseError, run_case
from slide_sim.campaign.spec import CampaignSpec, SpecError, load_controller
from slide_sim.campaign.store import JOURNAL, Journal
from slide_sim.core.params import ParameterError, Params, with_elements


@dataclass
class CampaignResult:
    """What a run did: the table (pandas), the summary, and how many cases ran or were kept."""

    table: object
    summary: dict
    out: str
    ran: int
    skipped: int
    interrupted: bool
    seconds: float            # the whole run: checks, probe, rides, tables, plots, report
    ride_seconds: float = 0.0  # the rides alone: from the executor's start to the last row
    damaged_lines: int = 0     # journal lines that were not whole rows (skipped, run again)
    replaced: str | None = None  # where another spec's results in ``out`` were moved


def probe(spec: CampaignSpec) -> tuple[dict, float]:
    """Run the base scenario (no axes) once; return its summary and its wall time.

    Its summary keys are the figures criteria may name; its time sizes the batches.
    """
    payload = spec.payload()
    try:
        params = Params(with_elements({**payload['base_values'], **payload['overrides']}))
    except ParameterError as exc:
        raise SpecError(f'base with overrides: {exc}') from None
    factory = load_controller(spec.controller) if spec.controller else None
    start = time.perf_counter()
    try:
        summary = run_case(params, spec.duration, spec.stop_on_arrival, factory,
                           dict(spec.controller_settings))
    except CaseError as exc:
        raise SpecError(f'the base scenario itself does not run: {exc}') from None
    except (ParameterError, TypeError) as exc:
        raise SpecError(f'controller {spec.controller!r}: {exc}') from None
    return summary, time.perf_counter() - start


def _batch_size(spec: CampaignSpec, n_cases: int, workers: int, probe_seconds: float) -> int:
    """Cases per task, from the time of a warm ride where that time sets the size.

    The probe is this process's first ride: its time holds the kernels' load from numba's
    cache and the controller's import, about ten times a warm ride, and batches sized
    from it would be ten times too small, each task a round trip to a worker.  Where the
    cold time already gives the balance bound, the warm one would too, and no second ride
    is run.
    """
    size = execute.batch_size(n_cases, workers, probe_seconds)
    if size < execute.batch_size(n_cases, workers, 0.0):  # set by the time: time a warm ride
        size = execute.batch_size(n_cases, workers, probe(spec)[1])
    return size


def checked_probe(spec: CampaignSpec) -> tuple[dict, float]:
    """Run the probe ride and check every figure the spec names against its summary.

    The criteria's figures and ``report.figures``: a name that is not a figure of this ride
    (a typo) is refused here, before any case runs, not left out of the report unsaid.
    Returns the probe's summary and its time (s).
    """
    summary, seconds = probe(spec)
    crit.check_figures(spec.criteria, summary.keys())
    # report.figures may name any numeric column of results.csv: a figure or an axis.
    columns = set(summary) | {a.name for a in spec.axes} | {'case_index'}
    missing = [f for f in spec.report.get('figures') or () if f not in columns]
    if missing:
        raise SpecError(f'report.figures: {", ".join(map(repr, missing))} not in this ride\'s '
                        f'summary nor an axis; the figures are: {", ".join(sorted(summary))}')
    return summary, seconds


# What a campaign writes into its folder (moved aside as a whole by ``replace``).
OUTPUTS = (JOURNAL, 'results.parquet', 'results.csv', 'summary.json', 'report.html',
           'envelope.png', 'pass_map.png', 'failures.csv', wind_limit.CSV, wind_limit.PNG)


def check_out(out: str) -> None:
    """Refuse an ``--out`` that cannot take the results, before anything runs.

    Nothing is created: a refused spec leaves no folder behind.  The folder (or, when it
    does not exist yet, the nearest existing folder above it) must be a folder that takes a
    new file (tried, since root passes every permission check on a read-only file system).
    """
    if os.path.exists(out) and not os.path.isdir(out):
        raise SpecError(f'--out {out}: that is a file; --out names a folder for the results')
    place = os.path.abspath(out)
    while not os.path.exists(place):
        place = os.path.dirname(place)
    if not os.path.isdir(place):
        raise SpecError(f'--out {out}: cannot write results there ({place} is a file, not a '
                        'folder)')
    try:
        fd, probe_path = tempfile.mkstemp(dir=place, prefix='.slide_sim-probe-')
        os.close(fd)
        os.unlink(probe_path)
    except OSError as exc:
        raise SpecError(f'--out {out}: cannot write results there ({exc.strerror or exc})'
                        ) from None


def check_results_are_ours(out: str, cases: list[Case], replace: bool = False
                           ) -> str | None:
    """Refuse an ``out`` that holds results of cases this spec does not have.

    A run into a folder resumes the cases found there; a folder whose journal holds other
    cases holds another spec's results (or an edited spec's), which this run's tables and
    report would replace.  Refused unless ``replace``: then the old outputs are moved into
    ``out/replaced-<UTC time>/`` (nothing is deleted) and that folder is returned.
    """
    path = os.path.join(out, JOURNAL)
    if not os.path.exists(path):
        return None
    ours = {c.case_id for c in cases}
    journal = Journal(out)
    try:
        foreign = sum(1 for row in journal.rows() if row['case_id'] not in ours)
    finally:
        journal.close()
    if not foreign:
        return None
    name = _recorded_name(out)
    if not replace:
        raise SpecError(f'--out {out} holds the results of {foreign} case(s) that are not '
                        f"cases of this spec ({name}): another spec's results, which this run "
                        'would replace. Choose another --out, or add --replace to move them '
                        'into a replaced-<time> folder there first')
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%d-%H%M%S')
    aside = os.path.join(out, f'replaced-{stamp}')
    os.makedirs(aside)
    for item in OUTPUTS:
        if os.path.exists(os.path.join(out, item)):
            shutil.move(os.path.join(out, item), os.path.join(aside, item))
    return aside


def _recorded_name(out: str) -> str:
    try:
        with open(os.path.join(out, 'summary.json'), encoding='utf-8') as stream:
            return f'campaign {json.load(stream).get("name")!r}'
    except (OSError, ValueError, AttributeError):
        return 'no summary.json says which'


_HOLDING = []  # set while a sigint_once() block is active (an inner one then does nothing)


@contextmanager
def sigint_once(hold_after: bool = False):
    """Let the first Ctrl-C stop the rides (KeyboardInterrupt) and hold back every later one.

    The outputs are written after the rides stop; a second Ctrl-C (people press it twice)
    must not cost summary.json or report.html.  The command line wraps the whole command in
    it (so a press while it prints is held too) with ``hold_after``: once interrupted, the
    process ignores Ctrl-C until it exits (Python's own teardown would otherwise die of a
    late press, exit -2); :func:`run` wraps its rides and writes.  In
    a thread other than the main one the handlers cannot be changed: nothing is done there.
    """
    if _HOLDING or threading.current_thread() is not threading.main_thread():
        yield
        return
    pressed = []

    def handler(signum, frame):
        pressed.append(signum)
        if len(pressed) == 1:
            raise KeyboardInterrupt
        if len(pressed) == 2:
            print('slide_sim: writing the results and the report; Ctrl-C is held until they '
                  'are written (the journal already holds every finished case)',
                  file=sys.stderr)

    previous = signal.signal(signal.SIGINT, handler)
    _HOLDING.append(True)
    try:
        yield
    finally:
        _HOLDING.pop()
        signal.signal(signal.SIGINT, signal.SIG_IGN if pressed and hold_after else previous)


@contextmanager
def _collector_passes_over_what_is_alive():
    """Keep Python's cyclic collector off the objects alive now, until the block ends.

    Each full collection walks every live object: numba's compiled kernels, pandas and
    matplotlib are hundreds of thousands. A 108-case campaign ran 617 collections for 0.45 s
    of its 4-5 s (bench/RESULTS.md). ``gc.freeze()`` moves what is alive out of the
    collector's sight (the probe's kernels, before the pool forks its workers: they inherit
    it); the yielded call does so again (the results table and pandas, before the report).
    What dies meanwhile is still freed by its reference count; at the end ``gc.unfreeze()``
    gives everything back to the collector, so a caller that goes on (the tests, a notebook)
    keeps no garbage.
    """
    gc.freeze()
    try:
        yield gc.freeze
    finally:
        gc.unfreeze()


def _progress(total: int, enabled: bool | None):
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, unit='case', smoothing=0.05, dynamic_ncols=True)


def run(spec: CampaignSpec, out: str, workers: int | None = None, dask: str | None = None,
        serial: bool = False, progress: bool | None = None, batch: int | None = None,
        replace: bool = False) -> CampaignResult:
    """Run ``spec`` into the folder ``out``; resume from what ``out`` already holds.

    ``serial`` runs in this process; ``dask`` is ``'local'`` or ``'tcp://host:port'``;
    otherwise a local process pool of ``workers`` (default: every core) runs it.  Ctrl-C
    stops it, keeping and writing everything finished.  ``out`` is checked before any ride
    (:func:`check_out`); one that holds another spec's results is refused unless
    ``replace`` (:func:`check_results_are_ours`).
    """
    start = time.perf_counter()
    if workers is not None:
        execute.check_workers(workers, SpecError)
    check_out(out)
    cases = generate(spec)
    if not replace:  # refused before any ride
        check_results_are_ours(out, cases)
    summary, seconds = checked_probe(spec)
    # With --replace the old outputs are moved only once the spec has passed every check.
    replaced = check_results_are_ours(out, cases, True) if replace else None
    journal = Journal(out, required=[a.name for a in spec.axes])
    todo = [c for c in cases if c.case_id not in journal.ids]
    skipped = len(cases) - len(todo)
    workers = workers or execute.default_workers()
    size = batch or _batch_size(spec, len(todo), 1 if serial else workers, seconds)
    work = execute.batches(todo, size)
    payload = spec.payload()
    bar = None
    ran = 0

    def started():
        nonlocal bar
        bar = _progress(len(todo), progress)

    def sink(rows):
        nonlocal ran
        journal.append(rows)
        ran += len(rows)
        if bar is not None:
            bar.update(len(rows))

    interrupted = False
    with sigint_once(), _collector_passes_over_what_is_alive() as freeze:
        t_rides = time.perf_counter()
        try:
            if not work:
                pass
            elif serial:
                started()
                execute.serial(payload, work, sink)
            elif dask:
                execute.dask(payload, work, sink, dask, workers, started)
            else:
                execute.pool(payload, work, sink, workers, started)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            t_rides = time.perf_counter() - t_rides
            if bar is not None:
                bar.close()
        table = report.table(spec, cases, journal.rows())
        journal.close()
        freeze()
        summary = report.summarise(spec, table, len(cases))
        summary.update({'ran': ran, 'skipped_already_done': skipped,
                        'interrupted': interrupted, 'ride_seconds': t_rides,
                        'damaged_journal_lines': journal.damaged,
                        'batch_size': size, 'executor': 'serial' if serial else
                        (f'dask {dask}' if dask else f'pool x{workers}')})
        report.write_all(spec, table, summary, out)
    return CampaignResult(table, summary, out, ran, skipped, interrupted,
                          time.perf_counter() - start, t_rides, journal.damaged, replaced)


def find_case(spec: CampaignSpec, case_id: str) -> Case:
    for case in generate(spec):
        if case.case_id == case_id:
            return case
    raise SpecError(f'--rerun {case_id!r}: no case of this spec has that id (see the case_id '
                    'column of results.csv)')


def rerun(spec: CampaignSpec, case_id: str, out: str) -> dict:
    """Re-run one case with a recording to ``out`` (MCAP); return its summary.

    A controller's commands are taken from an in-process run first and replayed into the
    recording step by step, so the recorded ride is the campaign's ride to the bit.  A ride
    without a controller, which the campaign integrated in stretches, is recorded tick by
    tick: ``matches_campaign`` says its figures agree within 1e-6 (``ride.same_ride``).
    """
    from slide_sim.campaign.ride import flat_summary, same_ride
    from slide_sim.core.run import Event
    from slide_sim.core.units import stamp_ns
    from slide_sim.recording.headless import record_run
    case = find_case(spec, case_id)
    payload = spec.payload()
    params, settings = case_params(payload, case.varied)
    factory = load_controller(spec.controller) if spec.controller else None
    commands: list = []
    expected = run_case(params, spec.duration, spec.stop_on_arrival, factory, settings,
                        commands)
    events = [Event(stamp_ns(t), 'command', c) for t, c in commands]
    params = params.replace({'sim.duration': spec.duration,
                             'sim.stop_on_arrival': spec.stop_on_arrival,
                             'record.overwrite': False})  # --out is only ever a new file
    result = record_run(params, out, events=events, writer='slide_sim campaign --rerun')
    if result.recording_error:
        raise RuntimeError(result.recording_error)
    summary = flat_summary(result.run.summary())
    summary['matches_campaign'] = (summary == expected if factory is not None
                                   else same_ride(summary, expected))
    summary['case_id'] = case_id
    summary['out'] = result.path
    summary.update({f'param:{k}': v for k, v in case.varied.items()})
    return summary


def summary_json(result: CampaignResult) -> str:
    return json.dumps(result.summary, indent=2)



