"""What a campaign report shows: each criterion's verdict, the failing cases, plots.

A small campaign over the default line: a 60 kg and a 150 kg rider in two winds.  The 150 kg
rider is outside the arrest device's illustrative mass rating (20-130 kg), so every such case
fails ``arrest_rider_mass`` and nothing else decides it; the report must name those cases.
"""

import csv
import json

import pytest
import yaml

from slide_sim import campaign
from slide_sim.campaign import report

SPEC = {'name': 'corner', 'base': 'zipline', 'duration': 60.0, 'stop_on_arrival': False,
        'axes': {'body.mass': {'values': [60.0, 150.0]},
                 'resistance.wind_speed': {'values': [-4.0, 4.0]}}}


@pytest.fixture(scope='module')
def done(tmp_path_factory):
    out = tmp_path_factory.mktemp('corner')
    spec = campaign.parse(SPEC)
    result = campaign.run(spec, str(out), serial=True)
    return spec, result, out


def test_omitted_criteria_are_the_lines_own(done):
    spec, result, _ = done
    from slide_sim.core import criteria as crit
    from slide_sim.core.params import Params
    from slide_sim.core.params_file import load_params_file
    from slide_sim.core.scenarios import resolve
    line = [c.name for c in crit.line_criteria(Params(load_params_file(resolve('zipline'))))]
    assert list(spec.criteria) == line
    assert 'arrest_rider_mass' in line and 'stays_on_line' in line


def test_summary_names_a_worst_case_only_where_a_case_fails(done):
    _, result, out = done
    s = json.loads((out / 'summary.json').read_text())
    mass = s['criteria']['arrest_rider_mass']
    assert mass['failed'] == 2 and mass['worst']['params']['body.mass'] == 150.0
    assert mass['worst']['value'] == 150.0 and mass['worst']['excess'] == pytest.approx(20.0)
    on_line = s['criteria']['stays_on_line']
    assert on_line['failed'] == 0 and on_line['worst'] is None
    assert on_line['verdict'] == 'all pass'


def test_failures_are_listed_with_their_rerun_command(done):
    _, result, out = done
    rows = list(csv.DictReader(open(out / 'failures.csv', encoding='utf-8')))
    failing = set(result.table.loc[~result.table['passed'], 'case_id'])
    assert {r['case_id'] for r in rows} == failing and failing
    heavy = [r for r in rows if r['criterion'] == 'arrest_rider_mass']
    assert {float(r['body.mass']) for r in heavy} == {150.0}
    assert all(r['rerun'] == f'slide_sim campaign corner --rerun {r["case_id"]} --out '
               f'{r["case_id"]}.mcap' for r in rows)
    page = (out / 'report.html').read_text()
    for case_id in failing:
        assert case_id in page
    assert 'Failing cases' in page and 'arrest_rider_mass' in page


def test_the_envelope_plots_the_criteria_figures_and_maps_each_criterion(done):
    spec, result, out = done
    figures = report.plotted_figures(spec, result.table)
    # Default: the figures the criteria judge, those that are numbers (not the dropped ones).
    assert 'devices.arrest.entry_speed_kmh' in figures and 'rider_peak_acceleration_g' in figures
    assert 'passed_support.speed_kmh' in figures or result.table[
        'passed_support.speed_kmh'].isna().all()
    assert (out / 'envelope.png').stat().st_size > 20_000
    assert (out / 'pass_map.png').stat().st_size > 20_000
    # A figure of your choice, by its column name.
    chosen = campaign.parse({**SPEC, 'report': {'figures': ['max_tension_n']}})
    assert report.plotted_figures(chosen, result.table) == ['max_tension_n']
    # An axis is a column too; a column that is no number is named under the title.
    chosen = campaign.parse({**SPEC, 'report': {'figures': [
        'max_tension_n', 'resistance.wind_speed', 'devices.arrest.mount']}})
    assert report._figures(chosen, result.table) == (
        ['max_tension_n', 'resistance.wind_speed'], ['devices.arrest.mount is not a number'])


