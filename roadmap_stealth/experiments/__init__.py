"""The paper's evaluation (Section V) and the questions users ask next, one module per experiment.

``run_experiments(["table1"], outdir, size="quick")`` or ``roadmap-stealth reproduce table1
--quick -o DIR``. Each experiment module exposes ``TITLE`` and ``run(ctx: Context) -> Section``;
it plans independent seeded trials, sends them through ``ctx.map`` (the executor: a local process
pool or Ray), writes its CSV table(s) and PNG figure(s) into ``ctx.outdir`` and returns the
markdown section of ``REPORT.md`` that sets its numbers beside the paper's.

Sizes: ``full`` (the paper's sizes), ``quick`` (``all`` in a few minutes on 2 cores) and
``smoke`` (seconds; for the test suite).
"""

from __future__ import annotations

import functools
import importlib
import shlex
import subprocess
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

from .. import __version__
from ..config import EXPERIMENT_SIZES, EXPERIMENTS
from ..errors import InputError
from ..executors import LocalExecutor, RayExecutor, Trial, make_executor
from .report import write_report, write_section

#: ``EXPERIMENTS`` (name on the command line -> module in this package, in report order) and
#: the sizes, smallest first, are the configuration's (:mod:`roadmap_stealth.config`)
SIZES = EXPERIMENT_SIZES


@dataclass
class Section:
    """What one experiment produced: its REPORT.md text and the files it wrote."""

    name: str
    markdown: str
    files: list[Path] = field(default_factory=list)


@dataclass
class Context:
    """Where and how big an experiment runs, and the executor its trials go through."""

    outdir: Path
    size: str = "quick"
    seed: int = 0
    executor: LocalExecutor | RayExecutor | None = None
    progress: bool = True
    command: str = ""

    def __post_init__(self) -> None:
        if self.size not in SIZES:
            raise InputError(f"unknown size {self.size!r}; choose from {', '.join(SIZES)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise InputError(f"must be a whole number >= 0, got {self.seed!r}", "seed")
        self.outdir = Path(self.outdir)
        if self.executor is None:
            self.executor = LocalExecutor(1)

    def pick(self, smoke: Any, quick: Any, full: Any) -> Any:
        """The setting for this run's size."""
        return {"smoke": smoke, "quick": quick, "full": full}[self.size]

    def map(self, fn: Callable[[Trial], Any], trials: Sequence[Trial], desc: str) -> list[Any]:
        """Run ``fn`` on every trial through the executor; results in the trials' order."""
        assert self.executor is not None
        return self.executor.map(fn, trials, desc=desc, progress=self.progress)

    @property
    def size_note(self) -> str:
        how = f"`{self.command}`" if self.command else "the Python API"
        return f"Size `{self.size}`, base seed {self.seed}, made by {how} ({code_version()})."


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """The package version, and the git commit when running from a checkout (for provenance)."""
    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=here,
                                capture_output=True, text=True, timeout=10)
        dirty = subprocess.run(["git", "status", "--porcelain", "--", str(here.parent)],
                               cwd=here, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return f"roadmap_stealth {__version__}"
    if commit.returncode != 0:
        return f"roadmap_stealth {__version__}"
    mark = ", with uncommitted changes" if dirty.stdout.strip() else ""
    return f"roadmap_stealth {__version__} at commit {commit.stdout.strip()}{mark}"


def experiment_module(name: str) -> ModuleType:
    """The module implementing experiment ``name``."""
    if name not in EXPERIMENTS:
        raise InputError(f"unknown experiment {name!r}; choose from all, {', '.join(EXPERIMENTS)}")
    return importlib.import_module(f"{__name__}.{EXPERIMENTS[name]}")


def resolve_names(names: Sequence[str]) -> list[str]:
    """Expand ``all`` and check the names, keeping the registry's order."""
    wanted = set()
    for name in names:
        if name == "all":
            wanted.update(EXPERIMENTS)
        elif name in EXPERIMENTS:
            wanted.add(name)
        else:
            raise InputError(
                f"unknown experiment {name!r}; choose from all, {', '.join(EXPERIMENTS)}"
            )
    return [n for n in EXPERIMENTS if n in wanted]


def run_experiments(
    names: Sequence[str],
    outdir: str | Path,
    *,
    size: str = "quick",
    seed: int = 0,
    executor: str = "local",
    workers: int | None = None,
    ray_address: str | None = None,
    progress: bool = True,
    command: str | None = None,
) -> list[Section]:
    """Run the named experiments (``all`` for every one) and (re)write ``outdir/REPORT.md``."""
    chosen = resolve_names(names)
    if command is None:
        command = "roadmap-stealth reproduce " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    ctx = Context(Path(outdir), size, seed, None, progress, command)  # checks size and seed
    pool = ctx.executor = make_executor(executor, workers, ray_address)
    out = ctx.outdir
    out.mkdir(parents=True, exist_ok=True)
    sections = []
    name = None
    try:
        for name in chosen:
            section = experiment_module(name).run(ctx)
            write_section(out, name, section.markdown)
            write_report(out, list(EXPERIMENTS), command)
            sections.append(section)
    except KeyboardInterrupt:
        left = chosen[chosen.index(name):] if name in chosen else chosen
        write_report(out, list(EXPERIMENTS), command, incomplete=(
            f"interrupted (Ctrl-C) during '{left[0]}'; not run: {', '.join(left)}. "
            "Sections below are from experiments that finished."))
        raise
    finally:
        pool.close()
    return sections


__all__ = ["EXPERIMENTS", "SIZES", "Context", "Section", "experiment_module", "resolve_names",
           "run_experiments"]
