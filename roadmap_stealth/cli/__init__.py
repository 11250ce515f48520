"""The ``roadmap-stealth`` command line: a thin layer over the Python API.

Each sub-command lives in its own module ``cli/cmd_<name>.py`` exposing ``register(subparsers)``;
modules are discovered here, so adding a command touches no shared file. Errors the library raises
on purpose (:class:`~roadmap_stealth.errors.RoadmapStealthError`) become one line on stderr and
exit code 2; ``--debug`` shows the traceback instead.
"""

from __future__ import annotations

import argparse
import atexit
import importlib
import os
import pkgutil
import re
import sys
import threading
from collections.abc import Sequence
from typing import NoReturn

from ..errors import PARAMETER, RoadmapStealthError
from ..threads import shutdown_pool

PROG = "roadmap-stealth"


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line on stderr (exit code 2), naming the
    command and pointing at ``--help`` instead of printing the whole usage.

    A value that starts with a minus and a digit (``-2.97,56.46``: a west longitude, or
    ``-3,4``) is a value, not an option, so points can be typed without ``=``."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d[\d.,;eE+-]*$")

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog=PROG,
        description="Stealthy reconnaissance planning on floor plans: visibility, roadmaps, "
        "exact minimax and MCTS solvers, online missions, and the paper's evaluation.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("cmd_"):
            module = importlib.import_module(f"{__name__}.{info.name}")
            module.register(sub)
    return parser


#: Quotes around a value (```connect='radius'```), dropped on the command line (--connect radius).
QUOTES = "'\""


def option_spellings(parser: argparse.ArgumentParser,
                     argv: Sequence[str]) -> dict[str, tuple[str, bool]]:
    """Library parameter name -> (its option as spelled on this command line, whether the option
    takes a value), read from the parser's own options: an option fills the parameter named as
    its ``dest`` (call sites that pass it under another name say so with
    :func:`.common.parameters_named`). Of an option's spellings, the one typed wins (``-T``),
    else the long one."""
    spellings: dict[str, tuple[str, bool]] = {}
    for action in parser._actions:
        if not action.option_strings:
            continue
        typed = [o for o in action.option_strings
                 if any(arg == o or arg.startswith(o + "=") for arg in argv)]
        if action.dest in spellings and not typed:  # two options share it (--quick, --size)
            continue
        longs = [o for o in action.option_strings if o.startswith("--")]
        spellings[action.dest] = ((typed or longs or action.option_strings)[0], action.nargs != 0)
    return spellings


def spelled_as_typed(exc: RoadmapStealthError, parser: argparse.ArgumentParser,
                     argv: Sequence[str]) -> RoadmapStealthError:
    """The library names its parameters (the source ``max_nodes``; ```samples``` or
    ```repair=True``` in the message); say them as the options typed on this command line
    (``--max-nodes``; ``--samples``, ``--repair``). A parameter without an option keeps its
    name, without the backticks."""
    spellings = option_spellings(parser, argv)

    def spell(match: re.Match) -> str:
        name, value = match.group(1), match.group(2)
        if name not in spellings:
            return match.group(0)[1:-1]
        option, takes_value = spellings[name]
        if value is None or not takes_value:  # `repair=True` for the flag --repair
            return option
        return f"{option} {value.strip(QUOTES)}"

    source = spellings[exc.source][0] if exc.source in spellings else exc.source
    return exc.rewritten(PARAMETER.sub(spell, exc.message), source)


def _subparser(parser: argparse.ArgumentParser, command: str) -> argparse.ArgumentParser:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices[command]
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except RoadmapStealthError as exc:
        if args.debug:
            raise
        exc = spelled_as_typed(exc, _subparser(parser, args.command), argv)
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # stdout closed early (e.g. piped into head): nothing to report
        sys.stderr.close()
        return 141
    except OSError as exc:  # unreadable file, unwritable output directory, ...
        if args.debug:
            raise
        where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
        print(f"{PROG}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except MemoryError:
        if args.debug:
            raise
        print(f"{PROG}: error: out of memory (is the input or the request too large?)",
              file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130


def console_main(argv: Sequence[str] | None = None) -> NoReturn:
    """The installed command (and ``python -m roadmap_stealth``): :func:`main`, then exit
    without freeing the heap object by object.

    A long search leaves millions of objects behind (a transposition table, an MCTS tree, the
    game's regions); the interpreter's teardown freed them one by one after the answer was
    printed, seconds on a loaded machine, most visibly after Ctrl-C. Exit handlers still run,
    other threads are joined and the output is flushed; only the freeing is skipped (the
    memory goes back to the system with the process), as mypy's command line does."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's usage errors and --help
        code = exc.code
    if code is None:
        code = 0
    elif not isinstance(code, int):  # sys.exit("message"), as the interpreter would report it
        print(code, file=sys.stderr)
        code = 1
    shutdown_pool()
    for thread in threading.enumerate():
        if thread is not threading.current_thread() and not thread.daemon:
            thread.join()
    atexit._run_exitfuncs()
    try:
        sys.stdout.flush()
    except BrokenPipeError:  # stdout closed early (e.g. piped into head), as main() reports it
        code = 141
    except (OSError, ValueError) as exc:  # e.g. a full disk behind a redirected stdout
        print(f"{PROG}: error: could not write the output: {exc}", file=sys.stderr)
        code = 2
    try:
        sys.stderr.flush()
    except (OSError, ValueError):
        pass
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    console_main()
