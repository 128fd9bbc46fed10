"""Design campaigns: a rider envelope over weather, riders and failures, judged by criteria.

    from slide_sim import campaign

    spec = campaign.load('config/campaigns/paper_envelope.yaml')
    result = campaign.run(spec, 'out/paper')            # local pool on every core
    result = campaign.run(spec, 'out/paper', dask='local')   # or dask='tcp://host:8786'
    result.table            # pandas: one row per case
    result.summary          # pass rates, worst case per criterion
    worst = result.summary['criteria']['stays_on_line']['worst']   # None: every case passes
    campaign.rerun(spec, worst['case_id'], 'worst.mcap')

The same from the shell: ``slide_sim campaign SPEC.yaml --out DIR``.  See the README,
"Design campaigns", and the modules: spec (the format), cases (grids, draws, hashes), ride (one
case), criteria (the spec's criteria, over slide_sim.core.criteria), execute (serial, pool,
Dask), store (the durable journal), report (tables, plots, HTML), wind_limit (per wind
direction, the largest mean wind every rider passes: a spec's ``wind_limit:`` section).
"""

from slide_sim.campaign.errors import SpecError
from slide_sim.campaign.runner import CampaignResult, find_case, rerun, run
from slide_sim.campaign.spec import CampaignSpec, load, parse
from slide_sim.core.criteria import LIBRARY as CRITERIA
from slide_sim.core.criteria import Criterion

__all__ = ['CRITERIA', 'CampaignResult', 'CampaignSpec', 'Criterion', 'SpecError',
           'find_case', 'load', 'parse', 'rerun', 'run']
