"""Design search: choose a line's parameters so that every case of an envelope passes.

    from slide_sim import design

    spec = design.load('config/designs/arrest.yaml')    # or the shipped name 'arrest'
    result = design.run(spec, 'out/arrest')              # pymoo's NSGA-II over campaigns
    summary = design.write_all(result)                   # front, design.yaml, its campaign

The same from the shell: ``slide_sim design SPEC.yaml --out DIR``; docs/design.md. Modules:
spec (the format), evaluate (a design's cases and verdict), search (the optimiser's loop and
the journal), outputs (the files).
"""

from slide_sim.campaign.errors import SpecError
from slide_sim.design.outputs import write_all
from slide_sim.design.search import SearchResult, choose, front, run
from slide_sim.design.spec import DesignSpec, load, parse

__all__ = ['DesignSpec', 'SearchResult', 'SpecError', 'choose', 'front', 'load', 'parse', 'run',
           'write_all']
