"""Output of a reproduction: CSV tables and REPORT.md built from per-experiment sections
(figures: :mod:`.figures`, on the shared :mod:`roadmap_stealth.plotting` layer).

Each experiment writes its section to ``DIR/sections/<name>.md``; ``REPORT.md`` is rebuilt from
every section present, in the registry's order, so experiments run one at a time into the same
directory still add up to one report. All files go through :mod:`roadmap_stealth.atomic`.
"""

from __future__ import annotations

import csv
import math
import os
import platform
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..atomic import atomic_write

SECTIONS_DIR = "sections"


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> Path:
    """Write ``rows`` (dicts) as CSV with exactly ``columns`` in that order."""
    with atomic_write(path, newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(columns), extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({c: _csv_cell(row.get(c)) for c in columns})
    return path


def read_csv(path: Path) -> list[dict[str, str]]:
    """Rows of a CSV written by :func:`write_csv` (all cells as strings)."""
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _csv_cell(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if not math.isfinite(value) else repr(value)
    if isinstance(value, list | tuple):
        return " ".join(str(v) for v in value)
    return value


def paper_number(x: float | int | None) -> str:
    """A count the way the paper's Table I prints it: plain below 10^4, else like 3.90E5."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    if abs(x) < 10_000:
        return f"{x:g}" if isinstance(x, float) else str(int(x))
    mantissa, exponent = f"{float(x):.2E}".split("E")
    return f"{mantissa}E{int(exponent)}"


def number(x: Any, digits: int = 3) -> str:
    """A table cell: ints as they are, floats with ``digits`` significant digits."""
    if x is None or x == "":
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if not math.isfinite(x):
            return "-"
        return f"{x:.{digits}g}"
    return str(x)


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> str:
    """A GitHub markdown table; cells already formatted or formatted by :func:`number`."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for row in rows:
        lines.append("| " + " | ".join(c if isinstance(c, str) else number(c) for c in row)
                     + " |")
    return "\n".join(lines)


def write_section(outdir: Path, name: str, text: str) -> Path:
    """Store one experiment's REPORT section (markdown, starting with its ``##`` heading)."""
    folder = outdir / SECTIONS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.md"
    with atomic_write(path) as fh:
        fh.write(text.rstrip() + "\n")
    return path


def write_report(outdir: Path, order: Sequence[str], command: str | None = None,
                 incomplete: str | None = None) -> Path:
    """Rebuild ``outdir/REPORT.md`` from the stored sections, in ``order``; ``incomplete`` (a
    sentence saying what was not done) puts a warning at the top."""
    parts = [
        "# Reproducing the paper's evaluation",
        "",
        "Our numbers beside those of the paper (Section V: Table I and Figures 3-8), with how and "
        "why they differ. Each section names the command and size that produced it; figures and "
        "CSV tables sit beside this file.",
        "",
        f"Machine: {platform.machine()}, Python {platform.python_version()}, "
        f"{_cpu_count()} CPUs (shared: measured seconds are noisy, ratios within one run are "
        "what to compare).",
    ]
    if command:
        parts += ["", f"Last command: `{command}`"]
    if incomplete:
        parts += ["", f"**INCOMPLETE: {incomplete}**"]
    folder = outdir / SECTIONS_DIR
    for name in order:
        path = folder / f"{name}.md"
        if path.exists():
            parts += ["", path.read_text().rstrip()]
    report = outdir / "REPORT.md"
    with atomic_write(report) as fh:
        fh.write("\n".join(parts) + "\n")
    return report


def _cpu_count() -> int:
    return os.cpu_count() or 1


def finish_axes(ax: Any, xlabel: str, ylabel: str, title: str, *, legend_size: float = 7,
                legend_loc: str = "upper left", **legend: Any) -> None:
    """Labels with units, a light grid on both scales' ticks, and the legend."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=legend_size, loc=legend_loc, **legend)
