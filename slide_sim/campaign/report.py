"""The outputs of a campaign, written into its folder: the table, the plots and the page.

The table and the failures (:mod:`slide_sim.campaign.table`), the envelope and the pass/fail
maps (:mod:`slide_sim.campaign.plots`), with a ``wind_limit:`` section ``wind_limits.csv``
and ``wind_limits.png`` (:mod:`slide_sim.campaign.wind_limit`): the largest mean wind per
direction that every rider passes; ``summary.json``; and ``report.html``
(:mod:`slide_sim.campaign.page`), all of it in one page.  Each file is written to a
temporary name and renamed when complete; the pass/fail map is drawn in a forked child while
this process draws the envelope.
"""

import datetime
import json
import multiprocessing
import os
import shutil
import signal
import sys
import threading

from slide_sim.campaign import dispatch_limit, wind_limit
from slide_sim.campaign.labels import figure_label, param_label  # noqa: F401 (re-exported)
from slide_sim.campaign.page import write_html
from slide_sim.campaign.plots import (  # noqa: F401 (re-exported)
    _figures,
    plot_envelope,
    plot_pass_map,
    plotted_figures,
)
from slide_sim.campaign.store import replace_atomically
from slide_sim.campaign.table import FAILURES, failures, summarise, table, write_failures  # noqa: F401 (re-exported)

MAP_CHILD_TIMEOUT = 600.0  # s; a map child that takes longer is stopped, the map drawn here


def _can_fork() -> bool:
    """Whether a child can be forked safely: fork exists and no other thread runs.

    A thread that held a lock at the fork (an import, logging, a Dask client's) would leave
    the child waiting on it for ever.
    """
    return ('fork' in multiprocessing.get_all_start_methods()
            and threading.active_count() == 1)


def _map_child(spec, df, path) -> None:
    """Draw the map in a forked child; its exit code says how (0 drawn, 3 nothing to draw)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides what a Ctrl-C stops
    try:
        code = 0 if plot_pass_map(spec, df, path) else 3
    except BaseException:  # the parent draws it again and reports the error its own way
        code = 1
    os._exit(code)


def draw_plots(spec, df, out: str) -> list[str]:
    """Draw the envelope and the pass/fail map into ``out``; return the paths drawn.

    Each takes about a second here (matplotlib's layout and text), a fifth of the shipped
    108-case campaign's command. Where :func:`_can_fork`, the map is drawn in a child process
    while this one draws the envelope: the same bytes. A child that fails, dies or outlasts
    ``MAP_CHILD_TIMEOUT`` leaves the map to this process, which draws it as it would have
    (an error included).
    """
    envelope, pass_map = (os.path.join(out, n) for n in ('envelope.png', 'pass_map.png'))
    child = None
    if _can_fork():
        sys.stdout.flush()  # the child must not write this process's buffered output again
        sys.stderr.flush()
        child = multiprocessing.get_context('fork').Process(
            target=_map_child, args=(spec, df, pass_map), daemon=True)
        child.start()
    images = [envelope] if plot_envelope(spec, df, envelope) else []
    mapped = None
    if child is not None:
        child.join(MAP_CHILD_TIMEOUT)
        if child.is_alive():
            child.kill()
            child.join()
        mapped = {0: True, 3: False}.get(child.exitcode)
    if mapped is None:
        mapped = plot_pass_map(spec, df, pass_map)
    return images + ([pass_map] if mapped else [])


def write_all(spec, df, summary: dict, out: str) -> None:
    """Write the tables, the failures, the summary, the plots and the report into ``out``."""
    os.makedirs(out, exist_ok=True)
    replace_atomically(os.path.join(out, 'results.parquet'),
                       lambda p: df.to_parquet(p, index=False, engine='pyarrow'))
    replace_atomically(os.path.join(out, 'results.csv'),
                       lambda p: df.to_csv(p, index=False, float_format='%.17g'))
    records = failures(spec, df)
    write_failures(spec, records, os.path.join(out, FAILURES))
    images = draw_plots(spec, df, out)
    summary['outputs'] = ['results.parquet', 'results.csv', FAILURES, 'summary.json',
                          'report.html', *(os.path.basename(p) for p in images)]
    wind_image = None
    found = wind_limit.of_campaign(spec, df)
    if found:
        summary['wind_limit'] = wind_limit.summary(spec, found)
        wind_limit.write_csv(found, os.path.join(out, wind_limit.CSV))
        summary['outputs'].append(wind_limit.CSV)
        if wind_limit.plot(spec, found, os.path.join(out, wind_limit.PNG)):
            wind_image = os.path.join(out, wind_limit.PNG)
            summary['outputs'].append(wind_limit.PNG)
    dispatch = dispatch_limit.of_campaign(spec, df)
    if dispatch:
        summary['dispatch'] = dispatch
    _move_stale(out, summary)
    replace_atomically(os.path.join(out, 'summary.json'),
                       lambda p: open(p, 'w', encoding='utf-8').write(
                           json.dumps(summary, indent=2, default=_plain) + '\n'))
    write_html(spec, summary, images, records, os.path.join(out, 'report.html'), wind_image)


# Outputs a run writes only when it has them: an earlier run's copy would sit beside this
# run's report as if it were this run's (a spec resumed without its wind_limit section).
OPTIONAL_OUTPUTS = ('envelope.png', 'pass_map.png', wind_limit.CSV, wind_limit.PNG)


def _move_stale(out: str, summary: dict) -> None:
    """Move an earlier run's optional outputs this run did not write into ``out/stale-<time>``.

    Nothing is deleted; ``summary['stale_outputs']`` says where they went.
    """
    stale = [n for n in OPTIONAL_OUTPUTS
             if n not in summary['outputs'] and os.path.exists(os.path.join(out, n))]
    if not stale:
        return
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime('%Y%m%d-%H%M%S')
    aside = os.path.join(out, f'stale-{stamp}')
    os.makedirs(aside, exist_ok=True)
    for name in stale:
        shutil.move(os.path.join(out, name), os.path.join(aside, name))
    summary['stale_outputs'] = {'moved_to': aside, 'files': stale}


def _plain(value):
    if hasattr(value, 'item'):
        return value.item()
    raise TypeError(type(value).__name__)
