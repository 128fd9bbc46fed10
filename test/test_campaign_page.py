"""The campaign report leads with what failed: verdicts, then plots, then the failing cases.

A small campaign on the default line (a 60 and a 150 kg rider, a head- and a tailwind) whose
150 kg cases fail the arrest device's mass rating.
"""

import csv

import pytest

from slide_sim import campaign
from slide_sim.campaign import plots, spec_criteria
from slide_sim.campaign.table import percent

SPEC = {'name': 'page', 'base': 'zipline', 'duration': 90.0, 'stop_on_arrival': False,
        'axes': {'body.mass': {'values': [60.0, 150.0]},
                 'resistance.wind_speed': {'values': [-4.0, 4.0]}}}


@pytest.fixture(scope='module')
def done(tmp_path_factory):
    out = tmp_path_factory.mktemp('page')
    spec = campaign.parse(SPEC)
    result = campaign.run(spec, str(out), serial=True)
    return spec, result, out


@pytest.mark.parametrize('passed, total, text', [
    (499, 500, '99.8 %'), (4999, 5000, '99.98 %'), (10, 10, '100.0 %'), (0, 7, '0.0 %'),
    (1, 1000, '0.1 %'), (1, 100000, '0.001 %'), (1, 3, '33.3 %')])
def test_percentages_are_as_measured_never_100_beside_a_failure(passed, total, text):
    assert percent(passed, total) == text


def test_the_page_opens_with_the_verdicts_and_ends_with_the_failing_cases(done):
    _, result, out = done
    page = (out / 'report.html').read_text()
    order = [page.index(h) for h in ('<h2>Verdict per criterion</h2>', '<h2>Envelope</h2>',
                                     '<h2>Margin maps</h2>', '<h2>Failing cases')]
    assert order == sorted(order)
    verdicts = page[order[0]:order[1]]
    # The failing criteria first, each with its count and the worst case's margin.
    assert verdicts.index('arrest_rider_mass') < verdicts.index('stays_on_line')
    failing = int((~result.table['arrest_rider_mass']).sum())
    assert f'<b>{failing}</b> of {len(result.table)}' in verdicts
    assert '-20 kg' in verdicts  # 150 kg against the 130 kg rating, in the limit's unit


def test_the_envelope_draws_design_figures_not_the_energy_drift(done):
    spec, result, _ = done
    figures = plots.plotted_figures(spec, result.table)
    assert 'energy_drift_rel' not in figures
    assert 'anchor_peak_force_n' in figures and 'devices.arrest.max_stroke_m' in figures
    assert 'devices.arrest.entry_speed_kmh' in figures
    rules = {r.name: r for r in spec_criteria.from_payload(spec.criteria)}
    # "0 <= landing_rest_time_s" asks that the rider come to rest: no line at 0 s on a plot.
    assert plots._existence(rules['comes_to_rest_in_landing_zone'])
    assert not plots._existence(rules['arrest_rider_mass'])


def test_failures_csv_says_where_and_when_each_failing_rider_stopped(done):
    _, result, out = done
    rows = list(csv.DictReader(open(out / 'failures.csv', encoding='utf-8')))
    assert rows and all(r['stopped_at_m'] for r in rows)
    table = result.table.set_index('case_id')
    for r in rows:
        expected = table.loc[r['case_id'], 'rest_position_m']
        if expected != expected:  # never at rest: where the run ended
            expected = table.loc[r['case_id'], 'final_position_m']
        assert float(r['stopped_at_m']) == pytest.approx(expected, rel=1e-3)
