"""The ``--executor`` option family shared by ``reproduce`` and ``sweep``."""

from __future__ import annotations

import argparse

from ..config import EXECUTORS
from .common import integer


def add_executor_arguments(parser: argparse._ActionsContainer) -> None:
    parser.add_argument("--executor", choices=EXECUTORS, default="local",
                        help="local process pool (default) or a Ray cluster")
    parser.add_argument("--workers", type=integer, default=None, metavar="N",
                        help="worker processes (local) or CPUs of a new local Ray instance "
                        "(default: all CPUs)")
    parser.add_argument("--ray-address", default=None, metavar="ADDR",
                        help="Ray cluster to join (default: $RAY_ADDRESS, else a local instance)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