def _draw(spec, df, out, monkeypatch, fork=True, child_fails=False):
    """Draw both plots into ``out``; return (paths, bytes of each, pids that drew the map)."""
    import os
    parent = os.getpid()
    pids = out / 'pids'
    draw = report.plot_pass_map

    def recorded(spec_, df_, path):
        with open(pids, 'a', encoding='utf-8') as stream:
            stream.write(f'{os.getpid()}\n')
        if child_fails and os.getpid() != parent:
            raise MemoryError('the child gave up')
        return draw(spec_, df_, path)
    monkeypatch.setattr(report, 'plot_pass_map', recorded)
    monkeypatch.setattr(report, '_can_fork', lambda: fork)
    out.mkdir()
    paths = report.draw_plots(spec, df, str(out))
    drawers = [int(v) for v in pids.read_text().split()]
    return ([os.path.basename(p) for p in paths],
            {n: (out / n).read_bytes() for n in ('envelope.png', 'pass_map.png')},
            ['child' if pid != parent else 'this' for pid in drawers])


def test_the_map_drawn_in_a_child_is_the_one_drawn_here_and_a_failed_child_costs_no_map(
        done, tmp_path, monkeypatch):
    spec, result, _ = done
    names, here, who = _draw(spec, result.table, tmp_path / 'here', monkeypatch, fork=False)
    assert names == ['envelope.png', 'pass_map.png'] and who == ['this']
    names, forked, who = _draw(spec, result.table, tmp_path / 'forked', monkeypatch)
    assert names == ['envelope.png', 'pass_map.png'] and who == ['child']
    assert forked == here  # the same bytes, both images
    names, again, who = _draw(spec, result.table, tmp_path / 'failed', monkeypatch,
                              child_fails=True)
    assert names == ['envelope.png', 'pass_map.png'] and who == ['child', 'this']
    assert again == here


def test_report_labels_carry_units_and_the_wind_convention():
    assert report.figure_label('devices.arrest.entry_speed_kmh').startswith(
        'devices.arrest.entry_speed_kmh [km/h]')
    assert 'trolley + rider' in report.figure_label('max_speed_kmh')
    assert 'trolley + rider' not in report.figure_label('rider_max_speed_kmh')
    assert report.figure_label('rider_peak_acceleration_g').endswith('[g]')
    assert 'tailwind' in report.param_label('resistance.wind_speed')
    assert report.param_label('body.mass') == 'body.mass [kg]'


def test_spec_stop_at_position_and_reserved_names(tmp_path):
    spec = campaign.parse({**SPEC, 'stop_at_position': 400.0,
                           'axes': {'body.mass': {'values': [80.0]}}})
    result = campaign.run(spec, str(tmp_path / 'stop'), serial=True)
    row = result.table.iloc[0]
    assert row['stop_reason'] == 'position' and 400.0 <= row['final_position_m'] < 401.0
    for name in ('passed', 'error', 'case_id'):
        with pytest.raises(campaign.SpecError, match='column'):
            campaign.parse({**SPEC, 'criteria': {name: {'figure': 'max_speed_kmh', 'max': 1.0}}})
    # Refused with the spec, before any ride (the probe ride checks the names again).
    with pytest.raises(campaign.SpecError, match='is a figure'):
        campaign.parse(
            {**SPEC, 'criteria': {'max_speed_kmh': {'figure': 'max_speed_kmh', 'max': 100.0}}})


def test_shipped_campaign_specs_parse(repo):
    for name in ('paper_envelope', 'controller_envelope', 'ead_envelope'):
        spec = campaign.load(name)
        assert spec.criteria, name
    ead = campaign.load('ead_envelope')
    assert 'ead_caught' in ead.criteria and 'comes_to_rest_in_landing_zone' in ead.criteria
    assert yaml.safe_load(open(f'{repo}/config/campaigns/controller_envelope.yaml'))[
        'base'] == 'zipline_controlled'
