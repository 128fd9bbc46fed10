"""Campaigns over the end of the line: device figures are columns, and the EAD campaign runs.

The shipped ``ead_envelope`` asks a designer's question: with the primary brake
(the arrest device) failed, does the EAD catch every rider? Checked here on a few cases
against single runs of the core, and for the physics the campaign must show: no rider reaches
the end stop, and the EAD is what stopped those that came to it.
"""

import os

from conftest import REPO, scenario
import pandas as pd
import yaml

from slide_sim import campaign
from slide_sim.campaign.ride import flat_summary, run_case
from slide_sim.core.run import Run

SPEC = os.path.join(REPO, 'config', 'campaigns', 'ead_envelope.yaml')


def test_nested_summary_figures_become_dotted_columns():
    params = scenario('zipline_arrest_failed')
    row = run_case(params, 60.0, False)
    nested = Run(params.replace({'sim.duration': 60.0})).run_to_end().summary()
    assert row == flat_summary(nested)
    assert row['devices.ead.max_stroke_m'] == nested['devices']['ead']['max_stroke_m'] > 0.0
    # The line's own verdicts stay out of a campaign row: the spec's criteria judge it.
    assert 'criteria.ead_stroke.pass' not in row and 'criteria_pass' not in row
    assert nested['criteria']['ead_stroke']['pass']
    assert not any(isinstance(v, dict) for v in row.values())


def test_the_shipped_ead_campaign_catches_every_rider(tmp_path):
    doc = yaml.safe_load(open(SPEC, encoding='utf-8'))
    # A corner of the envelope, to keep CI short: the lightest and heaviest in calm air.
    doc['axes'] = {'body.mass': {'values': [40.0, 150.0]},
                   'resistance.wind_speed': {'values': [0.0]}}
    path = tmp_path / 'corner.yaml'
    path.write_text(yaml.safe_dump(doc))
    campaign.run(campaign.load(str(path)), str(tmp_path / 'out'), serial=True)
    table = pd.read_parquet(tmp_path / 'out' / 'results.parquet')
    assert len(table) == 2
    # Nobody reaches the end stop: the EAD (or the line's trough) stops every rider.
    assert table['end_stop_impact_speed_kmh'].isna().all()
    assert table['end_stop_impact'].all() and table['ead_caught'].all()
    heavy = table[table['body.mass'] == 150.0].iloc[0]
    assert heavy['devices.ead.max_stroke_m'] > 0.0  # the heavy rider reached the EAD
