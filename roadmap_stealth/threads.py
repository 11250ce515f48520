"""Threads for the build's independent pieces: GEOS and numpy release the GIL, so the overlay's
noding, polygonising and face tests and the visibility sweeps' array work run side by side (on
the 2-CPU development machine 1.2-1.4x faster: docs/scale.md, "The build on every core").

:func:`thread_map` runs ``fn`` over items on a shared pool and returns the results in the items'
order, so a result never depends on how many threads ran or which finished first. Each piece must
own what it writes (its own tile, its own rows); shared inputs are only read.

How many threads: :func:`set_build_threads`, else the environment's ``ROADMAP_STEALTH_THREADS``,
else the CPUs this process may run on. Sweep workers (one trial per CPU already) run with one,
as do calls made from inside a pool thread (no nesting). A forked child, which keeps none of
the pool's threads, builds its own pool on first use.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, TypeVar

from .errors import InputError

#: The environment variable that sets the build's threads (a positive integer).
THREADS_VARIABLE = "ROADMAP_STEALTH_THREADS"

T = TypeVar("T")

_chosen: int | None = None
_pool: ThreadPoolExecutor | None = None
_pool_size = 0
_pool_lock = threading.Lock()
_inside = threading.local()  # .active: this thread is a pool thread running a piece


def set_build_threads(threads: int | None) -> None:
    """Use ``threads`` threads for the build from now on (None: back to the default)."""
    global _chosen
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or threads < 1):
        raise InputError(f"must be a positive integer, got {threads!r}", "build threads")
    _chosen = threads


def build_threads() -> int:
    """The threads :func:`thread_map` uses (1 inside a pool thread)."""
    if getattr(_inside, "active", False):
        return 1
    if _chosen is not None:
        return _chosen
    raw = os.environ.get(THREADS_VARIABLE, "").strip()
    if raw:
        try:
            value = int(raw)
        except ValueError:
            value = 0
        if value < 1:
            raise InputError(f"must be a positive integer, got {raw!r}", THREADS_VARIABLE)
        return value
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - platforms without affinity (macOS, Windows)
        return max(1, os.cpu_count() or 1)


def thread_map(fn: Callable[[T], Any], items: Iterable[T]) -> list[Any]:
    """``[fn(item) for item in items]``, the items spread over :func:`build_threads` threads.

    The first exception a piece raises (in the items' order) is raised here once every started
    piece has ended; pieces not yet started are dropped.
    """
    items = list(items)
    threads = min(build_threads(), len(items))
    if threads <= 1:
        return [fn(item) for item in items]
    pool = _shared_pool(threads)
    futures = [pool.submit(_piece, fn, item) for item in items]
    return _results(futures)


def chunks(count: int, size: int) -> list[range]:
    """``range(count)`` cut into pieces of ``size`` (the last one shorter)."""
    return [range(k, min(k + size, count)) for k in range(0, count, size)]


def _piece(fn: Callable[[T], Any], item: T) -> Any:
    _inside.active = True
    try:
        return fn(item)
    finally:
        _inside.active = False


def _results(futures: Sequence[Future]) -> list[Any]:
    out = []
    for k, future in enumerate(futures):
        try:
            out.append(future.result())
        except BaseException:
            for later in futures[k + 1:]:
                later.cancel()
            for later in futures[k + 1:]:
                if not later.cancelled():
                    later.exception()  # wait: nothing runs on once the caller has moved on
            raise
    return out


def _shared_pool(threads: int) -> ThreadPoolExecutor:
    """The pool, grown to ``threads`` workers if it has fewer."""
    global _pool, _pool_size
    with _pool_lock:
        if _pool is None or _pool_size < threads:
            old = _pool
            _pool = ThreadPoolExecutor(max_workers=threads, thread_name_prefix="roadmap-build")
            _pool_size = threads
            if old is not None:
                old.shutdown(wait=False)
        return _pool


def shutdown_pool() -> None:
    """Stop the pool's idle threads (a command's exit joins every thread left)."""
    global _pool, _pool_size
    with _pool_lock:
        if _pool is not None:
            _pool.shutdown(wait=True)
        _pool, _pool_size = None, 0


def _forget_pool() -> None:
    """In a forked child: the parent's pool threads did not come along."""
    global _pool, _pool_size, _pool_lock
    _pool, _pool_size, _pool_lock = None, 0, threading.Lock()


os.register_at_fork(after_in_child=_forget_pool)
