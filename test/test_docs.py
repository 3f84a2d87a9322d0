"""The README stays a front page, the docs site is whole, and nothing cites a document a
reader of the repository cannot open.

``mkdocs build --strict`` itself runs in CI (.ci/run); these checks take milliseconds.
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import yaml

from trackvib_ros.cli.main import VERBS

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from bench.docs_hook import MARKER, results_table  # noqa: E402
from bench.harness import Row  # noqa: E402

# a specification or tracker entry outside the repository ("the brief", "issue 20")
OUTSIDE = re.compile(r"\bbrief\b|\bissue[- ]?\d+", re.IGNORECASE)


def readme() -> str:
    return (ROOT / "README.md").read_text(encoding="utf-8")


def nav_pages() -> list[str]:
    # mkdocs.yml carries a !!python/name tag (the mermaid fence): load it as plain data
    class Loader(yaml.SafeLoader):
        pass
    Loader.add_multi_constructor("tag:yaml.org,2002:python/", lambda *a: None)
    config = yaml.load((ROOT / "mkdocs.yml").read_text(), Loader=Loader)
    return [next(iter(item.values())) for item in config["nav"]]


def code_blocks(text: str) -> list[str]:
    """The bodies of the fenced code blocks without an info string (plain command blocks)."""
    out, body, info = [], None, ""
    for line in text.splitlines():
        if line.startswith("```") and body is None:
            body, info = [], line[3:].strip()
        elif line.startswith("```"):
            if not info:
                out.append("\n".join(body))
            body = None
        elif body is not None:
            body.append(line)
    return out


def test_the_readme_is_a_front_page_with_the_two_commands_and_every_verb():
    text = readme()
    assert len(text.splitlines()) < 250
    blocks = code_blocks(text)
    assert "scripts/test.sh" in blocks and "scripts/demo.sh" in blocks   # alone in a block
    for verb in VERBS:
        assert f"`trackvib {verb}" in text or f"trackvib {verb}`" in text, verb
    for link in re.findall(r"\]\(((?:docs/)?[\w/.-]+\.(?:md|png))\)", text):
        assert (ROOT / link).is_file(), link


def test_every_page_is_in_the_nav_and_every_nav_entry_exists():
    pages = nav_pages()
    assert all((ROOT / "docs" / p).is_file() for p in pages), pages
    generated = {"fault_table.md"}                          # quoted by robustness.md
    on_disk = {p.name for p in (ROOT / "docs").glob("*.md")} - generated
    assert on_disk <= set(pages), on_disk - set(pages)


def test_the_benchmark_page_is_generated_from_the_last_run():
    page = (ROOT / "docs" / "benchmarks.md").read_text()
    assert MARKER in page
    run = json.loads((ROOT / "bench" / "results" / "latest.json").read_text())
    table = results_table()
    assert run["meta"]["date"] in table
    assert len([l for l in table.splitlines() if l.startswith("| ")]) == len(run["rows"]) + 1
    for row in run["rows"]:
        assert f"| {row['bench']} | {row['case']} |" in table


def test_an_interleaved_row_reads_back_with_its_spread(tmp_path):
    # the page is made from the JSON, not from the runner's rows: a row measured in pairs
    # keeps its median and spread there (the hook once failed on such a row)
    rows = [Row("wait", "a case", 2.0, "s", "a baseline", 4.0, ratios=(0.4, 0.5, 0.6)),
            Row("spectral", "no pairs", 3.0, "Msamples/s", "welch", 1.5)]
    path = tmp_path / "latest.json"
    path.write_text(json.dumps({"meta": {"date": "D", "machine": "M", "mode": "full"},
                                "rows": [r.as_dict() for r in rows]}))
    assert [Row.from_dict(r) for r in json.loads(path.read_text())["rows"]] == rows
    table = results_table(path)
    assert "| x0.50 (median; 0.40-0.60 over 3 pairs) |" in table
    assert "| x2.00 |" in table


def test_nothing_cites_a_document_outside_the_repository():
    files = [ROOT / "README.md", ROOT / "CONTRIBUTING.md", ROOT / "mkdocs.yml",
             *(ROOT / "docs").glob("*.md"), *(ROOT / "trackvib_ros").rglob("*.py"),
             *(ROOT / "bench").glob("*.py"), *(ROOT / "config").rglob("*.yaml"),
             *(ROOT / "test").rglob("*.py"), *(ROOT / "scripts").glob("*")]
    hits = []
    for f in files:
        if not f.is_file() or f == Path(__file__):
            continue
        for n, line in enumerate(f.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if OUTSIDE.search(line):
                hits.append(f"{f.relative_to(ROOT)}:{n}: {line.strip()[:100]}")
    assert not hits, "\n".join(hits)
