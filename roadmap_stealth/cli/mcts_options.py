"""MCTS options shared by ``solve --method mcts`` and ``simulate --planner mcts``."""

from __future__ import annotations

import argparse

from ..config import MACRO_CHOICES, MACRO_OPTIONS, MCTS_PRESETS
from ..errors import InputError
from .common import nonnegative_float, positive_int


def add_mcts_arguments(group: argparse._ActionsContainer, default_iterations: int) -> None:
    group.add_argument("--iterations", type=positive_int, default=None, metavar="N",
                       help=f"mcts: iterations (default {default_iterations})")
    group.add_argument("--c", type=nonnegative_float, default=None,
                       help="mcts: exploration constant (default: scaled to the value range)")
    group.add_argument("--preset", choices=list(MCTS_PRESETS), default=None,
                       help="mcts: variant (default: every improvement; paper: the paper's "
                       "Algorithms 2-4; uct: textbook UCT; macro: default plus macro-actions)")
    group.add_argument("--macro", type=positive_int, nargs="?", const=MACRO_OPTIONS,
                       default=None, metavar="K",
                       help="mcts: macro-actions, walks to K rooms or doors of the roadmap "
                       "offered next to the primitive moves, those that reveal the most per hop "
                       f"(K = {MACRO_OPTIONS} when omitted; long horizons)")
    group.add_argument("--macro-choice", choices=list(MACRO_CHOICES), default=None,
                       help="mcts: which waypoints macro-actions walk to: reveal (default: most "
                       "unseen reward per hop) or nearest (by hops)")


def mcts_options(args: argparse.Namespace, uses_mcts: bool, default_iterations: int,
                 selector: str) -> dict:
    """Keyword options for the MCTS solver; an MCTS flag given without MCTS is an InputError
    naming ``selector`` (the flag that picks the method)."""
    given = {"iterations": args.iterations, "c": args.c, "preset": args.preset,
             "macro": args.macro, "macro_choice": args.macro_choice}
    if not uses_mcts:
        named = [f"--{k.replace('_', '-')}" for k, v in given.items() if v is not None]
        if named:
            also = f" (nor {', '.join(named[1:])})" if len(named) > 1 else ""
            raise InputError(f"applies only with {selector} mcts{also}", named[0])
        return {}
    if args.macro_choice is not None and args.macro is None and args.preset != "macro":
        raise InputError("applies only with macro-actions (--macro or --preset macro)",
                         "--macro-choice")
    options = {k: v for k, v in given.items() if v is not None}
    options.setdefault("iterations", default_iterations)
    return options
