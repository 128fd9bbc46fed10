"""docs/parameters.md lists every parameter of SPECS as the code declares it.

The page is written by ``python -m slide_sim.cli.params_doc``; these tests fail when the code's
table and the page part (a parameter added, removed, renamed, or a default, unit, range or
liveness changed) until the page is written again. The rows are also read back on their own,
so a generator that dropped or garbled a parameter would fail here too.
"""

import os

from slide_sim.cli import params_doc
from slide_sim.core.params import SPEC_BY_NAME, SPECS

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAGE = os.path.join(REPO, 'docs', 'parameters.md')
FIX = 'run `python -m slide_sim.cli.params_doc` from the repository root to write it again'


def page_text() -> str:
    with open(PAGE, encoding='utf-8') as page:
        return page.read()


def rows(text: str) -> dict[str, list[str]]:
    """Read the table rows by parameter name: the cells after the name, unescaped."""
    found = {}
    for line in text.split('\n'):
        if line.startswith('| `'):
            cells = [c.strip() for c in line.strip().strip('|').split(' | ')]
            cells = [c.replace('\\|', '|').replace('\\*', '*').replace('\\<', '<') for c in cells]
            name = cells[0].strip('`')
            assert name not in found, f'{name} listed twice'
            found[name] = cells[1:]
    return found


def test_the_page_matches_the_table():
    text, expected = page_text(), params_doc.render()
    if text != expected:
        have, want = text.split('\n'), expected.split('\n')
        first = next((i for i, (a, b) in enumerate(zip(have, want, strict=False)) if a != b),
                     min(len(have), len(want)))
        line = have[first] if first < len(have) else '(end of page)'
        should = want[first] if first < len(want) else '(end of page)'
        raise AssertionError(f'docs/parameters.md line {first + 1} is\n  {line}\nbut the code '
                             f'says\n  {should}\n{FIX}')


def test_every_parameter_has_its_row_and_no_other():
    listed = rows(page_text())
    assert sorted(listed) == sorted(s.name for s in SPECS), FIX
    for spec in SPECS:
        default, unit, allowed, live, group, meaning = listed[spec.name]
        shown = default.strip('`')
        if isinstance(spec.default, bool):
            assert shown == str(spec.default).lower(), spec.name
        elif isinstance(spec.default, (int, float)):
            assert float(shown) == spec.default, spec.name
        else:
            assert shown == (spec.default or '(empty)'), spec.name
        assert (unit, live, group, meaning) == (
            spec.unit, 'yes' if spec.live else 'no', spec.group, spec.description), spec.name
        if spec.choices:
            assert allowed == ', '.join(f'`{c}`' for c in spec.choices), spec.name
        elif spec.low is not None and spec.high is not None:
            low, high = allowed.split('[' if not spec.low_open else '(')[-1][:-1].split(', ')
            assert (float(low), float(high)) == (spec.low, spec.high), spec.name


def test_the_count_and_the_sections():
    text = page_text()
    assert f'{len(SPECS)} parameters.' in text
    for prefix in {s.name.split('.')[0] for s in SPECS}:
        assert f'\n## {prefix}\n' in text, prefix


def test_check_says_when_a_page_differs(tmp_path, capsys):
    out = tmp_path / 'parameters.md'
    assert params_doc.main([str(out)]) == 0
    assert out.read_text(encoding='utf-8') == params_doc.render()
    assert params_doc.main([str(out), '--check']) == 0
    row = f'| `body.mass` | {params_doc.default_text(SPEC_BY_NAME["body.mass"])} |'
    text = out.read_text(encoding='utf-8')
    assert row in text
    out.write_text(text.replace(row, '| `body.mass` | `-1` |'))
    assert params_doc.main([str(out), '--check']) == 1
    assert 'differs from SPECS' in capsys.readouterr().err
    assert params_doc.main([str(tmp_path / 'missing.md'), '--check']) == 2
    assert params_doc.main([str(tmp_path / 'no' / 'such' / 'parameters.md')]) == 2
    assert [p.name for p in tmp_path.iterdir()] == ['parameters.md']  # no temporary left
