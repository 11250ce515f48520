"""Executors that run independent, seeded trials: a local process pool (default) or Ray.

Every trial is a plain ``dict`` of parameters handed to a top-level function, so it pickles to a
worker process or a Ray cluster unchanged; results come back in the order the trials were given,
whatever order they finish in. A trial carries its own seed, so the results do not depend on the
executor, on the number of workers or on scheduling (only measured seconds do).

``map(fn, trials, shared=obj)`` calls ``fn(trial, obj)`` instead: ``obj`` (a built game, say) is
sent once per worker process (the pool's initializer) or once to Ray's object store, never once
per trial. ``on_result(i, result)`` sees each result as it arrives, so a caller interrupted by
Ctrl-C still has every finished result.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import socket
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from tqdm import tqdm

from .config import EXECUTORS
from .errors import InputError, SolverError
from .threads import set_build_threads

Trial = dict[str, Any]
TrialFunction = Callable[..., Any]
ResultCallback = Callable[[int, Any], None]

#: Seconds to wait for a Ray cluster's address to answer before calling it unreachable.
RAY_CONNECT_SECONDS = 5.0

#: The object shared with every trial of this worker process (set by the pool's initializer).
_SHARED: Any = None
#: Ray workers: shared objects already fetched from the object store, by object id.
_RAY_SHARED: dict[str, Any] = {}


def _order_by_cost(trials: Sequence[Trial]) -> list[int]:
    """Indices, most expensive first (trials may state a ``cost`` hint): a long trial started
    last would otherwise leave the other workers idle at the end."""
    return sorted(range(len(trials)), key=lambda i: -float(trials[i].get("cost", 1.0)))


def _progress(total: int, desc: str, enabled: bool) -> tqdm:
    return tqdm(total=total, desc=desc, unit="trial", file=sys.stderr, disable=not enabled,
                dynamic_ncols=True, leave=False)


def _failed(desc: str, trial: Trial, exc: BaseException) -> SolverError:
    shown = {k: v for k, v in trial.items() if k != "cost"}
    return SolverError(f"{desc}: trial {shown} failed: {type(exc).__name__}: {exc}")


class LocalExecutor:
    """Trials in a process pool of ``workers`` processes (1: in this process, no pool)."""

    name = "local"

    def __init__(self, workers: int | None = None) -> None:
        if workers is not None and workers < 1:
            raise InputError(f"must be at least 1, got {workers}", "workers")
        self.workers = workers or max(1, os.cpu_count() or 1)

    def map(self, fn: TrialFunction, trials: Sequence[Trial], *, desc: str = "trials",
            progress: bool = True, shared: Any = None,
            on_result: ResultCallback | None = None) -> list[Any]:
        results: list[Any] = [None] * len(trials)
        order = _order_by_cost(trials)

        def finished(i: int, result: Any) -> None:
            results[i] = result
            if on_result is not None:
                on_result(i, result)
            bar.update()

        with _progress(len(trials), desc, progress) as bar:
            if self.workers == 1 or len(trials) <= 1:
                for i in order:
                    finished(i, _call(fn, trials[i], desc, shared))
                return results
            with ProcessPoolExecutor(max_workers=min(self.workers, len(trials)),
                                     mp_context=_pool_context(),
                                     initializer=_start_worker, initargs=(shared,)) as pool:
                task = fn if shared is None else _with_shared
                extra = () if shared is None else (fn,)
                pending: dict = {}
                try:
                    with _ctrl_c_held():  # the workers are forked here
                        pending.update({pool.submit(task, *extra, trials[i]): i for i in order})
                    while pending:
                        done, _ = wait(pending, return_when=FIRST_COMPLETED)
                        for future in done:
                            i = pending.pop(future)
                            exc = future.exception()
                            if exc is not None:
                                raise _failed(desc, trials[i], exc) from exc
                            finished(i, future.result())
                except BaseException:
                    if not _stop_workers(pool):
                        for future in pending:
                            future.cancel()
                    raise
        return results

    def close(self) -> None:
        """Nothing to release: each ``map`` owns its pool."""


def _pool_context() -> multiprocessing.context.BaseContext:
    """Fork the workers, unless this process has loaded Ray: Ray's gRPC threads do not survive
    a fork (a forked worker can crash freeing the client it inherited, even after
    ``ray.shutdown``), so the workers then start from a fresh forkserver process instead."""
    if "ray" in sys.modules:
        return multiprocessing.get_context("forkserver")
    return multiprocessing.get_context("fork")


@contextlib.contextmanager
def _ctrl_c_held() -> Iterator[None]:
    """Hold Ctrl-C back while the pool forks its workers, and let it through afterwards: a
    SIGINT landing inside ``os.fork`` is raised in the fork handlers (logging's lock release),
    where Python prints and drops it, so the command would run on as if never interrupted."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def _stop_workers(pool: ProcessPoolExecutor) -> bool:
    """On Ctrl-C or a failed trial, end the running trials now instead of waiting for them (a
    full-size trial can take minutes and its result would be thrown away). True when the
    workers were found: the broken pool then fails every pending trial itself, and cancelling
    them as well races its manager thread (``InvalidStateError`` on a cancelled future)."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for process in processes:
        if process.is_alive():
            process.terminate()
    return bool(processes)


def _start_worker(shared: Any) -> None:
    """Pool initializer: keep the shared object for every trial this worker runs, and leave
    Ctrl-C to the parent (which stops the workers): a solver here would otherwise catch it and
    return a partial answer as if it were a finished trial. A worker is one of a CPU's worth of
    trials, so its builds run on one thread."""
    global _SHARED
    _SHARED = shared
    set_build_threads(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _with_shared(fn: TrialFunction, trial: Trial) -> Any:
    return fn(trial, _SHARED)


def _ray_call(fn: TrialFunction, trial: Trial) -> Any:
    """A Ray task: ``fn(trial)`` on one thread (a task holds one CPU)."""
    set_build_threads(1)
    return fn(trial)


def _ray_with_shared(fn: TrialFunction, trial: Trial, boxed: list) -> Any:
    """A Ray task: ``fn(trial, shared)`` on one thread, the shared object fetched from the
    object store once per worker process (``boxed`` holds its reference, so Ray does not fetch
    it per task)."""
    import ray

    set_build_threads(1)
    ref = boxed[0]
    key = ref.hex()
    if key not in _RAY_SHARED:
        _RAY_SHARED.clear()  # one sweep at a time: drop the previous one's object
        _RAY_SHARED[key] = ray.get(ref)
    return fn(trial, _RAY_SHARED[key])


def _call(fn: TrialFunction, trial: Trial, desc: str, shared: Any = None) -> Any:
    with _watch_sigint() as interrupted:
        try:
            result = fn(trial) if shared is None else fn(trial, shared)
        except (KeyboardInterrupt, SolverError):
            raise
        except Exception as exc:
            raise _failed(desc, trial, exc) from exc
    if interrupted:  # a solver caught the Ctrl-C and returned its best so far: stop here too
        raise KeyboardInterrupt
    return result


@contextlib.contextmanager
def _watch_sigint():
    """Note every SIGINT while a trial runs in this process, then raise KeyboardInterrupt as
    Python's own handler would; yields a list that is non-empty once one arrived."""
    seen: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield seen
        return

    def handler(signum, frame):
        seen.append(signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield seen
    finally:
        signal.signal(signal.SIGINT, previous)


class RayExecutor:
    """Trials as Ray tasks (one CPU each) on the cluster at ``address``.

    ``address``: the option, else ``RAY_ADDRESS``, else a new local instance with ``workers``
    CPUs (all CPUs when None). Every node of a cluster needs ``roadmap_stealth`` installed.
    """

    name = "ray"

    def __init__(self, workers: int | None = None, address: str | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise InputError(
                "the Ray executor needs the optional Ray extra: pip install 'roadmap_stealth[ray]'"
            ) from None
        if workers is not None and workers < 1:
            raise InputError(f"must be at least 1, got {workers}", "workers")
        self.ray = ray
        self.address = address or os.environ.get("RAY_ADDRESS") or None
        self.started_here = not ray.is_initialized()
        if self.started_here:
            options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                       "configure_logging": False}
            if self.address is None:
                options["num_cpus"] = workers or max(1, os.cpu_count() or 1)
            else:
                _check_reachable(self.address)
            try:
                ray.init(address=self.address, **options)
            except ConnectionError as exc:
                raise InputError(f"cannot reach the Ray cluster at {self.address!r}: {exc}") \
                    from None

    def map(self, fn: TrialFunction, trials: Sequence[Trial], *, desc: str = "trials",
            progress: bool = True, shared: Any = None,
            on_result: ResultCallback | None = None) -> list[Any]:
        ray = self.ray
        order = _order_by_cost(trials)
        if shared is None:
            remote = ray.remote(num_cpus=1)(_ray_call)
            refs = {remote.remote(fn, trials[i]): i for i in order}
        else:
            boxed = [ray.put(shared)]  # once into the object store; tasks get the reference
            remote = ray.remote(num_cpus=1)(_ray_with_shared)
            refs = {remote.remote(fn, trials[i], boxed): i for i in order}
        results: list[Any] = [None] * len(trials)
        pending = list(refs)
        with _progress(len(trials), desc, progress) as bar:
            try:
                while pending:
                    done, pending = ray.wait(pending, num_returns=1)
                    for ref in done:
                        i = refs[ref]
                        try:
                            results[i] = ray.get(ref)
                        except ray.exceptions.RayTaskError as exc:
                            cause = exc.as_instanceof_cause()
                            raise _failed(desc, trials[i], cause) from cause
                        if on_result is not None:
                            on_result(i, results[i])
                        bar.update()
            except BaseException:
                for ref in pending:
                    ray.cancel(ref)
                raise
        return results

    def close(self) -> None:
        """Shut down the Ray instance if this executor started it."""
        if self.started_here and self.ray.is_initialized():
            self.ray.shutdown()


def _check_reachable(address: str) -> None:
    """InputError unless ``address`` (``host:port``, ``ray://host:port``; ``auto`` and
    ``local`` are Ray's own) accepts a connection within RAY_CONNECT_SECONDS: ``ray.init``
    itself can wait a minute or more on an address nobody answers."""
    if address in ("auto", "local"):
        return
    where = address.split("://", 1)[-1]
    host, sep, port = where.rpartition(":")
    if not sep or not port.isdigit():
        raise InputError(f"Ray address {address!r} is not of the form host:port")
    try:
        with socket.create_connection((host.strip("[]"), int(port)),
                                      timeout=RAY_CONNECT_SECONDS):
            pass
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise InputError(f"cannot reach the Ray cluster at {address!r}: {reason}") from None


def make_executor(name: str = "local", workers: int | None = None,
                  address: str | None = None) -> LocalExecutor | RayExecutor:
    """The executor called ``name`` (``local`` or ``ray``)."""
    if name == "local":
        if address:
            raise InputError("only applies to the Ray executor (`name='ray'`)", "address")
        return LocalExecutor(workers)
    if name == "ray":
        return RayExecutor(workers, address)
    raise InputError(f"unknown executor {name!r}; choose from {', '.join(EXECUTORS)}")
