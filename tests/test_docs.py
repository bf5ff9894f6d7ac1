"""The front page and the reference pages stay true: every link and figure they name exists, the
headline table is the one `training/compare.py` wrote, and the ten-line tour runs."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", ROOT / "training" / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_the_reference_pages_exist_one_per_layer():
    names = {p.name for p in (ROOT / "docs").glob("*.md")}
    assert {"dynamics.md", "simulator.md", "control.md", "environments.md", "training.md", "benchmarks.md"} <= names
    front = (ROOT / "README.md").read_text()
    for n in names:
        assert f"(docs/{n})" in front, f"the front page links docs/{n}"


def anchors(page: Path) -> set[str]:
    """The fragment ids GitHub gives a Markdown page's headings: lower case, spaces to hyphens, other
    punctuation but hyphens and underscores dropped, repeats numbered."""
    seen: dict[str, int] = {}
    out = set()
    for line in page.read_text().splitlines():
        m = re.match(r"#{1,6} (.*)", line)
        if not m:
            continue
        slug = re.sub(r"[^\w\- ]", "", m.group(1).strip().lower().replace("`", "")).replace(" ", "-")
        k = seen.get(slug, 0)
        seen[slug] = k + 1
        out.add(slug if k == 0 else f"{slug}-{k}")
    return out


def test_the_anchor_rule_is_githubs():
    assert anchors(ROOT / "README.md") >= {"speed-issue-11-from-one-run", "the-comparison-in-one-table"}


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_figure_and_heading_anchor_exists(page):
    text = page.read_text()
    targets = re.findall(r"\]\(([^)\s]+)\)", text)
    assert targets or page.name == "README.md" and page.parent.name == "training"
    for t in targets:
        if re.match(r"[a-z]+://", t):
            continue
        file, _, fragment = t.partition("#")
        path = (page.parent / file).resolve() if file else page
        assert path.exists(), f"{page.name} links {t}, which does not exist"
        if fragment and path.suffix == ".md":
            assert fragment in anchors(path), f"{page.name} links {t}: {path.name} has no such heading"


def test_the_headline_table_is_the_comparisons():
    """The front page's table is `compare.headline` of the committed comparison.json, row for row."""
    import sys

    sys.path.insert(0, str(ROOT / "training"))
    import compare

    report = json.loads((ROOT / "training" / "results" / "comparison.json").read_text())
    table = compare.headline(report)
    assert len(table.splitlines()) == 2 + sum(len(rows) for rows in report["results"].values())
    assert table in (ROOT / "README.md").read_text()


def test_the_tour_runs():
    front = (ROOT / "README.md").read_text()
    tour = front.split("## A ten-line tour", 1)[1].split("```python", 1)[1].split("```", 1)[0]
    assert len([line for line in tour.splitlines() if line.strip()]) <= 10
    scope: dict = {}
    exec(compile(tour, "README tour", "exec"), scope)
    assert scope["obs"] in scope["env"].observation_space
    assert scope["report"]["completed"] and scope["report"]["min_com_margin"] > 0
    assert scope["M"].shape == (32, 32) and np.allclose(scope["M"], scope["M"].T)
    scope["env"].close(), scope["venv"].close()


def test_the_two_commands_are_the_scripts():
    front = (ROOT / "README.md").read_text()
    block = front.split("## The two commands", 1)[1].split("```sh", 1)[1].split("```", 1)[0]
    commands = [line.split("#")[0].strip() for line in block.splitlines() if line.strip()]
    assert commands == ["bash scripts/main.sh", "bash scripts/test.sh"]
    assert "bash scripts/test.sh" in (ROOT / ".ci" / "run").read_text()


def test_the_training_page_shows_the_comparison_as_compare_wrote_it():
    table = (ROOT / "training" / "results" / "comparison.md").read_text().strip()
    assert table in (ROOT / "docs" / "training.md").read_text()
