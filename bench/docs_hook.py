"""MkDocs hook: the benchmark table of docs/benchmarks.md, generated at build time.

``mkdocs build`` (mkdocs.yml ``hooks:``) replaces the line ``<!-- bench-results -->`` of
docs/benchmarks.md with the table that ``bench.run.markdown`` makes of the last full run,
``bench/results/latest.json`` (written by ``make bench``), so the page shows that run and
nothing pasted. Also ``python bench/docs_hook.py``: the table on stdout.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results" / "latest.json"
MARKER = "<!-- bench-results -->"

if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
from bench.harness import Row  # noqa: E402
from bench.run import markdown  # noqa: E402  (the runner's own table writer)


def results_table(path: Path = RESULTS) -> str:
    """The markdown table of the run in ``path`` (the runner's format, with its date)."""
    data = json.loads(path.read_text())
    return markdown([Row.from_dict(r) for r in data["rows"]], data["meta"])


def on_page_markdown(markdown_text: str, page, config, files) -> str:
    """MkDocs event: fill the marker of benchmarks.md; any other page unchanged."""
    if page.file.src_uri != "benchmarks.md":
        return markdown_text
    if MARKER not in markdown_text:
        raise ValueError(f"docs/benchmarks.md has no {MARKER} line for the results table")
    return markdown_text.replace(MARKER, results_table())


if __name__ == "__main__":
    print(results_table())
