"""Independent pieces of one search shared with a forked worker process: the second core.

A depth-first search's root children (after the first, which sets the window) and the step-2
policy's guard replies are independent searches. :func:`split_jobs` runs ``count`` such jobs,
this process and one forked copy of it each claiming the next job in turn from a shared counter,
so the jobs' results do not depend on which process ran them; only which process ran which job,
and what each saw of the other's finished jobs on the shared ``board``, depend on timing.

The worker is a ``fork`` of this process at the point of the call: it has the game, the
transposition table and the reward's caches as they are, and never sends them back; each job
returns what the caller needs (picklable). Ctrl-C goes to this process only (the worker ignores
it and is ended here); a budget is polled by both through the same clock. Where a fork is not
possible or not wise (:func:`can_split`) the caller runs its jobs itself.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from typing import Any

from .termination import BudgetExhausted, Termination

#: Nodes the search must already have taken when the jobs are handed out before they are
#: shared with a worker: forking a large process costs tens of milliseconds, and a search that
#: small is over before the worker has started.
SPLIT_MIN_NODES = 20_000
#: Seconds between two looks at the worker (and the budget) while this process waits for it.
WAIT_SECONDS = 0.02

Job = Callable[[int, Any], Any]


def can_split(termination: Termination) -> bool:
    """Whether a worker can be forked here: the platform forks, this is the main thread of a
    process that is no pool's or worker's child (a sweep already spends the cores), two CPUs
    are available, Ray's threads are not loaded (they do not survive a fork) and the budget
    counts no nodes (a node budget is kept exactly by one process's count)."""
    if termination.max_nodes is not None or "ray" in sys.modules:
        return False
    if "fork" not in multiprocessing.get_all_start_methods():
        return False
    if threading.current_thread() is not threading.main_thread():
        return False
    if multiprocessing.parent_process() is not None:
        return False
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - platforms without affinity
        cpus = os.cpu_count() or 1
    return cpus >= 2


def split_jobs(count: int, job: Job, poll: Callable[[], None], start: int = 0,
               board: Sequence[float] = (),
               received: Callable[[int, Any], None] | None = None) -> dict[int, Any]:
    """``{i: job(i, board)}`` for ``start <= i < count``, the jobs shared with one forked
    worker. Nothing a job changes in the worker's state comes back but its result, which
    ``received(i, result)`` sees here as it arrives (to take in what the result carries).
    ``board`` holds ``count`` floats, the given ones first, then NaN until a job writes its own
    slot: what the jobs tell each other while they run. ``poll()`` is called while this process
    waits for the worker and raises :class:`BudgetExhausted` when the budget is spent.

    A stop (BudgetExhausted or KeyboardInterrupt, in a job here, in ``poll``, or in the
    worker's) ends the worker and re-raises with ``finished`` (the jobs done so far, as above)
    and ``running`` (the job this process was in, whose bound the exception may carry). A worker
    that fails or dies leaves its unfinished job to this process."""
    from ..executors import ctrl_c_held  # only when a worker is forked (it loads tqdm)

    context = multiprocessing.get_context("fork")
    lock = context.Lock()
    claimed = context.RawValue("l", start)
    shared = context.RawArray("d", [*board[:count], *[math.nan] * (count - len(board))])
    receive, send = context.Pipe(duplex=False)

    def claim() -> int:
        with lock:
            i = claimed.value
            claimed.value = i + 1
        return i

    worker = context.Process(target=_work, args=(claim, count, job, shared, send), daemon=True)
    with ctrl_c_held():
        worker.start()
    send.close()
    finished: dict[int, Any] = {}
    running: int | None = None
    worker_done = False

    def collect(timeout: float) -> None:
        nonlocal worker_done
        while not worker_done and receive.poll(timeout):
            timeout = 0.0
            try:
                kind, i, result = receive.recv()
            except (EOFError, OSError):
                worker_done = True
                break
            if kind == "done":
                take(i, result)
            elif kind == "stopped":
                raise BudgetExhausted
            else:  # "end" (no more jobs) or "failed" (its job is left to this process)
                worker_done = True
        if not worker_done and not worker.is_alive():
            collect_after_exit()

    def collect_after_exit() -> None:
        nonlocal worker_done
        while receive.poll(0):
            try:
                kind, i, result = receive.recv()
            except (EOFError, OSError):
                break
            if kind == "done":
                take(i, result)
        worker_done = True

    def take(i: int, result: Any) -> None:
        if received is not None:
            received(i, result)
        finished[i] = result

    try:
        while (i := claim()) < count:
            running = i
            finished[i] = job(i, shared)
            running = None
            collect(0.0)
        while not worker_done:
            poll()
            collect(WAIT_SECONDS)
        # jobs the worker claimed but never finished (it failed or died): run them here
        for i in sorted(set(range(start, count)) - set(finished)):
            running = i
            finished[i] = job(i, shared)
            running = None
    except (BudgetExhausted, KeyboardInterrupt) as stop:
        stop.finished = finished
        stop.running = running
        raise
    finally:
        if worker.is_alive():
            worker.terminate()
        worker.join()
        receive.close()
    return finished


def _work(claim: Callable[[], int], count: int, job: Job, board: Any, send: Any) -> None:
    """The worker: jobs until none is left, each result sent as it is done."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    i = -1
    try:
        while (i := claim()) < count:
            send.send(("done", i, job(i, board)))
        send.send(("end", -1, None))
    except BudgetExhausted:
        send.send(("stopped", i, None))
    except Exception as exc:  # the parent runs the job itself
        send.send(("failed", i, repr(exc)))
    finally:
        send.close()
