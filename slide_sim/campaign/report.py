"""The outputs of a campaign, written into its folder: the table, the plots and the page.

The table and the failures (:mod:`slide_sim.campaign.table`), the envelope and the pass/fail
maps (:mod:`slide_sim.campaign.plots`), with a ``wind_limit:`` section ``wind_limits.csv``
and ``wind_limits.png`` (:mod:`slide_sim.campaign.wind_limit`): the largest mean wind per
direction that every rider passes; ``summary.json``; and ``report.html``
(:mod:`slide_sim.campaign.page`), all of it in one page.  Each file is written to a
temporary name and renamed when complete.
"""

import datetime
import json
import os
import shutil

from slide_sim.campaign import wind_limit
from slide_sim.campaign.labels import figure_label, param_label  # noqa: F401 (re-exported)
from slide_sim.campaign.page import write_html
from slide_sim.campaign.plots import (  # noqa: F401 (re-exported)
    _figures,
    draw_plots,
    plot_envelope,
    plot_pass_map,
    plotted_figures,
)
from slide_sim.campaign.store import replace_atomically
from slide_sim.campaign.table import FAILURES, failures, summarise, table, write_failures  # noqa: F401 (re-exported)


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
