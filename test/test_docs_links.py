"""Every relative link of the README and docs/*.md points at a file and a heading that exist.

Links are Markdown's ``[text](target)`` and ``![alt](target)``; a target is a path relative to
the page, optionally with ``#anchor``, which must be a heading of that page as GitHub names
its anchors (lower case, punctuation dropped, spaces as hyphens). Links to other sites and
text inside code blocks and code spans are not checked.
"""

import glob
import os
import re

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAGES = sorted([os.path.join(REPO, 'README.md')] + glob.glob(os.path.join(REPO, 'docs', '*.md')))

LINK = re.compile(r'!?\[[^\]]*\]\(([^)\s]+)\)')
HEADING = re.compile(r'^#{1,6}\s+(.*?)\s*#*\s*$')
FENCE = re.compile(r'^\s*(```|~~~)')


def prose_lines(text: str) -> list[str]:
    """Return the lines of a page outside fenced and indented code blocks."""
    lines, fenced = [], False
    for line in text.split('\n'):
        if FENCE.match(line):
            fenced = not fenced
            continue
        if fenced or line.startswith('    ') and not line.lstrip().startswith(('*', '-', '|')):
            continue
        lines.append(line)
    return lines


def anchor(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r'\[([^\]]*)\]\([^)]*\)', r'\1', heading).strip().lower()
    text = re.sub(r'[^\w\- ]', '', text)
    return text.replace(' ', '-')


def anchors_of(path: str) -> set[str]:
    """Every heading anchor of a page, duplicates numbered as GitHub numbers them."""
    found, seen = set(), {}
    for line in prose_lines(open(path, encoding='utf-8').read()):
        match = HEADING.match(line)
        if match:
            name = anchor(match.group(1))
            count = seen.get(name, 0)
            seen[name] = count + 1
            found.add(name if count == 0 else f'{name}-{count}')
    return found


def bad_links(path: str) -> list[str]:
    """Each relative link of a page whose file or heading does not exist, as 'target: why'."""
    bad = []
    for line in prose_lines(open(path, encoding='utf-8').read()):
        for target in LINK.findall(re.sub(r'`[^`]*`', '', line)):
            if re.match(r'^[a-z][a-z0-9+.-]*:', target):
                continue  # another site (https:, mailto:)
            file_part, _, fragment = target.partition('#')
            linked = (os.path.normpath(os.path.join(os.path.dirname(path), file_part))
                      if file_part else path)
            if not os.path.exists(linked):
                bad.append(f'{target}: no file {os.path.relpath(linked, REPO)}')
            elif fragment and linked.endswith('.md') and fragment not in anchors_of(linked):
                bad.append(f'{target}: no heading #{fragment} in {os.path.relpath(linked, REPO)}')
    return bad


def test_the_pages_are_there():
    names = {os.path.relpath(p, REPO) for p in PAGES}
    assert {'README.md', 'docs/model.md', 'docs/parameters.md'} <= names


@pytest.mark.parametrize('page', PAGES, ids=lambda p: os.path.relpath(p, REPO))
def test_every_relative_link_resolves(page):
    assert bad_links(page) == []


def test_a_broken_link_and_a_missing_heading_are_found(tmp_path):
    (tmp_path / 'other.md').write_text('# Other page\n\n## A `code` heading (here)\n')
    page = tmp_path / 'page.md'
    page.write_text('[ok](other.md#a-code-heading-here) [gone](missing.md) '
                    '[no heading](other.md#nowhere) ![img](pic.png) [web](https://x.org/a)\n'
                    '`[in code](nothing.md)`\n\n    [indented code](nothing.md)\n')
    assert bad_links(str(page)) == [
        'missing.md: no file ' + os.path.relpath(str(tmp_path / 'missing.md'), REPO),
        'other.md#nowhere: no heading #nowhere in '
        + os.path.relpath(str(tmp_path / 'other.md'), REPO),
        'pic.png: no file ' + os.path.relpath(str(tmp_path / 'pic.png'), REPO),
    ]
