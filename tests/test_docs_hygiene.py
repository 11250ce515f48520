"""Reference text describes the project as it is: no history, no machine of its own.

The docs, the README, the scripts and the tests say what the code does today. What changed and
when, with the measurements before and after, lives in ``CHANGELOG.md`` (not scanned here).
So these files carry no issue numbers, no commit hashes, no clock times or dates, no words for
the people or sessions that wrote them, and no paths of one machine (its temporary folder, its
work folder, its virtual environment). Each pattern below is written to miss legitimate text:
SVG colours (``"#000"``), UUIDs, the upstream commits that ``tests/data/real/SOURCES.md`` pins
its files to (other repositories' history, not ours), relative ``.venv/bin`` commands of the
quick start, notebook cell ids. The reproduction report keeps its "at commit" stamp: generated
files name the code that made them.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SUFFIXES = {".md", ".py", ".toml", ".sh", ".txt", ".cfg", ".ini", ".yaml", ".yml", ".ipynb"}
MONTHS = ("January|February|March|April|May|June|July|August|September|October|November|"
          "December")

PATTERNS = {
    "issue number": re.compile(r"\bissues?\s+#?\d+\b|(?<![\w&\"'=#/])#[1-9]\d{0,2}\b",
                               re.IGNORECASE),
    # a short hash: 7-12 hex digits with a digit and a letter, not inside a UUID or longer hex
    "commit hash": re.compile(r"(?<![\w-])(?=[0-9a-f]*\d)(?=[0-9a-f]*[a-f])[0-9a-f]{7,12}"
                              r"(?![\w-])"),
    "clock time": re.compile(r"\b\d{1,2}:\d{2}(?:\s*-\s*\d{1,2}:\d{2})?\s*UTC\b"),
    "date": re.compile(rf"\b\d{{1,2}} (?:{MONTHS})\b|\b(?:{MONTHS}) \d{{1,2}}\b"
                       r"|\b20\d\d-\d\d-\d\d\b"),
    "session or team word": re.compile(
        r"\bsessions?\b|\bthe lead\b|\blead's\b|\bhelpers?\s+[\"'][a-z]|\bengineers?\b"
        r"|\bteam of (?:engineers|developers|people|helpers|agents|us)\b"
        r"|\b(?:this|that|the|previous|next) wave\b|\bwave's\b",
        re.IGNORECASE),
    "machine path": re.compile(r"(?<![\w.])/tmp/|(?<![\w.])/work/|/home/\w|/Users/\w"
                               r"|/[\w.-]*venv[\w.-]*/bin/"),
}

# The reproduction report stamps the commit it was made at (provenance of generated files).
GENERATED_STAMP = re.compile(r"at commit [0-9a-f]{7,40}\b")
# Notebook cells carry random hexadecimal ids.
NOTEBOOK_CELL_ID = re.compile(r'"id": "[0-9a-f-]+"')


def scanned_files() -> list[Path]:
    files = [ROOT / "README.md"]
    for folder in ("docs", "scripts", "tests"):
        files += [p for p in sorted((ROOT / folder).rglob("*"))
                  if p.is_file() and p.suffix in SUFFIXES]
    return [p for p in files if p.resolve() != Path(__file__).resolve()]


def findings(path: Path, root: Path = ROOT) -> list[str]:
    text = path.read_text(encoding="utf-8", errors="replace")
    if path.is_relative_to(root / "docs" / "results"):
        text = GENERATED_STAMP.sub("at commit <stamp>", text)
    if path.suffix == ".ipynb":
        text = NOTEBOOK_CELL_ID.sub('"id": ""', text)
    kinds = dict(PATTERNS)
    if path.name == "SOURCES.md":
        del kinds["commit hash"]
    found = []
    for number, line in enumerate(text.splitlines(), 1):
        for kind, pattern in kinds.items():
            match = pattern.search(line)
            if match:
                found.append(f"{path.relative_to(root)}:{number}: {kind} {match.group(0)!r}")
    return found


def test_reference_text_carries_no_history_and_no_machine_paths():
    found = [f for path in scanned_files() for f in findings(path)]
    assert not found, "history belongs in CHANGELOG.md:\n" + "\n".join(found)


@pytest.mark.parametrize("line", [
    "see issue 13 for why", "fixed in #13", "on main at 9e76b37", "measured at 12:31 UTC",
    "measured 12:56-13:12 UTC", "run on 15 December", "the lead's missions", "helper \"osm\"",
    "python scripts/x.py --cache /tmp/games", "/work/venv/bin/python scripts/b.py",
    "a session of work", "all of that wave's work",
])
def test_each_kind_of_history_is_caught(tmp_path, line):
    path = tmp_path / "page.md"
    path.write_text(line + "\n")
    assert findings(path, tmp_path), line


@pytest.mark.parametrize("line", [
    'stroke="#000" fill="#fff"', "LEVEL = \"bc3da182-1284-4143-8937-7b298f0c9693\"",
    "commit `fbe91a09bac45407e99e54b9315f56fe3f5de2f9`",
    "python3 -m venv .venv && .venv/bin/pip install -e .", "a range of 1e308 overflowed",
    "waypoints often lead into rooms", "zip member ../../tmp/unit.geojson",
    "test helpers shared by several modules", "value 96.625933, 1037354 nodes",
])
def test_legitimate_text_is_not_caught(tmp_path, line):
    path = tmp_path / "page.md"
    path.write_text(line + "\n")
    assert not findings(path, tmp_path), line
